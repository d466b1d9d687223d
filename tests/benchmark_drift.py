"""What makes the beam's LMI optimum drift: a controller pole escaping to infinity (not a test).

Run from the repository root::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_drift.py

For the beam's H-inf-alone, H2-alone and scaled-Lyapunov (0.6, 0.4; alpha = 0.7) problems,
the LMI optimum itself (``condition=False``) is computed with the solver stopped earlier and
later (gap tolerance 1e-6 and 1e-7, the default 1e-8, and solver_tol 1e-9). Each line
prints the optimum (certificate primal, user units), the iterations, the three fastest
controller poles, cond(I - XY) at the reconstructed point and the two slowest closed-loop
poles. A last block repeats the scaled problem with the decay-rate floor of
``SynthesisOptions.decay_rate`` (5e-3 rad/s, half of W_s's pole).

Measured 2026-12-17 (2 cores, default OpenBLAS):

- H-inf: the further the solver goes, the lower the optimum (0.0132275 -> 0.0132072 in
  gamma1^2) and the faster the controller's fastest pole: 5.3e6, 3.6e7, 6.1e7, 4.8e8 rad/s,
  with cond(I - XY) 4e13 .. 9e15. The infimum is approached by controllers with a pole
  going to infinity; it has no minimizer, so "the optimal controller" is where the solver
  stopped.
- H2: the fastest pole 606 -> 1.4e5 rad/s, the slowest closed-loop pair 0.0049 -> 0.0030
  rad/s (toward the origin).
- scaled, alpha = 0.7: fastest pole 927 -> 7.1e4 rad/s, slowest closed-loop pair 0.0107 ->
  0.0037 rad/s, optimum 0.026297 -> 0.026027 (-1 %).
- With the decay-rate floor of 5e-3 rad/s the slow pair stays at 0.0063 rad/s at every stop,
  the solves take 76-81 iterations (76-202 without), and the optimum moves by 4.4e-4 between
  the stops (1 % without); but it is 1.4 % higher than without the floor (0.026403 against
  0.026027) and the fastest controller pole still grows (2.3e3 -> 9.9e4 rad/s).

A second table asks whether the scaled-Lyapunov gain survives the floor: the index (LMI
optimum, probe at alpha = 1 as in the alpha search) at alpha = 1, 0.8, 0.7, 0.5 for floors
0, 2e-3 and 5e-3 rad/s. Measured: the reduction at alpha = 0.8 is 1.48 %, 1.44 % and 1.34 %
(alpha = 0.7: 1.49, 1.42, 1.20 %); the floor raises every index (alpha = 1 by 0.31 % and
0.94 %) and the slowest closed-loop pole follows it (alpha = 1: 0.0045, 0.0060, 0.0100 rad/s).
So the scaled-Lyapunov gain is not an artefact of the slow pair drifting toward the origin.

Remedies tried while measuring this, none adopted (the code is not in the repository): a
bound trace(X) + trace(Y) <= R in the scaled coordinates (optima at R = 3e4, 1e5, 3e5 not
even convex in R, so the solver's answers were off by >= 1e-3 while reporting a gap of
5e-7); the beam's rigid-body poles shifted off the imaginary axis
(``paperlib.plant.regularized``, shift 0.01 and 1e-3: the H-inf optimum still moved by 3e-4
between tolerances); a pole disk |s| <= 1e4 rad/s as an LMI region sharing the Lyapunov
matrix (gamma1 0.27-0.28 against 0.115: the shared matrix makes it far too conservative).
"""
from __future__ import annotations

import os
import sys
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from paperlib.plant import Reading, generalized_plant  # noqa: E402
from paperlib.synthesis import Synthesizer, h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi  # noqa: E402

STOPS = (("gap_tol 1e-6", dict(gap_tol=1e-6)), ("gap_tol 1e-7", dict(gap_tol=1e-7)),
         ("default", {}), ("solver_tol 1e-9", dict(solver_tol=1e-9)))


def problems(gp):
    """name -> design function of the options."""
    kw = dict(h2_strictly_proper=gp.h2_strictly_proper)
    scaled = dict(weights=(0.6, 0.4), lyapunov_scale=0.7, **kw)
    return {
        "hinf": lambda **o: hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, **o),
        "h2": lambda **o: h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon, **kw, **o),
        "scaled 0.7": lambda **o: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, **scaled, **o),
        "scaled 0.7, decay 5e-3": lambda **o: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2,
                                                             decay_rate=5e-3, **scaled, **o),
    }


def main() -> None:
    warnings.simplefilter("ignore")
    gp = generalized_plant(Reading())
    print(f"{'problem':>22s} {'stop':>16s} {'optimum':>11s} {'iter':>5s} "
          f"{'fastest controller poles [rad/s]':>34s} {'cond(I-XY)':>10s} "
          f"{'slowest closed-loop [rad/s]':>28s}")
    for name, design in problems(gp).items():
        for label, stop in STOPS:
            d = design(condition=False, synthesizer=Synthesizer(store=None), **stop)
            pk = np.sort(np.abs(np.linalg.eigvals(d.K.A)))[-3:]
            cl = np.sort(np.abs(np.linalg.eigvals(d.closed_loop.A)))[:2]
            print(f"{name:>22s} {label:>16s} {d.info.certificate.primal:11.8f} "
                  f"{d.iterations:5d} {'  '.join(f'{p:9.3g}' for p in pk):>34s} "
                  f"{d.info.cond_I_minus_XY:10.2g} {'  '.join(f'{p:8.4g}' for p in cl):>28s}",
                  flush=True)
    alpha_table(gp)


def alpha_table(gp) -> None:
    """Index at alpha = 1, 0.8, 0.7, 0.5 under decay-rate floors 0, 2e-3, 5e-3 rad/s."""
    print("\nindex (0.6 gamma1^2 + 0.4 gamma2^2, LMI optimum, probe at alpha = 1) and its "
          "reduction against alpha = 1")
    for sigma in (0.0, 2e-3, 5e-3):
        cells, base = [], None
        for alpha in (1.0, 0.8, 0.7, 0.5):
            d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=(0.6, 0.4),
                              lyapunov_scale=alpha, probe_lyapunov_scale=1.0,
                              h2_strictly_proper=gp.h2_strictly_proper, condition=False,
                              decay_rate=sigma, synthesizer=Synthesizer(store=None))
            index = d.info.certificate.primal
            base = index if base is None else base
            slow = np.sort(np.abs(np.linalg.eigvals(d.closed_loop.A)))[0]
            cells.append(f"alpha {alpha:g}: {index:.6f} ({100 * (1 - index / base):+.2f} %, "
                         f"slowest pole {slow:.4f})")
        print(f"floor {sigma:g} rad/s: " + "; ".join(cells), flush=True)


if __name__ == "__main__":
    main()
