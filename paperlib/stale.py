"""Stale-record check: does the committed ``figures/`` still match what the code produces?

``make test`` runs every notebook under nbval with its output folder set to ``build/nbval``
(:data:`paperlib.paths.OUTPUT_ENV`), then ``python -m paperlib.stale build/nbval`` compares
that run's figure data and ``results.json`` with the committed ones and fails, naming the
file and the command that regenerates it, when they disagree by more than the spread between
numerical environments allows. Pictures (SVG, PNG) are drawn from the data and not compared.

Tolerances (relative to the largest magnitude of a column, or of a number, plus one unit of
the last stored digit, which round-off can flip):
:data:`MODEL_RTOL` for figures of the beam model and the weights (notebooks 01-02: linear
algebra, round-off only), :data:`DESIGN_RTOL` for figures that depend on an LMI design
(notebooks 03-09), and for ``results.json`` ten times each quantity's measured spread
(:data:`paperlib.results.SPREAD`). :data:`DESIGN_RTOL` covers the designs' spread between
environments with a margin; :data:`FIGURE_RTOL` names the figures whose data include numbers
that the problem does not determine, each with its measured change. It catches a changed
design, not a changed digit.

Examples
--------
>>> compare_columns({"x": [1.0, 2.0]}, {"x": [1.0, 2.0 + 1e-12]}, 1e-9)
[]
"""
from __future__ import annotations

import csv
import io
import json
import math
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path

from .figures import DATA_DIGITS, figure_digits
from .paths import FIGURES_DIR, REPO_ROOT
from .results import RESULTS_NAME, SPREAD_MARGIN, DEFAULT_SPREAD, SPREAD

__all__ = ["MODEL_RTOL", "DESIGN_RTOL", "compare_columns", "check", "main"]

#: Figures of notebooks 01-02 (model and weights): round-off only.
MODEL_RTOL = 1e-6
#: Figures that depend on an LMI design (notebooks 03-09). Measured between the two
#: environments of ``make test`` / ``make test-env2`` (nbval runs of 57ac944, largest change
#: relative to the column's largest magnitude): at most 3.3e-3 (09_controller's pole real
#: parts; notebook 06's responses 1e-4, the alpha search 1.5e-3) outside the figures of
#: :data:`FIGURE_RTOL`. It was 5e-2 while the designs moved with where the solver stopped.
DESIGN_RTOL = 2e-2
#: Notebook prefixes whose figures are model-only.
MODEL_NOTEBOOKS = ("01", "02")
#: Figures with numbers that the problem does not determine, so they move between
#: environments although the designs' levels do not (measured as for :data:`DESIGN_RTOL`):
#: 03_loops_hinf's |K S| above about 1e3 rad/s, set by the H-inf controller's fastest pole
#: (the H-inf optimum is not attained: that pole escapes as the solver goes on), 17 % of the
#: column; 04_tradeoff's and 08_true_tradeoff's gamma2 bound at alpha1 = 1, whose H2 weight
#: is 1e-6, so its level is where the solver leaves it (1.25 against 1.05: 16 % of the
#: column, 5.8 % of 08's); 07_reading_search's worst deviation of the z_s_error = "true"
#: readings, whose levels are about 1e3 times the paper's (1.5e4 against 1.2e4, 20 %); the
#: payload-robust variant of notebook 09, refitted from the design's own T (its fitted weight
#: and 1/|T| change as a whole, 45-58 %): for that figure only the columns and their
#: lengths are compared, its certificate ||W_T T|| < 1 is asserted in the notebook under
#: both environments.
FIGURE_RTOL: dict[str, float] = {"03_loops_hinf.csv": 0.35, "04_tradeoff.csv": 0.3,
                                 "07_reading_search.json": 0.4, "08_true_tradeoff.json": 0.15,
                                 "09_robust_variant.json": math.inf}


def _numbers(value) -> list:
    if isinstance(value, Mapping):
        return [x for k in sorted(value) for x in _numbers(value[k])]
    if isinstance(value, list):
        return [x for v in value for x in _numbers(v)]
    return [value]


def _read(path: Path) -> dict[str, list]:
    """Columns of a figure data file (CSV) or flattened leaves of a JSON file."""
    text = path.read_text()
    if path.suffix == ".csv":
        rows = list(csv.reader(io.StringIO(text)))
        return {h: [float(r[i]) for r in rows[1:]] for i, h in enumerate(rows[0])}
    data = json.loads(text)
    return {k: _numbers(v) for k, v in data.items()} if isinstance(data, dict) else {"": _numbers(data)}


def _quantum(x: float, digits: int) -> float:
    """One unit in the last of ``digits`` significant digits of ``x`` (0 for x = 0)."""
    return 0.0 if x == 0 else 10.0 ** (math.floor(math.log10(abs(x))) - digits + 1)


def _close(a, b, scale: float, rtol: float, digits: int | None = None) -> bool:
    """|a - b| <= rtol x scale, plus one unit of the last stored digit when ``digits`` is given.

    Stored numbers are rounded (:data:`paperlib.figures.DATA_DIGITS`): a value within
    round-off of a rounding boundary flips by one unit of the last digit between machines.
    """
    if isinstance(a, str) or isinstance(b, str) or a is None or b is None:
        return a == b
    if not (math.isfinite(a) and math.isfinite(b)):
        return a == b
    slack = 0.0 if digits is None else max(_quantum(a, digits), _quantum(b, digits))
    return abs(a - b) <= rtol * scale + slack


def compare_columns(committed: Mapping[str, list], run: Mapping[str, list], rtol: float,
                    digits: int | None = DATA_DIGITS) -> list[str]:
    """Differences between two tables beyond ``rtol`` times each column's largest magnitude
    (plus one unit of the last of ``digits`` stored digits).

    Returns
    -------
    list of str
        One line per differing column (empty when they agree).
    """
    problems = []
    for key in sorted(set(committed) | set(run)):
        if key not in committed or key not in run:
            problems.append(f"column {key!r} only in the {'run' if key in run else 'committed file'}")
            continue
        a, b = committed[key], run[key]
        if len(a) != len(b):
            problems.append(f"column {key!r}: {len(a)} committed values against {len(b)} in the run")
            continue
        finite = [abs(x) for x in a + b if isinstance(x, (int, float)) and math.isfinite(x)]
        scale = max(finite, default=0.0) or 1.0
        bad = [i for i, (x, y) in enumerate(zip(a, b)) if not _close(x, y, scale, rtol, digits)]
        if bad:
            i = bad[0]
            problems.append(f"column {key!r}: {len(bad)} value(s) differ beyond {rtol:g} x "
                            f"{scale:.3g}, first at row {i}: committed {a[i]!r}, run {b[i]!r}")
    return problems


def _results_problems(committed: Path, run: Path) -> list[str]:
    old = json.loads(committed.read_text()).get("quantities", {})
    new = json.loads(run.read_text()).get("quantities", {})
    problems = []
    for name in sorted(set(old) | set(new)):
        if name not in old or name not in new:
            problems.append(f"{name} only in the {'run' if name in new else 'committed record'}")
            continue
        rtol = SPREAD_MARGIN * SPREAD.get(name, DEFAULT_SPREAD)
        for field in ("ours", "bound", "achieved"):
            a, b = old[name].get(field), new[name].get(field)
            if not _close(a, b, max(abs(a or 0.0), abs(b or 0.0)) or 1.0, rtol):
                problems.append(f"{name}.{field}: committed {a!r}, run {b!r} (allowed {rtol:g})")
    problems.extend(_findings_problems(json.loads(committed.read_text()).get("findings", {}),
                                       json.loads(run.read_text()).get("findings", {})))
    problems.extend(_calibrated_problems(json.loads(committed.read_text()).get("calibrated"),
                                         json.loads(run.read_text()).get("calibrated")))
    return problems


def _calibrated_problems(old: Mapping | None, new: Mapping | None) -> list[str]:
    """The calibrated block (notebook 07): the fitted structure and scales must be equal (they
    are search-lattice values), its bounds within ten times their spread. Its achieved norms
    are not compared: they belong to the optimisation stage's point (no conditioning stage),
    which is not well determined (mixed gamma1 achieved moved by more than 10 % between the
    two numerical environments while its bound moved by less than its spread)."""
    if old is None and new is None:
        return []
    if old is None or new is None:
        return [f"calibrated block only in the {'run' if new is not None else 'committed record'}"]
    problems = []
    if old.get("structure") != new.get("structure"):
        problems.append(f"calibrated.structure: committed {old.get('structure')!r}, run "
                        f"{new.get('structure')!r}")
    keys = sorted(set(old.get("reading", {})) | set(new.get("reading", {})))
    for k in keys:
        a, b = old.get("reading", {}).get(k), new.get("reading", {}).get(k)
        if a != b:
            problems.append(f"calibrated.reading.{k}: committed {a!r}, run {b!r}")
    oq, nq = old.get("quantities", {}), new.get("quantities", {})
    for name in sorted(set(oq) | set(nq)):
        if name not in oq or name not in nq:
            problems.append(f"calibrated.{name} only in the "
                            f"{'run' if name in nq else 'committed record'}")
            continue
        rtol = SPREAD_MARGIN * SPREAD.get(name, DEFAULT_SPREAD)
        for field in ("ours", "bound"):
            a, b = oq[name].get(field), nq[name].get(field)
            if not _close(a, b, max(abs(a or 0.0), abs(b or 0.0)) or 1.0, rtol):
                problems.append(f"calibrated.{name}.{field}: committed {a!r}, run {b!r} "
                                f"(allowed {rtol:g})")
    if [c.get("verdict") for c in old.get("claims", [])] != \
            [c.get("verdict") for c in new.get("claims", [])]:
        problems.append("calibrated.claims: the verdicts differ")
    return problems


def _findings_problems(old: Mapping, new: Mapping) -> list[str]:
    """Findings (:func:`paperlib.results.record_finding`) that differ beyond 10 x spread."""
    problems = []
    for name in sorted(set(old) | set(new)):
        if name not in old or name not in new:
            problems.append(f"{name} only in the {'run' if name in new else 'committed record'}")
            continue
        a, b = old[name]["value"], new[name]["value"]
        rtol = SPREAD_MARGIN * max(old[name]["spread"], new[name]["spread"])
        if not _close(a, b, max(abs(a), abs(b)) or 1.0, rtol, digits=old[name]["digits"]):
            problems.append(f"{name}: committed {a!r}, run {b!r} (allowed {rtol:g})")
    return problems


def _regenerate(name: str) -> str:
    return f"make reproduce NB={name[:2]}" if name[:2].isdigit() else "make reproduce"


def check(run_dir: Path, committed_dir: Path = FIGURES_DIR) -> list[str]:
    """Every stale file of ``committed_dir`` against the run in ``run_dir``, with its fix.

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` does not exist (no run to compare with).
    """
    if not run_dir.is_dir():
        raise FileNotFoundError(f"no run output in {run_dir}: run the notebooks first (make test)")
    suffixes = (".csv", ".json")
    names = sorted({p.name for d in (committed_dir, run_dir) for p in d.iterdir()
                    if p.suffix in suffixes})
    out = []
    for name in names:
        old, new = committed_dir / name, run_dir / name
        if not old.exists() or not new.exists():
            where = "this run, not committed" if new.exists() else "committed, not made by this run"
            out.append(f"figures/{name}: {where}; regenerate with `{_regenerate(name)}`")
            continue
        if name == RESULTS_NAME:
            problems = _results_problems(old, new)
        else:
            rtol = MODEL_RTOL if name.startswith(MODEL_NOTEBOOKS) else DESIGN_RTOL
            rtol = FIGURE_RTOL.get(name, rtol)
            problems = compare_columns(_read(old), _read(new), rtol,
                                       figure_digits(name.rsplit(".", 1)[0]))
        out += [f"figures/{name} is stale: {p}; regenerate with `{_regenerate(name)}`"
                for p in problems]
    return out


def main(argv: Iterable[str] | None = None) -> int:
    """``python -m paperlib.stale RUN_DIR``: exit 1 and list every stale file."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        print("usage: python -m paperlib.stale RUN_DIR", file=sys.stderr)
        return 2
    run_dir = Path(args[0])
    run_dir = run_dir if run_dir.is_absolute() else REPO_ROOT / run_dir
    try:
        problems = check(run_dir)
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        print(f"{len(problems)} stale item(s) in figures/ (compared with {run_dir})", file=sys.stderr)
        return 1
    print(f"figures/ matches the run in {run_dir} within the stated tolerances")
    return 0


if __name__ == "__main__":
    sys.exit(main())
