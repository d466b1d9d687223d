"""The speed floors of the performance issue, measured and printed (not a test).

Run on a quiet machine from the repository root::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_speed.py            # everything
    OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_speed.py --no-reproduce

Prints, each as a median of ``--runs`` runs:

- ``make reproduce`` of every notebook, per notebook and in total, run on a fresh clone of
  this checkout (``git clone`` into a temporary folder, its own paperlib first on the path),
  so the repository itself is never rewritten;
- the paper's 100-point alpha search (alpha = 0.1:0.1:10, every point verified) on 2 workers,
  as notebook 05 runs it;
- the Pareto sweep of notebook 04 (21 points) on 2 workers;
- the mixed design at alpha = 0.7 (notebook 06's final controller), fresh synthesizer;
- the 2-worker speed-up of a sweep against the same points run serially, and the ratio of
  wall time to solver time per point.

CPU seconds (user + system, this process and its children) are printed beside wall times:
on a loaded machine they are the steadier number.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def timed(call):
    t, c = time.perf_counter(), cpu_seconds()
    out = call()
    return out, time.perf_counter() - t, cpu_seconds() - c


def reproduce_once() -> tuple[dict[str, float], float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "repo"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        env = dict(os.environ, PYTHONPATH=str(clone))
        c0 = cpu_seconds()
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "paperlib.reproduce"], cwd=clone, env=env,
                             capture_output=True, text=True)
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
        if out.returncode != 0:
            raise SystemExit(f"reproduce failed:\n{out.stdout}\n{out.stderr}")
        times = {m.group(1): float(m.group(2))
                 for m in re.finditer(r"done\s+notebooks/(\S+)\.ipynb in ([0-9.]+) s", out.stdout)}
        return times, wall, cpu


def bench_reproduce(runs: int) -> None:
    from paperlib.reproduce import BUDGET_CORE, BUDGET_TOTAL, BUDGETS

    results = [reproduce_once() for _ in range(runs)]
    names = sorted(results[0][0])
    print(f"make reproduce, {runs} run(s) on a fresh clone, median [s] (runs), budget:")
    for name in names:
        vals = [r[0][name] for r in results]
        budget = BUDGETS.get(name[:2])
        note = "" if budget is None else f"   budget {budget:g} s: " + (
            "within" if np.median(vals) <= budget else "OVER")
        print(f"  {name:28s} {np.median(vals):6.1f}   ({', '.join(f'{v:.1f}' for v in vals)})"
              + note)
    core = [sum(t for k, t in r[0].items() if k[:2] <= "07") for r in results]
    print(f"  {'notebooks 01-07, summed':28s} {np.median(core):6.1f}   (the 2-lane run overlaps "
          f"them; budget {BUDGET_CORE:g} s for their run)")
    walls, cpus = [r[1] for r in results], [r[2] for r in results]
    print(f"  {'total (wall, 2 lanes)':28s} {np.median(walls):6.1f}   "
          f"({', '.join(f'{v:.1f}' for v in walls)}); CPU {np.median(cpus):.0f} s; budget "
          f"{BUDGET_TOTAL:g} s: {'within' if np.median(walls) <= BUDGET_TOTAL else 'OVER'}")


def bench_designs(runs: int) -> None:
    warnings.simplefilter("ignore")
    from paperlib.plant import Reading, generalized_plant
    from paperlib.sweeps import alpha_sweep, pareto_sweep, successful
    from paperlib.synthesis import h2hinfsyn_lmi

    gp = generalized_plant(Reading())
    args = (gp.P, gp.nmeas, gp.ncon, gp.nz2)
    # the notebooks' designs: the reading's decay-rate floor included
    kw = dict(h2_strictly_proper=gp.h2_strictly_proper, decay_rate=gp.decay_rate)
    alphas = np.round(np.arange(1, 101) * 0.1, 1)
    a1 = np.round(np.linspace(0.0, 1.0, 21), 10)

    def row(label, samples):
        walls, cpus = [s[1] for s in samples], [s[2] for s in samples]
        print(f"{label:44s} median wall {np.median(walls):6.2f} s "
              f"({', '.join(f'{w:.2f}' for w in walls)}); CPU {np.median(cpus):.1f} s")

    samples = [timed(lambda: alpha_sweep(*args, alphas, weights=(0.6, 0.4), processes=2,
                                          progress=False,
                                          condition=False, **kw)) for _ in range(runs)]
    n_ok = len(successful(samples[-1][0]))
    row(f"alpha search, 100 points ({n_ok} verified), 2 workers", samples)
    samples = [timed(lambda: pareto_sweep(*args, a1, processes=2, progress=False,
                                          condition=False, **kw))
               for _ in range(runs)]
    row(f"Pareto sweep, 21 points ({len(successful(samples[-1][0]))} verified), 2 workers",
        samples)
    samples = [timed(lambda: h2hinfsyn_lmi(*args, weights=(0.6, 0.4), lyapunov_scale=0.7, **kw))
               for _ in range(max(runs, 5))]
    row("mixed design, alpha = 0.7 (fresh synthesizer)", samples)

    sub = alphas[::5]
    par = timed(lambda: alpha_sweep(*args, sub, weights=(0.6, 0.4), processes=2,
                                    progress=False,
                                    condition=False, **kw))
    ser = timed(lambda: alpha_sweep(*args, sub, weights=(0.6, 0.4), processes=1, progress=False,
                                    condition=False, **kw))
    ratio = [p.wall_time / p.solve_time for p in successful(ser[0]) if p.solve_time > 0]
    print(f"sweep of {sub.size} points: serial {ser[1]:.2f} s, 2 workers {par[1]:.2f} s, "
          f"speed-up {ser[1] / par[1]:.2f}x; wall/solver time per point: median "
          f"{np.median(ratio):.3f}, max {np.max(ratio):.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--no-reproduce", action="store_true")
    parser.add_argument("--no-designs", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    print(f"{os.cpu_count()} CPU(s), load average {os.getloadavg()[0]:.2f} at start")
    if not args.no_reproduce:
        bench_reproduce(args.runs)
    if not args.no_designs:
        bench_designs(args.runs)


if __name__ == "__main__":
    main()
