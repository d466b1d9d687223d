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
import re
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path

from .figures import DATA_DIGITS, figure_digits
from .paths import FIGURES_DIR, REPO_ROOT
from .results import RESULTS_NAME, SPREAD_MARGIN, spread

__all__ = ["MODEL_RTOL", "DESIGN_RTOL", "compare_columns", "check", "file_problems",
           "reproduces", "notebook_reproduces", "text_reproduces", "main"]

#: Figures of notebooks 01-02 (model and weights): round-off only.
MODEL_RTOL = 1e-6
#: Figures that depend on an LMI design (notebooks 03-09). Measured between the two
#: environments of ``make test`` / ``make test-env2`` (nbval runs of 57ac944, largest change
#: relative to the column's largest magnitude): at most 3.3e-3 (09_controller's pole real
#: parts; notebook 06's responses 1e-4, the alpha search 1.5e-3) outside the figures of
#: :data:`FIGURE_RTOL`; on 4831ebe (CI's nbval runs) at most 2.4e-3 (09_controller's phase;
#: 06's step responses 1e-4, its slow-tail variants 4.8e-4, the alpha search 1.3e-3). It
#: was 5e-2 while the designs moved with where the solver stopped.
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
#: payload-robust variant of notebook 09, refitted from the design's own T: its fitted weight
#: and 1/|T| changed as a whole (45-58 %) until the fit got its tie-break
#: (:data:`paperlib.engineering.COVER_TIE_BREAK`); since then 9e-3 between the environments
#: (4831ebe) and 4.6e-2 across the probe change of 77b6213.
FIGURE_RTOL: dict[str, float] = {"03_loops_hinf.csv": 0.35, "04_tradeoff.csv": 0.3,
                                 "07_reading_search.json": 0.4, "08_true_tradeoff.json": 0.15,
                                 "09_robust_variant.json": 0.1}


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
        rtol = SPREAD_MARGIN * spread(name)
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
        rtol = SPREAD_MARGIN * spread(name, fit=True)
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
        out += [f"figures/{name} is stale: {p}; regenerate with `{_regenerate(name)}`"
                for p in file_problems(old, new)]
    return out


def file_problems(committed: Path, run: Path) -> list[str]:
    r"""Differences of one record file (figure data or ``results.json``) beyond its tolerance.

    The tolerance is the one of the module docstring for the file's name (``committed.name``).

    Raises
    ------
    FileNotFoundError, ValueError
        A missing or unreadable file (not JSON, or a CSV with non-numbers).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "a").mkdir(), (d / "b").mkdir()
    >>> _ = (d / "a" / "04_x.csv").write_text("g\n0.15\n")
    >>> _ = (d / "b" / "04_x.csv").write_text("g\n0.16\n")
    >>> file_problems(d / "a" / "04_x.csv", d / "b" / "04_x.csv")[0][:40]
    "column 'g': 1 value(s) differ beyond 0.0"
    """
    name = committed.name
    if name == RESULTS_NAME:
        return _results_problems(committed, run)
    return compare_columns(_read(committed), _read(run), _rtol(name),
                           figure_digits(name.rsplit(".", 1)[0]))


def _rtol(name: str) -> float:
    """Relative tolerance of the file or notebook ``name`` (by its number prefix)."""
    rtol = MODEL_RTOL if name.startswith(MODEL_NOTEBOOKS) else DESIGN_RTOL
    return FIGURE_RTOL.get(name, rtol)


def _skeleton(value):
    """A JSON value with every number replaced by 0 (keys, strings, booleans, lengths kept)."""
    if isinstance(value, Mapping):
        return {k: _skeleton(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_skeleton(v) for v in value]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return 0
    return value


def reproduces(committed: Path, run: Path) -> bool:
    r"""True if the run's record file reproduces the committed one.

    That is: the same structure (for JSON: the same keys, strings and lengths, numbers
    aside; for CSV: the same columns and rows) and no number beyond the file's tolerance
    (:func:`file_problems`). ``make reproduce`` then keeps the committed bytes
    (:func:`paperlib.reproduce.publish`), so a run on another machine rewrites a file only
    when a result changed beyond the spread between environments.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "a").mkdir(), (d / "b").mkdir()
    >>> _ = (d / "a" / "04_x.csv").write_text("g\n0.150000\n")
    >>> _ = (d / "b" / "04_x.csv").write_text("g\n0.150001\n")
    >>> reproduces(d / "a" / "04_x.csv", d / "b" / "04_x.csv")
    True
    """
    if committed.suffix == ".json":
        a, b = json.loads(committed.read_text()), json.loads(run.read_text())
        if _skeleton(a) != _skeleton(b):
            return False
    return not file_problems(committed, run)


#: A number as printed in a notebook's text output (sign, digits, decimals, exponent).
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _printed_unit(token: str) -> float:
    """One unit in the last printed digit of the number ``token`` ("0.0269" -> 1e-4); 0 for
    an integer, which may be a count (no rounding to flip)."""
    mantissa, _, exponent = token.lower().partition("e")
    if "." not in mantissa and not exponent:
        return 0.0
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def text_reproduces(committed: str, run: str, rtol: float) -> bool:
    """True if two printed texts differ only in numbers, each within ``rtol`` relative plus
    one unit of its last printed decimal digit, and in the width of the space between them.

    Examples
    --------
    >>> text_reproduces("gamma 0.1161 (bound 0.1162)", "gamma 0.1162 (bound 0.1162)", 1e-3)
    True
    >>> text_reproduces("stable: True", "stable: False", 1e-3)
    False
    """
    def words(text: str) -> list[str]:   # a column width follows its numbers' lengths
        return [" ".join(part.split()) for part in _NUMBER.split(text)]

    if words(committed) != words(run):
        return False
    a, b = _NUMBER.findall(committed), _NUMBER.findall(run)
    return all(float(x) == float(y) or abs(float(x) - float(y)) <= rtol * max(
        abs(float(x)), abs(float(y))) + min(_printed_unit(x), _printed_unit(y))
        for x, y in zip(a, b))


def _output_text(out) -> str | None:
    if out.get("output_type") == "stream":
        return "".join(out.get("text", ""))
    data = out.get("data", {})
    return "".join(data["text/plain"]) if "text/plain" in data else None


def _cell_reproduces(a, b, rtol: float) -> bool:
    """One notebook cell: same type, source and tags; outputs of the same kinds; checked
    cells' (``# NBVAL_CHECK_OUTPUT``) text identical, the others' within ``rtol``. Pictures
    are not compared: they are drawn from figure data that :func:`reproduces` compares."""
    if (a.cell_type, a.source, a.metadata.get("tags")) != \
            (b.cell_type, b.source, b.metadata.get("tags")):
        return False
    if a.cell_type != "code":
        return True
    oa, ob = a.get("outputs", []), b.get("outputs", [])

    def kinds(outputs) -> list:
        return [(o.get("output_type"), o.get("name"), sorted(o.get("data", {}))) for o in outputs]

    if a.execution_count != b.execution_count or kinds(oa) != kinds(ob):
        return False
    checked = "NBVAL_CHECK_OUTPUT" in a.source
    for x, y in zip(oa, ob):
        tx, ty = _output_text(x), _output_text(y)
        if tx is None:
            continue
        if (tx != ty) if checked else not text_reproduces(tx, ty, rtol):
            return False
    return True


def notebook_reproduces(committed: Path, run: Path) -> bool:
    """True if the run's executed notebook reproduces the committed one.

    Same cells (type, source, tags, execution counts, kinds of output); the text outputs of
    checked cells identical, those of the other cells within the notebook's tolerance plus
    one unit of each number's last printed decimal. The tolerance is the largest of the
    notebook's figures (:func:`_rtol` of the figure files with its number prefix, e.g. 07's
    reading table holds the readings of 07_reading_search), :data:`MODEL_RTOL` for
    notebooks 01-02 and :data:`DESIGN_RTOL` otherwise. Embedded pictures are not compared.

    Raises
    ------
    FileNotFoundError, nbformat.reader.NotJSONError
        A missing or unreadable notebook.

    Examples
    --------
    >>> notebook_reproduces(Path("notebooks/06_time_simulation.ipynb"),
    ...                     Path("build/reproduce/notebooks/06_time_simulation.ipynb"))  # doctest: +SKIP
    True
    """
    import nbformat

    a, b = (nbformat.read(p, as_version=4) for p in (committed, run))
    prefix = committed.name[:2]
    rtol = max([_rtol(committed.name)] + [r for n, r in FIGURE_RTOL.items() if n[:2] == prefix])
    return len(a.cells) == len(b.cells) and all(
        _cell_reproduces(x, y, rtol) for x, y in zip(a.cells, b.cells))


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
