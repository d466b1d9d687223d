"""Deterministic figure saving: the same figure gives the same bytes on every rerun.

Every figure of the repository goes through :func:`save_figure`, which writes
``figures/<name>.svg`` and ``figures/<name>.png`` (plus ``figures/<name>.csv`` or ``.json``
with the data behind the figure when ``data`` is given). The output does not depend on the
user's configuration or on the date:

- ``MPLCONFIGDIR`` is pointed at the repository-local, git-ignored ``.mplconfig/`` when this
  module is imported (import it *before* ``matplotlib``), so a user's ``matplotlibrc`` is not
  read and the font cache lives next to the code;
- :func:`paper_style` starts from matplotlib's built-in defaults (``rcdefaults``), not from
  any rc file, then applies :data:`STYLE` (DejaVu Sans, which ships with matplotlib, fixed
  sizes and dpi);
- SVG: ``svg.hashsalt`` is fixed, text is written as paths, ``Date`` and ``Creator`` metadata
  are dropped; PNG: ``Software`` metadata is dropped (version independent), dpi is fixed;
- files are rendered in memory and only rewritten when their bytes change.

The figures folder is located from the package (``<repo>/figures``), never from the current
directory, because notebook kernels run inside ``notebooks/``.
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path

REPO_ROOT: Path = Path(__file__).resolve().parent.parent
#: Where :func:`save_figure` writes.
FIGURES_DIR: Path = REPO_ROOT / "figures"
#: Repository-local matplotlib configuration/cache folder (git-ignored).
MPLCONFIG_DIR: Path = REPO_ROOT / ".mplconfig"

if "matplotlib" not in sys.modules:
    # Only effective before matplotlib is imported; paper_style() makes the output
    # independent of any rc file either way.
    MPLCONFIG_DIR.mkdir(exist_ok=True)
    os.environ["MPLCONFIGDIR"] = str(MPLCONFIG_DIR)

import matplotlib  # noqa: E402  (must follow the MPLCONFIGDIR setting above)
import numpy as np  # noqa: E402

__all__ = ["FIGURES_DIR", "STYLE", "DPI", "paper_style", "save_figure", "write_data"]

#: Resolution of the PNG files [dots per inch].
DPI: int = 150

#: Fixed salt for the ids matplotlib writes into SVG files (otherwise random per run).
SVG_HASHSALT: str = "xie-yao-imece2005-81313"

#: rcParams applied on top of matplotlib's built-in defaults by :func:`paper_style`.
STYLE: dict[str, object] = {
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "lines.linewidth": 1.3,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "figure.figsize": (6.4, 4.0),
    "figure.dpi": 100.0,
    "figure.constrained_layout.use": True,
    "savefig.dpi": DPI,
    "savefig.bbox": None,
    "svg.fonttype": "path",
    "svg.hashsalt": SVG_HASHSALT,
    "path.simplify": True,
    "axes.formatter.use_mathtext": True,
}

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


@contextlib.contextmanager
def paper_style() -> Iterator[None]:
    """Context manager: matplotlib built-in defaults + :data:`STYLE`, restored on exit.

    Create *and* save the figure inside the block so that fonts and sizes are fixed at artist
    creation time::

        with paper_style():
            fig, ax = plt.subplots()
            ...
            save_figure(fig, "weights_magnitude")

    The backend is left alone (``rcdefaults`` does not touch it), so inline figures still show
    in notebooks. On exit the settings this block changed are restored, except those changed
    by someone else inside the block: IPython activates the inline backend lazily at the first
    figure (``interactive`` and the inline figure settings), and reverting that would stop all
    later figures from being displayed.
    """
    params = matplotlib.rcParams
    before = dict(params)
    matplotlib.rcdefaults()
    params.update(STYLE)
    ours = dict(params)
    try:
        yield
    finally:
        after = dict(params)
        restore = {k: v for k, v in before.items() if k in after and _same(after[k], ours.get(k))}
        dict.update(params, restore)


def _same(a, b) -> bool:
    try:
        return bool(a == b) if not isinstance(a, np.ndarray) else bool(np.array_equal(a, b))
    except Exception:  # noqa: BLE001 - incomparable values count as changed
        return a is b


def _check_name(name: str) -> None:
    if not isinstance(name, str) or not _NAME.match(name) or name.endswith("."):
        raise ValueError(
            f"figure name {name!r} is not allowed: expected a plain file stem of letters, "
            "digits, '_', '-' or '.', without a folder or extension"
        )


def _write_if_changed(path: Path, payload: bytes) -> None:
    if path.exists() and path.read_bytes() == payload:
        return
    path.write_bytes(payload)


def _freeze_layout(fig, max_draws: int = 20) -> None:
    """Run the figure's layout engine to convergence, then switch it off.

    Constrained layout moves the axes slightly on each of the first few draws, so the first
    and second save of a figure would differ. After this the positions are fixed and every
    later render (including the notebook's inline display) gives the same bytes.
    """
    engine = fig.get_layout_engine()
    if engine is None or type(engine).__name__ == "PlaceHolderLayoutEngine":
        return
    previous = None
    for _ in range(max_draws):
        fig.draw_without_rendering()
        boxes = [tuple(ax.get_position().bounds) for ax in fig.axes]
        if boxes == previous:
            break
        previous = boxes
    fig.set_layout_engine("none")


def _render(fig, fmt: str) -> bytes:
    buf = io.BytesIO()
    if fmt == "svg":
        metadata = {"Date": None, "Creator": None}
    else:
        metadata = {"Software": None}
    with matplotlib.rc_context({"svg.hashsalt": SVG_HASHSALT, "svg.fonttype": "path"}):
        fig.savefig(buf, format=fmt, dpi=DPI, metadata=metadata)
    return buf.getvalue()


def _columns(data: Mapping) -> list[tuple[str, np.ndarray]] | None:
    """Columns as float arrays if ``data`` is a table of equal-length 1-D real columns."""
    cols = []
    for key, value in data.items():
        if isinstance(value, (str, bytes, Mapping)):
            return None
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError):  # ragged
            return None
        if arr.ndim != 1 or arr.dtype.kind not in "biuf":
            return None
        cols.append((str(key), arr.astype(float)))
    if not cols or len({c.size for _, c in cols}) != 1:
        return None
    return cols


def _fmt(x: float) -> str:
    """Shortest round-trip text of a float (``repr``), ``nan``/``inf`` spelled out."""
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def _jsonable(value):
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (str, bool)) or value is None:
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else _fmt(v)
    arr = np.asarray(value)
    if arr.dtype.kind == "c":
        raise TypeError("complex data: store magnitude/phase or real/imaginary parts instead")
    if arr.ndim == 0:
        return _jsonable(arr.item())
    return [_jsonable(v) for v in arr.tolist()]


def write_data(name: str, data: Mapping) -> Path:
    """Write the data behind figure ``name`` and return the file path.

    A mapping of equal-length 1-D real columns becomes ``figures/<name>.csv`` (header row of
    the keys in the given order, values in shortest round-trip ``repr`` form, ``\\n`` line
    ends); anything else (ragged columns, scalars, nested mappings) becomes
    ``figures/<name>.json`` (sorted keys, indent 1). Both are deterministic.
    """
    _check_name(name)
    if not isinstance(data, Mapping):
        raise TypeError(f"data for figure {name!r} must be a mapping, got {type(data).__name__}")
    FIGURES_DIR.mkdir(exist_ok=True)
    cols = _columns(data)
    if cols is not None:
        for key, _ in cols:
            if any(ch in key for ch in ',"\n\r'):
                raise ValueError(f"column name {key!r} contains a comma, quote or newline")
        lines = [",".join(k for k, _ in cols)]
        lines += [",".join(_fmt(c[i]) for _, c in cols) for i in range(cols[0][1].size)]
        path = FIGURES_DIR / f"{name}.csv"
        payload = ("\n".join(lines) + "\n").encode()
    else:
        path = FIGURES_DIR / f"{name}.json"
        payload = (json.dumps(_jsonable(data), indent=1, sort_keys=True, allow_nan=False)
                   + "\n").encode()
    _write_if_changed(path, payload)
    return path


def save_figure(fig, name: str, data: Mapping | None = None) -> None:
    """Save ``fig`` as ``figures/<name>.svg`` and ``figures/<name>.png`` (byte-identical reruns).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (create it inside :func:`paper_style` for a fixed look).
    name : str
        File stem, e.g. ``"02_weights_magnitude"``; no folder, no extension.
    data : mapping, optional
        The numbers behind the figure, written by :func:`write_data` (CSV for equal-length
        1-D columns, JSON otherwise).

    The figure's layout engine (constrained layout of :data:`STYLE`) is run to convergence and
    then switched off, so saving the same figure twice gives the same bytes.

    Returns
    -------
    None
        Deliberately: a returned path would print a machine-specific location in notebooks.
    """
    _check_name(name)
    FIGURES_DIR.mkdir(exist_ok=True)
    _freeze_layout(fig)
    for fmt in ("svg", "png"):
        _write_if_changed(FIGURES_DIR / f"{name}.{fmt}", _render(fig, fmt))
    if data is not None:
        write_data(name, data)
    return None
