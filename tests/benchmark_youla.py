"""Wall and CPU time of the three designs at alpha1 = 0.6 and the Youla convergence study (not a test).

Run: ``PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_youla.py [sizes...]``
(default sizes 4 8 12 16 24 32). Prints, for the beam's default reading: the common-Lyapunov
(eq. 33) and scaled (eq. 40-41, alpha = 0.7) designs, the Youla design per basis size (poles
log-spaced over 1e-3..1e3 rad/s, sampled H-inf constraint), the dual lower bound (2^15 and
2^16 points) and the bracket index_upper / index_lower - 1. CPU time is quoted beside the wall
time because the machine is shared (wall time depends on its load).
"""
import sys
import time
import warnings

warnings.simplefilter("ignore")

from paperlib.plant import Reading, generalized_plant  # noqa: E402
from paperlib.synthesis import h2hinfsyn_lmi, mixed_index  # noqa: E402
from paperlib.synthesis.youla import (central_controller, log_spaced_poles,  # noqa: E402
                                      mixed_lower_bound, orthonormal_basis, youla_h2hinf)


def timed(f):
    w, c = time.perf_counter(), time.process_time()
    out = f()
    return out, time.perf_counter() - w, time.process_time() - c


sizes = [int(a) for a in sys.argv[1:]] or [4, 8, 12, 16, 24, 32]
gp = generalized_plant(Reading())
w = (0.6, 0.4)
kw = dict(h2_strictly_proper=gp.h2_strictly_proper, condition=False)
c, tw, tc = timed(lambda: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=w, **kw))
print(f"common Lyapunov   bound {mixed_index(*w, c.gamma1_bound, c.gamma2_bound):.6g} achieved "
      f"{mixed_index(*w, c.gamma1, c.gamma2):.6g}  wall {tw:.2f} s cpu {tc:.2f} s")
s, tw, tc = timed(lambda: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=w,
                                        lyapunov_scale=0.7, probe_lyapunov_scale=1.0, **kw))
print(f"scaled alpha=0.7  bound {mixed_index(*w, s.gamma1_bound, s.gamma2_bound):.6g} achieved "
      f"{mixed_index(*w, s.gamma1, s.gamma2):.6g}  wall {tw:.2f} s cpu {tc:.2f} s")
cc = central_controller(gp.P, 1, 1)
designs = {}
for n in sizes:
    b = orthonormal_basis(log_spaced_poles(n, 1e-3, 1e3))
    d, tw, tc = timed(lambda: youla_h2hinf(gp.P, 1, 1, gp.nz2, b, weights=w, central=cc,
                                           h2_strictly_proper=gp.h2_strictly_proper,
                                           hinf_method="sampled", samples_per_decade=8))
    designs[n] = d
    print(f"Youla N={n:3d}       index {d.index:.6g} (gamma1 {d.gamma1:.6g}, gamma2 "
          f"{d.gamma2:.6g}), K order {d.controller_order}, {d.iterations} it, wall {tw:.2f} s "
          f"cpu {tc:.2f} s", flush=True)
best = designs[max(designs)]
for ge in (15, 16):
    lb, tw, tc = timed(lambda: mixed_lower_bound(gp.P, 1, 1, gp.nz2, w, gp.h2_strictly_proper,
                                                 design=best, grid_exponent=ge, central=cc))
    print(f"lower bound 2^{ge}  grid value {lb.value:.6g} (half grid {lb.coarse_value:.6g}), "
          f"extrapolated {lb.extrapolated:.6g}, guarded {lb.guarded:.6g}; wall {tw:.2f} s "
          f"cpu {tc:.2f} s")
    for n, d in designs.items():
        print(f"   bracket at N={n:3d} against the guarded bound: "
              f"{100 * (d.index / lb.guarded - 1):.3f} %")
