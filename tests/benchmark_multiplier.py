"""Certified lower bound at alpha1 = 0.6 on the beam: value, bracket and CPU time against the
multiplier's fit settings (not a test).

Run: ``PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_multiplier.py [N]``
(N: Youla basis size of the upper bound and of the dual's start, default 32). Prints the
Youla design's achieved index, the gridded dual estimate (2^15 points, less twice its grid
error) and, per setting (ascent steps, grid exponent, Butterworth pairs, real poles), the
certified bound, the bracket index_upper / index_lower - 1 and the wall and CPU time of
:func:`paperlib.synthesis.multiplier.certified_lower_bound`. CPU time is quoted because the
machine is shared.
"""
import sys
import time
import warnings

warnings.simplefilter("ignore")

from paperlib.plant import Reading, generalized_plant  # noqa: E402
from paperlib.synthesis.multiplier import certified_lower_bound  # noqa: E402
from paperlib.synthesis.youla import (central_controller, log_spaced_poles,  # noqa: E402
                                      mixed_lower_bound, orthonormal_basis, youla_h2hinf)

n = int(sys.argv[1]) if len(sys.argv) > 1 else 32
gp = generalized_plant(Reading())
w = (0.6, 0.4)
cc = central_controller(gp.P, 1, 1)
d = youla_h2hinf(gp.P, 1, 1, gp.nz2, orthonormal_basis(log_spaced_poles(n, 1e-3, 1e3)), weights=w,
                 central=cc, h2_strictly_proper=gp.h2_strictly_proper, hinf_method="sampled",
                 samples_per_decade=8)
est = mixed_lower_bound(gp.P, 1, 1, gp.nz2, w, gp.h2_strictly_proper, design=d, grid_exponent=15,
                        central=cc)
print(f"Youla N={n}: index {d.index:.7g}; gridded estimate {est.guarded:.7g} "
      f"(bracket {100 * (d.index / est.guarded - 1):.3f} %)", flush=True)
for iterations, k, pairs, reals in [(0, 12, 6, 8), (10, 12, 6, 8), (20, 12, 6, 8), (40, 12, 6, 8),
                                    (80, 12, 6, 8), (40, 11, 6, 8), (40, 13, 6, 8),
                                    (40, 12, 4, 8), (40, 12, 8, 8), (40, 12, 6, 12)]:
    wall, cpu = time.perf_counter(), time.process_time()
    c = certified_lower_bound(gp.P, 1, 1, gp.nz2, w, gp.h2_strictly_proper, design=d, central=cc,
                              iterations=iterations, grid_exponent=k, pairs=pairs, reals=reals)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"steps {iterations:3d} grid 2^{k} pairs {pairs} reals {reals}: certified "
          f"{c.value:.7g} (grid {c.grid_estimate:.7g}), bracket {100 * (d.index / c.value - 1):.3f} %, "
          f"W states {c.multiplier_states}, wall {wall:.2f} s cpu {cpu:.2f} s", flush=True)
