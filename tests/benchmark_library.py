"""Benchmark of the LMI engine on the plant library tests/benchlib (not a pytest module).

Run: python tests/benchmark_library.py [--only NAME[,NAME]] [--max-states N] [--jobs 1|2]
                                       [--kind hinf|h2] [--timeout S] [--record]
                                       [--option KEY=VALUE ...]

For every problem (plant, kind) with a reference in tests/benchlib/references.json it calls
paperlib.synthesis.hinfsyn_lmi / h2syn_lmi with default options, re-verifies the returned
controller on the original plant with tests/benchlib/norms.py (independent of paperlib) and
compares that achieved norm with the reference (a verified achievable value from SLICOT on a
regularized plant, see tests/benchlib/make_references.py). It prints a table, the fraction
within 0.5 % of the reference, every miss with its numbers, and the serious failures:
designs returned with an achieved norm more than 2 % above the reference (or an unstable
closed loop), and exceptions that are not paperlib.errors.SynthesisError.

Problems whose reference did not settle under decreasing regularization (the value still
moved, e.g. an infimum of 0 not attained) are run and listed apart; they are not in the
fractions, since their reference is only a loose upper bound on the optimum.

--record writes the whole output, with date and commit, to tests/benchlib/last_run.txt.
--option passes an engine option to every design (a SynthesisOptions field; the value is
read as a Python literal, e.g. ``--option io_scale=False --option solver_tol=1e-9``), to
measure how an option moves the whole library.

Measured 2026-12-17 (2 cores, default OpenBLAS): defaults 149 / 156 within 0.5 %, 3 serious
failures (AC7 H-inf +3.2 %, FS H2 +2.2 %, ROC2 H-inf +14.8 %). 2026-12-18, with the exact
H-inf optimum of :mod:`paperlib.synthesis.riccati`: the same 149 / 156 and the same three
(AC7 +3.4 %, FS +2.7 %, ROC2 +14.9 %: none is a regular problem, D12 or D21 is rank
deficient); 11 of the 92 H-inf designs carry the exact bracket, none contradicted by a
re-verified level or a reference, and the solver's own optimum lay a median 0.001 %, at most
0.11 % above it (``tests/benchlib/last_run.txt``). Without the input/output and
exogenous scaling (``io_scale=False``) those three came out at +0.30 %, +2.4 % and +0.34 %,
but the library as a whole got worse (134 / 156 = 85.9 % within 0.5 %, FS H2 still serious)
and so did the beam's designs (H-inf bound 0.11541 against 0.11509, mixed (0.6, 0.4)
index 0.026792 against 0.026457): where the LMI infimum is approached only by growing
variables, the point where the solver stops depends on the normalisation, and no
normalisation tried is best everywhere.

2026-12-24 (another machine, 1.8x faster), c9c033b: 152 / 156 within 0.5 % and no serious
failure at a settled reference. AC7 H-inf (+2.2 %) and ROC2 H-inf (+1.9 %) came down to
+1.2 % and +0.75 % by the optimisation stage's re-solves in the coordinates balancing its own
optimum (``resolve_passes``: 157 designs re-solved, 13 gaining more than 1e-3). 8 of the 88 H2
designs now carry the exact H2 optimum (:mod:`paperlib.synthesis.h2exact`; the solver's own
optimum at most 0.017 % above it) and 12 of the 90 H-inf designs the two-Riccati bracket; 15
certificates are contradicted by their own design's verified level (6 at settled
references). Sum of design times 152 s (175 s with the re-solves alone, 133 s before them).
2026-12-25 (a79e520, a slower machine: 123 s wall, sum 242 s): the same 152 / 156 and no
serious failure at a settled reference; 23 certificates contradicted (14 at settled
references) now that the exact optimum's upper end counts as a reached level too.
"""
from __future__ import annotations

import argparse
import datetime
import io
import multiprocessing as mp
import os
import platform
import signal
import subprocess
import sys
import time
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

WITHIN = 0.005      # "within 0.5 %"
SERIOUS = 0.02      # a returned design more than 2 % above the reference
RESOLVE_REPORT = 1e-3   # a re-solve's gain flagged in the table


class _Timeout(Exception):
    pass


def _alarm(signum, frame):  # noqa: ARG001
    raise _Timeout()


def run_problem(rec: dict, timeout: float | None = None, options: dict | None = None) -> dict:
    """Design one problem with the engine; the outcome with independent verification."""
    warnings.simplefilter("ignore")
    import numpy as np

    from paperlib.errors import SynthesisError
    from paperlib.synthesis import h2syn_lmi, hinfsyn_lmi
    from tests.benchlib import load_plants
    from tests.benchlib.norms import verify

    plant = load_plants()[rec["plant"]]
    kind = rec["kind"]
    out = dict(plant=rec["plant"], kind=kind, nx=rec["nx"], reference=rec["reference"],
               settled=rec.get("settled", False), bound=None, engine_achieved=None,
               achieved=None, rel=None, status="", error=None, untyped=False, stable=None,
               exact=None, solver_level=None, resolve_changes=(), contradicted=False)
    fn = hinfsyn_lmi if kind == "hinf" else h2syn_lmi
    t0 = time.perf_counter()
    if timeout:
        signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(int(timeout))
    try:
        d = fn(plant.statespace(), plant.ny, plant.nu, **(options or {}))
    except _Timeout:
        out.update(status="timeout", error=f"timeout after {timeout:.0f} s")
    except SynthesisError as exc:
        out.update(status=type(exc).__name__, error=" ".join(str(exc).split())[:300])
    except Exception as exc:  # noqa: BLE001 -- an untyped error is itself a finding
        out.update(status="UNTYPED " + type(exc).__name__,
                   error=" ".join(str(exc).split())[:300], untyped=True)
    else:
        out["bound"] = d.gamma1_bound if kind == "hinf" else d.gamma2_bound
        out["engine_achieved"] = d.gamma1 if kind == "hinf" else d.gamma2
        cert = d.info.certificate
        out["solver_level"] = float(np.sqrt(max(cert.primal, 0.0)))
        out["defect"] = cert.dual_defect
        out["resolve_changes"] = d.info.resolve_changes
        out["contradicted"] = cert.contradicted_by is not None
        if cert.exact is not None:    # levels gamma of the exact bracket
            out["exact"] = (float(np.sqrt(cert.exact.lower)), float(np.sqrt(cert.exact.upper)))
        K = d.K
        v = verify(plant, K.A, K.B, K.C, K.D, kind)
        out["stable"] = v["stable"]
        out["achieved"] = v["achieved"]
        out["status"] = "design" if v["stable"] else "design UNSTABLE"
        if v["achieved"] is not None:
            out["rel"] = v["achieved"] / rec["reference"] - 1
    finally:
        if timeout:
            signal.alarm(0)
    out["time"] = time.perf_counter() - t0
    return out


def _worker(args):
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return run_problem(*args)


def _parse_options(items: list[str]) -> dict:
    """``["KEY=VALUE", ...]`` -> {KEY: literal VALUE}, each KEY a SynthesisOptions field."""
    import ast
    import dataclasses

    from paperlib.synthesis import SynthesisOptions
    fields = {f.name for f in dataclasses.fields(SynthesisOptions)}
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in fields:
            raise SystemExit(f"--option {item!r}: expected KEY=VALUE with KEY one of "
                             f"{', '.join(sorted(fields))}")
        out[key] = ast.literal_eval(value)
    SynthesisOptions(**out)     # validated before any design runs
    return out


def _g(x) -> str:
    return "-" if x is None else f"{x:.6g}"


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:+.3f}%"


def classify(r: dict) -> str:
    """'within', 'miss', 'serious' for one outcome."""
    if r["untyped"]:
        return "serious"
    if r["status"].startswith("design"):
        if not r["stable"] or r["rel"] is None or r["rel"] > SERIOUS:
            return "serious"
        return "within" if r["rel"] <= WITHIN else "miss"
    return "miss"       # a typed error (or timeout): a miss, not a wrong answer


def report(results: list[dict], total: float, out) -> dict:
    p = lambda *a: print(*a, file=out)  # noqa: E731
    hdr = (f"{'plant':<10} {'kind':<4} {'nx':>3} {'reference':>12} {'eng.bound':>12} "
           f"{'eng.achvd':>12} {'achieved':>12} {'rel.diff':>9} {'time':>7}  status")
    p(hdr)
    p("-" * len(hdr))
    for r in results:
        flag = "" if r["settled"] else "  [reference not settled]"
        if r.get("defect") is not None:
            flag += f"  [dual defect {r['defect']:.1e}]"
        if r.get("resolve_changes") and min(r["resolve_changes"]) < -RESOLVE_REPORT:
            flag += f"  [re-solved {min(r['resolve_changes']):+.1e}]"
        if r.get("contradicted"):
            flag += "  [dual contradicted]"
        p(f"{r['plant']:<10} {r['kind']:<4} {r['nx']:>3} {_g(r['reference']):>12} "
          f"{_g(r['bound']):>12} {_g(r['engine_achieved']):>12} {_g(r['achieved']):>12} "
          f"{_pct(r['rel']):>9} {r['time']:>6.1f}s  {r['status']}{flag}")
    p("")
    p("rel.diff = achieved / reference - 1; 'achieved' is the engine's controller re-verified on")
    p("the original plant by tests/benchlib/norms.py; 'eng.achvd' is the engine's own number.")
    settled = [r for r in results if r["settled"]]
    loose = [r for r in results if not r["settled"]]
    cls = {id(r): classify(r) for r in results}
    n = len(settled)
    within = [r for r in settled if cls[id(r)] == "within"]
    misses = [r for r in settled if cls[id(r)] != "within"]
    serious = [r for r in settled if cls[id(r)] == "serious"]
    serious_loose = [r for r in loose if cls[id(r)] == "serious"]
    errors = [r for r in settled if not r["status"].startswith("design")]
    p("")
    p(f"problems: {len(results)} ({n} with a settled reference, {len(loose)} not settled); "
      f"total wall time {total:.1f} s, sum of design times "
      f"{sum(r['time'] for r in results):.1f} s")
    frac = len(within) / n if n else float("nan")
    p(f"within 0.5 % of the reference: {len(within)} / {n} = {100 * frac:.1f} % "
      f"(goal >= 95 %)")
    p(f"typed errors / timeouts among them: {len(errors)}")
    p(f"serious failures (design > 2 % above the reference, unstable, or untyped exception): "
      f"{len(serious)} (settled references); {len(serious_loose)} more above a not-settled "
      f"reference (listed below with it)")
    p("")
    p(f"misses ({len(misses)}):")
    for r in misses:
        p(f"  {r['plant']} {r['kind']} nx={r['nx']}: reference {_g(r['reference'])}, "
          f"bound {_g(r['bound'])}, achieved {_g(r['achieved'])} ({_pct(r['rel'])}), "
          f"{r['status']}{': ' + r['error'] if r['error'] else ''}")
    if serious or serious_loose:
        p("")
        p(f"serious failures ({len(serious)} + {len(serious_loose)} at not-settled references):")
        for r in serious + serious_loose:
            p(f"  {r['plant']} {r['kind']}: reference {_g(r['reference'])}, achieved "
              f"{_g(r['achieved'])} ({_pct(r['rel'])}), {r['status']}"
              f"{': ' + r['error'] if r['error'] else ''}"
              f"{'' if r['settled'] else ' [reference not settled]'}")
    if loose:
        p("")
        p(f"not settled ({len(loose)}; the reference still moved with the regularization, "
          f"so it is only an upper bound; not in the fraction):")
        for r in loose:
            p(f"  {r['plant']} {r['kind']}: reference {_g(r['reference'])}, achieved "
              f"{_g(r['achieved'])} ({_pct(r['rel'])}), {r['status']}"
              f"{': ' + r['error'] if r['error'] else ''}")
    _report_exact(results, p)
    _report_resolves(results, p)
    _report_contradicted(results, p)
    return dict(n=n, within=len(within), fraction=frac, misses=len(misses),
                serious=len(serious), errors=len(errors))


def _report_resolves(results: list[dict], p) -> None:
    """How the optimisation stage's re-solves (``resolve_passes``) moved the designs."""
    done = [r for r in results if r.get("resolve_changes")]
    first = [r["resolve_changes"][0] for r in done]
    p("")
    p(f"re-solves in rebalanced coordinates: {len(done)} designs; the first lowered the "
      f"objective by more than {RESOLVE_REPORT:g} on {sum(c < -RESOLVE_REPORT for c in first)}, "
      f"raised it (discarded) on {sum(c > 0 for c in first)}; "
      f"{sum(len(r['resolve_changes']) for r in done)} re-solves in all")


def _report_contradicted(results: list[dict], p) -> None:
    """The designs whose certificate's dual a reached level contradicts: their own verified
    level or the exact optimum's upper end (``Certificate.contradicted_by``), by reference
    class."""
    bad = [r for r in results if r.get("contradicted")]
    p(f"certificates whose dual value a reached level (own loop or exact optimum) contradicts: "
      f"{len(bad)} ({sum(r['settled'] for r in bad)} at settled references)")


def _report_exact(results: list[dict], p) -> None:
    """The designs certified by an exact optimum (two-Riccati bracket for H-inf, the H2
    Riccati solution for H2), per kind: how many, where the solver's own optimum stopped
    against it, and every contradiction with a verified level."""
    for kind, method in (("hinf", "two-Riccati bracket"), ("h2", "H2 Riccati solution")):
        done = [r for r in results if r["kind"] == kind and r["status"].startswith("design")]
        exact = [r for r in done if r["exact"] is not None]
        p("")
        p(f"exact optimum ({method}): {len(exact)} of {len(done)} {kind} designs")
        if not exact:
            continue
        excess = sorted(r["solver_level"] / r["exact"][1] - 1 for r in exact)
        p(f"  solver's optimum above the exact one (as a level gamma): median "
          f"{_pct(excess[len(excess) // 2])}, largest {_pct(excess[-1])}")
        bad = [r for r in exact if r["achieved"] is not None
               and r["exact"][0] > r["achieved"] * (1 + 1e-6)]
        over = [r for r in exact if r["exact"][0] > r["reference"] * (1 + 1e-6)]
        p(f"  lower end above the design's re-verified level (impossible): {len(bad)}; "
          f"above the library's reference: {len(over)}")
        for r in bad + over:
            p(f"    {r['plant']}: bracket {_g(r['exact'][0])} .. {_g(r['exact'][1])}, achieved "
              f"{_g(r['achieved'])}, reference {_g(r['reference'])}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="LMI engine on the COMPleib benchmark library")
    ap.add_argument("--only", default=None, help="plant name(s), comma separated")
    ap.add_argument("--max-states", type=int, default=None)
    ap.add_argument("--kind", choices=("hinf", "h2"), default=None)
    ap.add_argument("--jobs", type=int, default=2, help="processes (at most 2)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per design")
    ap.add_argument("--record", action="store_true",
                    help="also write the output to tests/benchlib/last_run.txt")
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                    help="engine option for every design (repeatable)")
    a = ap.parse_args(argv)
    options = _parse_options(a.option)
    from tests.benchlib import problems
    kinds = (a.kind,) if a.kind else ("hinf", "h2")
    probs = problems(max_states=a.max_states, only=a.only, kinds=kinds)
    jobs = max(1, min(a.jobs, 2))
    t0 = time.perf_counter()
    work = [(r, a.timeout, options) for r in probs]
    if jobs > 1:
        os.environ["OMP_NUM_THREADS"] = "1"
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
        with mp.get_context("spawn").Pool(jobs) as pool:
            results = pool.map(_worker, work, chunksize=1)
    else:
        results = [run_problem(*w) for w in work]
    total = time.perf_counter() - t0
    buf = io.StringIO()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "paperlib"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    print(f"benchmark_library.py {' '.join(argv if argv is not None else sys.argv[1:])}",
          file=buf)
    print(f"date {datetime.datetime.now().isoformat(timespec='seconds')}, commit {commit}"
          f"{' (paperlib modified)' if dirty else ''}, {platform.node()}, "
          f"python {platform.python_version()}, jobs {jobs}", file=buf)
    print("", file=buf)
    summary = report(results, total, buf)
    text = buf.getvalue()
    print(text, end="")
    if a.record:
        with open(os.path.join(ROOT, "tests", "benchlib", "last_run.txt"), "w") as f:
            f.write(text)
    return 0 if summary["serious"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
