"""Wall time per beam design, for the engine of whichever paperlib is imported (not a test).

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_design_time.py [--floor]``
(``--floor``: with the default reading's decay-rate floor, as the notebooks design; the
single-objective problems are then regular and get their Riccati controllers); for an older
commit, ``git worktree add /tmp/old <commit>`` and prefix ``PYTHONPATH=/tmp/old``. Five runs of
each design, median wall time; every run pays its scaling probe (the old engine's module
cache is cleared; the new one gets a fresh Synthesizer, or one shared Synthesizer with its
probes cleared, which re-uses only the compiled problems).
"""
import warnings; warnings.simplefilter("ignore")
import sys, time, numpy as np
import paperlib, paperlib.synthesis as syn
from paperlib.plant import Reading, generalized_plant
print("paperlib from", paperlib.__file__)
gp = generalized_plant(Reading())
new = hasattr(syn, "Synthesizer")
floor = {"decay_rate": gp.decay_rate} if "--floor" in sys.argv[1:] else {}
print("decay-rate floor:", floor.get("decay_rate", 0.0), "rad/s")
calls = {
 "hinfsyn_lmi": lambda kw: syn.hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, **kw),
 "h2syn_lmi": lambda kw: syn.h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon, h2_strictly_proper=True, **kw),
 "h2hinfsyn_lmi(0.6,0.4)": lambda kw: syn.h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.6,0.4), h2_strictly_proper=True, **kw),
}
modes = [("fresh", None)] + ([("shared compile", "shared")] if new else [])
for name, call in calls.items():
    for label, mode in modes:
        owner = syn.Synthesizer() if mode else None
        wt = []
        for _ in range(5):
            if not new: syn._PROBE_CACHE.clear()
            if owner is not None: owner.probes.clear()
            kw = dict(floor) if owner is None else dict(floor, synthesizer=owner)
            t = time.perf_counter(); d = call(kw); wt.append(time.perf_counter() - t)
        print(f"{name:24s} {label:15s} median wall {np.median(wt):.3f} s (runs {', '.join(f'{w:.2f}' for w in wt)}); {d.summary()}")
