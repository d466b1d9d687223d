"""Wall time of notebook 07's calibration (paperlib.calibration.calibrate), not a test.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_calibration.py [mode]``.
Without an argument: the committed settings of notebook 07 (2 structures, the 3 x 2 grid,
one refinement round of the best structure with all nine quantities in the objective, an
alpha search on :data:`~paperlib.calibration.ALPHA_FIT_GRID` per candidate, the map over its
two most influential scales, the fit's alpha search); ``five``: the same with the five
fixed-weight quantities only in the objective (``fit_alpha=False``, the committed run until
2026-12-25); ``refine_all``: the committed settings with every structure refined; ``full``:
every structure refined with the wide run's alpha grid in the objective; ``wide``: the
settings of ``calibration_wide=True``.

Measured 2026-12-25 (2 cores, quiet, fresh design store): committed 40.2 s (31.1 s for
``five``; 56.2 s before a candidate whose five quantities cannot win skipped its alpha search),
the same fit in both: 'D_k free' W_u 0.01, sigma_n 1, W_s gain 0.09, m 0.25, worst 0.175 over
all nine quantities, ranking W_s gain, sigma_n, W_u, m. Earlier (2026-12-18, the objective of
five): ``refine_all`` 58.4 s picked 'D_k = 0 with an H2 channel' (worst 0.152 on the
quantities it minimised, 0.189 on all nine); ``full`` 105.3 s gave the committed fit again
(0.175) and that structure 0.429 (its best alpha is 1, not 0.7).

Prints the machine's load average before and after (the machine is shared: the time is only
meaningful together with it), the wall time, the number of evaluations and the fit.
"""
import os
import sys
import tempfile
import time
import warnings

warnings.simplefilter("ignore")

from paperlib import calibration as cb  # noqa: E402
from paperlib.paths import STORE_ENV  # noqa: E402

# a fresh design store, as `make reproduce` gives notebook 07 (a reading's mixed design is its
# alpha search's point at alpha = 1: one design, made once)
os.environ.setdefault(STORE_ENV, tempfile.mkdtemp(prefix="benchmark-calibration-"))

mode = sys.argv[1] if len(sys.argv) > 1 else "committed"
committed = dict(structures=cb.STRUCTURES, grid=cb.COARSE_GRID, refine_all=False, rounds=1)
settings = {"committed": committed,
            "five": dict(committed, fit_alpha=False),
            "refine_all": dict(committed, refine_all=True),
            "full": dict(committed, refine_all=True, fit_alphas=cb.WIDE_ALPHA_FIT_GRID),
            "wide": dict(structures=cb.WIDE_STRUCTURES, grid=cb.WIDE_COARSE_GRID, refine_all=True,
                         rounds=2, fit_alphas=cb.WIDE_ALPHA_FIT_GRID)}[mode]
print("load average before:", os.getloadavg())
t0 = time.perf_counter()
cal = cb.calibrate(processes=2, **settings)
wall = time.perf_counter() - t0
print("load average after:", os.getloadavg())
print(f"{mode} calibration: {wall:.1f} s wall, "
      f"{len(cal.evaluations)} reading evaluations + {len(cal.fit.alpha.alphas)} alpha designs")
hist = [e for h in cal.history.values() for e in h]
n_alpha = sum(e.alpha is not None for e in hist)
print(f"search candidates: {len(hist)}, with an alpha search: {n_alpha}")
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
