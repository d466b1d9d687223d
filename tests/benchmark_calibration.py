"""Wall time of notebook 07's calibration (paperlib.calibration.calibrate), not a test.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_calibration.py [wide]``.
Without an argument: the committed settings of notebook 07 (2 structures, the 3 x 2 grid,
one refinement round of the best structure, the map over its two most influential scales, the
fit's alpha search); ``refine_all``: the same with every structure refined; ``full``: every
structure refined with the alpha search's quantities in the objective (``fit_alpha=True``,
the objective of the calibration issue, on the committed grid); ``wide``: the settings of
``calibration_wide=True``.

Measured 2026-12-18 (2 cores, quiet): committed 45.7 s, fit 'D_k free' W_u 0.01, sigma_n 1,
W_s gain 0.09, m 0.25, worst 0.175 (all 9 quantities); ``refine_all`` 58.4 s, which picks
'D_k = 0 with an H2 channel' (worst 0.152 on the 6 quantities it minimises, 0.189 on all 9);
``full`` 105.3 s, the committed fit again (worst 0.175), 'D_k = 0 with an H2 channel' at 0.429
(its best alpha is 1, not 0.7). So the committed shortcut returns the fit of the full
objective on this grid, and refining without the alpha quantities would not.

Prints the machine's load average before and after (the machine is shared: the time is only
meaningful together with it), the wall time, the number of evaluations and the fit.
"""
import os
import sys
import time
import warnings

warnings.simplefilter("ignore")

from paperlib import calibration as cb  # noqa: E402

wide = sys.argv[1:] == ["wide"]
full = sys.argv[1:] == ["full"]   # every structure refined, alpha quantities in the objective
refine_all = sys.argv[1:] == ["refine_all"] or full   # the committed grid, every structure refined
settings = (dict(structures=cb.WIDE_STRUCTURES, grid=cb.WIDE_COARSE_GRID, refine_all=True,
                 rounds=2, fit_alpha=True) if wide else
            dict(structures=cb.STRUCTURES, grid=cb.COARSE_GRID, refine_all=refine_all, rounds=1,
                 fit_alpha=full))
print("load average before:", os.getloadavg())
t0 = time.perf_counter()
cal = cb.calibrate(processes=2, **settings)
wall = time.perf_counter() - t0
print("load average after:", os.getloadavg())
label = "wide" if wide else "full" if full else "refine_all" if refine_all else "committed"
print(f"{label} calibration: {wall:.1f} s wall, "
      f"{len(cal.evaluations)} reading evaluations + {len(cal.fit.alpha.alphas)} alpha designs")
for name, e in sorted(cal.best.items(), key=lambda kv: kv[1].worst):
    print(f"  {name}: worst {e.worst:.3f} at {cb.describe_scales(e.reading)}; "
          f"ratios {e.ratios['gamma1']:.3f} / {e.ratios['gamma2']:.3f}")
fit = cal.fit
print("fit:", cal.best_structure, cb.describe_scales(fit.reading))
for n, b in fit.bound.items():
    print(f"  {n}: bound {b:.4g}, achieved {fit.achieved[n]:.4g}, deviation "
          f"{fit.deviations[n]:+.3f}")
print(f"  worst {fit.worst:.3f}; alpha band {fit.alpha.band}; reduction {fit.alpha.reduction:.4f}")
print("scale ranking:", cal.scale_ranking(), "map:", None if cal.map is None else cal.map.scales)
