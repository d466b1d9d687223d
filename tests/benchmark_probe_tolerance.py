"""How much does the engine's optimum depend on the scaling probe's tolerance? (not a test)

Run from the repository root::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_probe_tolerance.py [TOL ...]

The scaling probe (:mod:`paperlib.synthesis.scaling`) solves the problem loosely, at
:data:`paperlib.synthesis.options.PROBE_TOL`, only to pick coordinates: a z factor and a state
transformation, under which the LMIs are exactly invariant. If the main solve (at 1e-8) found
the LMI optimum in any reasonable coordinates, the probe's tolerance would not change it. For
the beam's four designs of notebooks 03-06 (with the reading's decay-rate floor, fresh
synthesizer each), this prints the optimisation stage's primal objective, the bounds, the
iterations and every solve (tolerance, iterations) for each probe tolerance given
(default 1e-3 1e-5 1e-6 1e-7).

Measured 2026-12-18 (2 cores, default OpenBLAS), primal objective per probe tolerance:

========== ========== ========== ========== ==========
design      1e-3       1e-5 (*)   1e-6       1e-7
========== ========== ========== ========== ==========
H-inf       0.0136130  0.0132698  0.0132566  0.0132551
H2          0.0196271  0.0179849  0.0179852  0.0179852
mixed       0.0281417  0.0267054  0.0267052  0.0267051
scaled 0.7  0.0288000  0.0264068  0.0264021  0.0263952
========== ========== ========== ========== ==========

(*) the default. A looser probe is no speed lever: at 1e-3 the main solve stops 2.6-9 % above
(H2 and mixed only after retries at 1e-6). A tighter one lowers the H-inf optimum by 1.1e-3
and the scaled one by 4.4e-4 (1e-7 against the default) for 10-50 more iterations: the
optimum the engine reports depends on its own coordinates at those levels, far above the
1e-5 that the engine issue asks for.
"""
from __future__ import annotations

import os
import sys
import time
import warnings

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import paperlib.synthesis.lmis as lmis  # noqa: E402
import paperlib.synthesis.scaling as scaling  # noqa: E402
from paperlib.plant import Reading, generalized_plant  # noqa: E402
from paperlib.synthesis import Synthesizer, h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi  # noqa: E402

DEFAULT_TOLERANCES = (1e-3, 1e-5, 1e-6, 1e-7)


def designs(gp) -> dict:
    """The four beam designs of notebooks 03-06, each on a fresh synthesizer (no store)."""
    def kw():
        return dict(decay_rate=gp.decay_rate, synthesizer=Synthesizer(store=None))
    strict = gp.h2_strictly_proper
    return {
        "H-inf": lambda: hinfsyn_lmi(gp.channel_plant("P_hinf"), gp.nmeas, gp.ncon, **kw()),
        "H2": lambda: h2syn_lmi(gp.channel_plant("P_h2"), gp.nmeas, gp.ncon,
                                h2_strictly_proper=strict, **kw()),
        "mixed": lambda: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=(0.6, 0.4),
                                       h2_strictly_proper=strict, **kw()),
        "scaled 0.7": lambda: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2,
                                            weights=(0.6, 0.4), lyapunov_scale=0.7,
                                            h2_strictly_proper=strict, **kw()),
    }


def main(argv: list[str]) -> None:
    warnings.simplefilter("ignore")
    tolerances = [float(a) for a in argv] or list(DEFAULT_TOLERANCES)
    log: list[tuple[float, int]] = []
    solve = lmis._Problem.solve

    def logged(self, values, opts):
        res = solve(self, values, opts)
        log.append((opts.solver_tol, res.iterations))
        return res

    lmis._Problem.solve = logged
    gp = generalized_plant(Reading())
    default = scaling.PROBE_TOL
    try:
        for tol in tolerances:
            scaling.PROBE_TOL = tol   # the module constant the probe reads, for this run only
            for name, design in designs(gp).items():
                log.clear()
                start = time.perf_counter()
                d = design()
                print(f"probe tol {tol:g}  {name:10s} primal {d.info.certificate.primal:.9g} "
                      f"bounds {d.gamma1_bound} {d.gamma2_bound} iterations {d.iterations} "
                      f"solves {log} wall {time.perf_counter() - start:.2f} s", flush=True)
    finally:
        scaling.PROBE_TOL = default
        lmis._Problem.solve = solve


if __name__ == "__main__":
    main(sys.argv[1:])
