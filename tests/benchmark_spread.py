"""Measure the spread of the recorded quantities between numerical environments.

Run it once per environment, then compare the files (not a test; prints a table)::

    .venv/bin/python tests/benchmark_spread.py run build/spread-default.json
    OPENBLAS_CORETYPE=Prescott NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4 AVX512_ICL AVX512_SPR" \\
        OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_spread.py run build/spread-env2.json
    .venv/bin/python tests/benchmark_spread.py compare build/spread-*.json

``run`` designs what notebooks 03-05 record, with the default reading's decay-rate floor
(H-inf alone, H2 alone, the mixed design at
(0.6, 0.4) and the scaled-Lyapunov design at the paper's grid point alpha = 0.8 with the
shared probe of the sweep) and writes bound and achieved value of each quantity with full
precision. ``compare`` prints, per quantity, the largest relative spread over the files and
the digits :func:`paperlib.results.digits` stores for it; a spread that the stored digits do
not cover (last digit < 10 x spread) is flagged, so :data:`paperlib.results.SPREAD` can be
updated from the printed table.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from paperlib import results
from paperlib.plant import Reading, generalized_plant
from paperlib.synthesis import h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi, mixed_index

WEIGHTS = (0.6, 0.4)
SCALED_ALPHA = 0.8


def measure() -> dict[str, dict[str, float]]:
    gp = generalized_plant(Reading())
    kw = dict(h2_strictly_proper=gp.h2_strictly_proper, decay_rate=gp.decay_rate)
    hinf = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, decay_rate=gp.decay_rate)
    h2 = h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon, **kw)
    out = {"hinf_alone.gamma1": {"bound": hinf.gamma1_bound, "achieved": hinf.gamma1},
           "h2_alone.gamma2": {"bound": h2.gamma2_bound, "achieved": h2.gamma2}}
    for tag, extra in (("mixed", {}), ("scaled", dict(lyapunov_scale=SCALED_ALPHA,
                                                       probe_lyapunov_scale=1.0))):
        d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=WEIGHTS, condition=False,
                          **kw, **extra)
        out[f"{tag}.gamma1"] = {"bound": d.gamma1_bound, "achieved": d.gamma1}
        out[f"{tag}.gamma2"] = {"bound": d.gamma2_bound, "achieved": d.gamma2}
        out[f"{tag}.index"] = {"bound": mixed_index(*WEIGHTS, d.gamma1_bound, d.gamma2_bound),
                               "achieved": mixed_index(*WEIGHTS, d.gamma1, d.gamma2)}
    return out


def compare(paths: list[Path]) -> None:
    runs = [json.loads(p.read_text()) for p in paths]
    print(f"{'quantity':20s} {'spread':>9s} {'SPREAD':>9s} {'digits':>6s}  covered")
    for name in runs[0]:
        spread = 0.0
        for field in ("bound", "achieved"):
            vals = [r[name][field] for r in runs]
            spread = max(spread, max(vals) / min(vals) - 1)
        stored = results.SPREAD.get(name, results.DEFAULT_SPREAD)
        print(f"{name:20s} {spread:9.2e} {stored:9.2e} {results.digits(name):6d}  "
              f"{spread <= stored}")


def main(argv: list[str]) -> int:
    if len(argv) >= 2 and argv[0] == "run":
        Path(argv[1]).parent.mkdir(parents=True, exist_ok=True)
        Path(argv[1]).write_text(json.dumps(measure(), indent=1, sort_keys=True) + "\n")
        return 0
    if len(argv) >= 3 and argv[0] == "compare":
        compare([Path(a) for a in argv[1:]])
        return 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
