"""Timing benchmark of the LMI engine on the beam's generalized plant (not a pytest module).

Run: .venv/bin/python tests/benchmark_synthesis.py
Prints median solve_time / wall_time over 5 runs of hinfsyn_lmi, h2syn_lmi
(h2_strictly_proper=True) and h2hinfsyn_lmi((0.6, 0.4)), then a lyapunov_scale sweep over
np.arange(1, 101) / 10 with condition=False, serially and with a 2-process Pool (each worker
re-uses its own compiled cvxpy problem through the engine's per-process cache). The
engine's probe cache is cleared before every timed design and before each sweep, so every
timed design pays its scaling probe; sweep points take theirs at alpha = 1, as
``paperlib.sweeps.alpha_sweep`` does (one probe per process; ``--own-probe``: one per point).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from paperlib.plant import Reading, generalized_plant  # noqa: E402
from paperlib import synthesis  # noqa: E402
from paperlib.synthesis import SynthesisError, h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi  # noqa: E402

RUNS = 5
# as paperlib.sweeps.alpha_sweep: every point takes its scaling probe at alpha = 1
# (`--own-probe` on the command line: a probe per point)
PROBE_SCALE = None if "--own-probe" in sys.argv else 1.0
ALPHAS = np.arange(1, 101) / 10
_GP = None


def _gp():
    global _GP
    if _GP is None:
        _GP = generalized_plant(Reading())
    return _GP


def _sweep_point(alpha: float):
    warnings.simplefilter("ignore")
    gp = _gp()
    t0 = time.perf_counter()
    try:
        d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.6, 0.4),
                          lyapunov_scale=float(alpha), h2_strictly_proper=True, condition=False,
                          probe_lyapunov_scale=PROBE_SCALE)
        return float(alpha), d.solve_time, d.wall_time, None
    except SynthesisError as exc:
        return float(alpha), float("nan"), time.perf_counter() - t0, type(exc).__name__


def _report_sweep(label: str, results, total: float) -> None:
    ok = [r for r in results if r[3] is None]
    errs = [r for r in results if r[3] is not None]
    ratio = np.mean([w / s for _, s, w, _ in ok if s > 0]) if ok else float("nan")
    print(f"sweep {label}: {len(results)} points, total wall {total:.2f} s, "
          f"{len(ok)} designs, {len(errs)} errors "
          f"({sorted({e[3] for e in errs})}), mean wall/solve per point {ratio:.2f}")
    if ok:
        print(f"    per point: median solve {np.median([r[1] for r in ok]):.3f} s, "
              f"median wall {np.median([r[2] for r in ok]):.3f} s")


def main() -> None:
    warnings.simplefilter("ignore")
    gp = _gp()
    print(f"beam generalized plant: {gp.P.nstates} states, nmeas {gp.nmeas}, nz2 {gp.nz2}, "
          f"cpus {os.cpu_count()}")
    calls = {
        "hinfsyn_lmi": lambda: hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon),
        "h2syn_lmi(strictly_proper)": lambda: h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon,
                                                        h2_strictly_proper=True),
        "h2hinfsyn_lmi(0.6,0.4)": lambda: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2,
                                                        weights=(0.6, 0.4),
                                                        h2_strictly_proper=True),
    }
    for name, call in calls.items():
        st, wt = [], []
        for _ in range(RUNS):
            d = call()                         # a fresh Synthesizer: every run compiles, probes
            st.append(d.solve_time)
            wt.append(d.wall_time)
        print(f"{name:28s} median solve_time {np.median(st):.3f} s, median wall_time "
              f"{np.median(wt):.3f} s ({RUNS} runs; first wall {wt[0]:.3f} s); {d.summary()}; "
              f"conditioning {d.info.conditioning}, certificate gap {d.info.certificate.gap:.1e}")

    t0 = time.perf_counter()
    serial = [_sweep_point(a) for a in ALPHAS]
    _report_sweep("serial", serial, time.perf_counter() - t0)

    ctx = mp.get_context("fork")
    t0 = time.perf_counter()
    with ctx.Pool(2) as pool:
        par = pool.map(_sweep_point, ALPHAS, chunksize=10)
    _report_sweep("Pool(2)", par, time.perf_counter() - t0)


if __name__ == "__main__":
    main()
