"""``figures/results.json``: the machine-readable paper-vs-ours record written by the notebooks.

Shape (issue 4)::

    {"reading": {...the default reading's options...},
     "quantities": {NAME: {"paper": float, "ours": float, "bound": float|None,
                           "achieved": float|None, "notebook": str}}}

Each notebook records the quantities it computes with :func:`record`; the file is merged, not
overwritten, and written with sorted keys and rounded floats so reruns are byte-identical.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from .reference import get

RESULTS_PATH = Path(__file__).resolve().parent.parent / "figures" / "results.json"
DIGITS = 6   # significant digits stored (far coarser than run-to-run solver noise)


def _round(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"results.json cannot store a non-finite number ({x})")
    return float(f"{x:.{DIGITS}g}")


def load(path: Path = RESULTS_PATH) -> dict[str, Any]:
    """The current record (empty skeleton if the file does not exist)."""
    if path.exists():
        return json.loads(path.read_text())
    return {"reading": {}, "quantities": {}}


def _write(data: dict[str, Any], path: Path) -> None:
    text = json.dumps(data, indent=2, sort_keys=True) + "\n"
    if not path.exists() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def record(name: str, ours: float, bound: float | None = None, achieved: float | None = None,
           notebook: str = "", path: Path = RESULTS_PATH) -> None:
    """Store one quantity next to the paper's number (taken from :mod:`paperlib.reference`).

    Parameters
    ----------
    name : str
        Registry name, e.g. ``"mixed.gamma1"`` (must exist in ``paperlib.reference``).
    ours : float
        The number the paper's number should be compared with under the default reading.
    bound, achieved : float or None
        LMI bound and independently computed achieved value, where they apply.
    notebook : str
        Notebook that computed it.
    """
    data = load(path)
    data["quantities"][name] = {"paper": _round(get(name).value), "ours": _round(ours),
                                "bound": _round(bound), "achieved": _round(achieved),
                                "notebook": notebook}
    _write(data, path)


def record_reading(reading: dict[str, Any], path: Path = RESULTS_PATH) -> None:
    """Store the default reading's options (``Reading.describe()``)."""
    data = load(path)
    data["reading"] = reading
    _write(data, path)


#: Section-6 quantities of the paper-vs-ours table, in table order.
TABLE_QUANTITIES: tuple[str, ...] = (
    "hinf_alone.gamma1", "h2_alone.gamma2", "mixed.gamma1", "mixed.gamma2", "mixed.index",
    "scaled.alpha", "scaled.gamma1", "scaled.gamma2", "scaled.index",
)


def markdown_table(data: dict[str, Any] | None = None) -> str:
    """Paper-vs-ours Markdown table of ``data`` (default: :func:`load`), 3 significant digits.

    Columns ``quantity | paper | ours | bound | achieved | relative deviation``; the rows are
    :data:`TABLE_QUANTITIES` then any other recorded quantity (sorted). A quantity not in
    ``data`` reads "not computed"; a missing bound/achieved value "-". The relative deviation
    is ``|ours - paper| / |paper|``. Ends with a newline.
    """
    data = load() if data is None else data
    q = data.get("quantities", {})
    names = list(TABLE_QUANTITIES) + sorted(n for n in q if n not in TABLE_QUANTITIES)

    def f(x: float | None) -> str:
        return "-" if x is None else f"{float(x):.3g}"

    lines = ["| quantity | paper | ours | bound | achieved | relative deviation |",
             "|---|---|---|---|---|---|"]
    for name in names:
        paper = get(name).value
        row = q.get(name)
        if row is None or row.get("ours") is None:
            lines.append(f"| {name} | {f(paper)} | not computed | - | - | - |")
            continue
        dev = abs(float(row["ours"]) - paper) / abs(paper)
        lines.append(f"| {name} | {f(paper)} | {f(row['ours'])} | {f(row.get('bound'))} | "
                     f"{f(row.get('achieved'))} | {dev:.3g} |")
    return "\n".join(lines) + "\n"


README_PATH = Path(__file__).resolve().parent.parent / "README.md"
README_START = "<!-- paper-vs-ours:start -->"
README_END = "<!-- paper-vs-ours:end -->"


def update_readme(readme: Path = README_PATH, data: dict[str, Any] | None = None) -> bool:
    """Write :func:`markdown_table` between the README's paper-vs-ours markers.

    Called by ``make reproduce`` after the notebooks, so the README shows what this run
    computed. Returns True if the file changed.
    """
    text = readme.read_text()
    if README_START not in text or README_END not in text:
        raise ValueError(f"{readme} lacks the {README_START} / {README_END} markers")
    head, rest = text.split(README_START, 1)
    tail = rest.split(README_END, 1)[1]
    new = f"{head}{README_START}\n{markdown_table(data)}{README_END}{tail}"
    if new == text:
        return False
    readme.write_text(new)
    return True
