"""Deterministic figure saving: the same figure gives the same bytes on every rerun.

Every figure of the repository goes through :func:`save_figure`, which writes
``<name>.svg`` and ``<name>.png`` (plus ``<name>.csv`` or ``.json`` with the data behind the
figure when ``data`` is given) into the run's output folder,
:func:`paperlib.paths.output_dir`: the git-ignored ``build/scratch/`` for every run except
``make reproduce``, which stages its output and publishes it to ``figures/`` only when every
notebook succeeded (:mod:`paperlib.reproduce`). The output does not depend on the user's
configuration or on the date:

- ``MPLCONFIGDIR`` is pointed at the repository-local, git-ignored ``.mplconfig/`` when this
  module is imported (import it *before* ``matplotlib``), so a user's ``matplotlibrc`` is not
  read and the font cache lives next to the code;
- :func:`paper_style` starts from matplotlib's built-in defaults (``rcdefaults``), not from
  any rc file, then applies :data:`STYLE` (DejaVu Sans, which ships with matplotlib, fixed
  sizes and dpi);
- SVG: ``svg.hashsalt`` is fixed, text is written as paths, ``Date`` and ``Creator`` metadata
  are dropped; PNG: ``Software`` metadata is dropped (version independent), dpi is fixed;
- files are rendered in memory and only rewritten when their bytes change.

**The precision rule.** The data behind a figure is stored with :func:`figure_digits`
significant digits (:data:`DATA_DIGITS` = 6, fewer where :data:`FIGURE_DIGITS` names a figure
whose data moves more between machines), and the figure is *drawn from the same rounded
numbers*:
:func:`rounded` rounds a table once, the notebook plots its columns, and
:func:`save_figure` refuses data that is not already rounded to its ``digits``. So the
picture shows exactly the stored numbers, and round-off below the stored digits changes
neither the data nor the drawing. That suffices for the model figures (notebooks 01-02: byte-identical under both numerical
environments of ``make test``), not for the LMI-design figures, whose numbers move between
machines by about 3e-5 (:data:`paperlib.results.SPREAD`), which flips 6th digits. For those
the rule of publication applies (:mod:`paperlib.reproduce`): a committed figure whose data the
run reproduces within the stale check's tolerance (:func:`paperlib.stale.reproduces`) keeps
its bytes (data and pictures), so another machine rewrites a figure only when a result changed.

Output paths come from :mod:`paperlib.paths`, never from the current directory, because
notebook kernels run inside ``notebooks/``.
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

from .paths import REPO_ROOT, output_dir  # noqa: E402

#: Repository-local matplotlib configuration/cache folder (git-ignored).
MPLCONFIG_DIR: Path = REPO_ROOT / ".mplconfig"

if "matplotlib" not in sys.modules:
    # Only effective before matplotlib is imported; paper_style() makes the output
    # independent of any rc file either way.
    MPLCONFIG_DIR.mkdir(exist_ok=True)
    os.environ["MPLCONFIGDIR"] = str(MPLCONFIG_DIR)

import matplotlib  # noqa: E402  (must follow the MPLCONFIGDIR setting above)
import numpy as np  # noqa: E402

__all__ = ["STYLE", "DPI", "DATA_DIGITS", "FIGURE_DIGITS", "FIGURE_RESOLUTION", "figure_digits",
           "figure_resolution", "paper_style",
           "round_significant", "rounded", "save_figure",
           "write_data"]

#: Significant digits of stored figure data (the precision rule of the module docstring),
#: unless :data:`FIGURE_DIGITS` names fewer for a figure.
DATA_DIGITS: int = 6
#: Figures whose data keep fewer digits, with the reason: 02_WT_cover's |E| is a relative
#: difference of two nearly equal responses, 1e-13 .. 1e-7 at low frequency with the known
#: payload (round-off of about 1e-13 there) and large and sensitive next to the design
#: model's zeros. Measured under the second numerical environment of ``make test-env2`` with
#: :func:`paperlib.norms.frequency_response`: at 4 digits 0-11 % of a column's rows changed,
#: all but one of them below 3e-8.
FIGURE_DIGITS: dict[str, int] = {"02_WT_cover": 3}
#: Absolute resolution (power of ten) of figures whose smallest values are round-off
#: (:func:`round_significant`): 02_WT_cover's |E| below 5e-9 is stored as 0 (not drawn on
#: the log axis; the weight it is compared with is >= 1.2e-3).
FIGURE_RESOLUTION: dict[str, float] = {"02_WT_cover": 1e-8}


def figure_digits(name: str) -> int:
    """Significant digits stored for figure ``name`` (:data:`FIGURE_DIGITS` or 6).

    Examples
    --------
    >>> figure_digits("02_WT_cover"), figure_digits("01_bode")
    (3, 6)
    """
    return FIGURE_DIGITS.get(name, DATA_DIGITS)

def figure_resolution(name: str) -> float | None:
    """Absolute resolution of figure ``name``'s data (:data:`FIGURE_RESOLUTION` or None).

    Examples
    --------
    >>> figure_resolution("02_WT_cover"), figure_resolution("01_bode")
    (1e-08, None)
    """
    return FIGURE_RESOLUTION.get(name)

#: Axes positions (figure fractions) that move by less than this count as a converged layout.
LAYOUT_TOL: float = 1e-9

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
    """Write ``payload`` to ``path`` (creating its folder) unless the bytes are already there."""
    if path.exists() and path.read_bytes() == payload:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(payload)
    os.replace(tmp, path)


def _check_digits(digits: object) -> int:
    if isinstance(digits, bool) or not isinstance(digits, (int, np.integer)) or not 1 <= digits <= 17:
        raise ValueError(f"digits = {digits!r} is out of range: allowed integer in [1, 17]")
    return int(digits)


def _check_resolution(resolution: object) -> float | None:
    if resolution is None:
        return None
    ok = (isinstance(resolution, (int, float, np.floating)) and not isinstance(resolution, bool)
          and math.isfinite(resolution) and resolution > 0)
    if ok:
        exponent = math.log10(resolution)
        ok = abs(exponent - round(exponent)) < 1e-12
    if not ok:
        raise ValueError(f"resolution = {resolution!r} is out of range: allowed None or a "
                         "positive power of ten (1e-8, 0.01, ...)")
    return 10.0 ** round(math.log10(resolution))


def round_significant(values, digits: int = DATA_DIGITS,
                      resolution: float | None = None) -> np.ndarray:
    """``values`` rounded to ``digits`` significant digits (float array; inf/nan kept).

    With ``resolution`` (a power of ten), also to a multiple of it: values whose last
    digits are round-off (a difference of two nearly equal responses) keep only the digits
    above that absolute resolution, and values below half of it become 0.

    Raises
    ------
    ValueError
        ``digits`` not in [1, 17] or ``resolution`` not a positive power of ten.

    Examples
    --------
    >>> round_significant([0.123456789, 98765.4321, 0.0], 3).tolist()
    [0.123, 98800.0, 0.0]
    >>> round_significant([3.14159e-7, 2.0e-10, 0.5], 4, resolution=1e-8).tolist()
    [3.1e-07, 0.0, 0.5]
    """
    digits = _check_digits(digits)
    res = _check_resolution(resolution)
    arr = np.asarray(values, dtype=float)
    flat = []
    for v in arr.ravel().tolist():
        if math.isfinite(v):
            if res is not None:
                v = round(v / res) * res
            v = float(f"{v:.{digits - 1}e}")
        flat.append(v)
    return np.array(flat, dtype=float).reshape(arr.shape)


def _round_value(value, digits: int, res: float | None = None):
    if isinstance(value, Mapping):
        return {k: _round_value(v, digits, res) for k, v in value.items()}
    if isinstance(value, (str, bytes, bool)) or value is None:
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(round_significant(value, digits, res))
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged
        return [_round_value(v, digits, res) for v in value]
    if arr.dtype.kind in "iub":
        return arr
    if arr.dtype.kind == "f":
        return round_significant(arr, digits, res)
    return [_round_value(v, digits, res) for v in value]


def rounded(data: Mapping, digits: int = DATA_DIGITS, resolution: float | None = None) -> dict:
    """The table ``data`` with every float rounded to ``digits`` significant digits.

    Plot from the returned columns and pass the same mapping to :func:`save_figure`, so the
    figure is drawn from exactly the stored numbers (the precision rule of this module).

    Parameters
    ----------
    data : mapping
        Columns (1-D arrays or lists), scalars or nested mappings.
    digits : int
        Significant digits, 1 to 17.
    resolution : float or None
        Absolute resolution (a power of ten, :func:`round_significant`); default none.
        :func:`figure_resolution` names the figures that need one.

    Returns
    -------
    dict
        Same keys; float arrays become rounded numpy arrays, integer data is kept.

    Raises
    ------
    TypeError
        If ``data`` is not a mapping.
    ValueError
        If ``digits`` or ``resolution`` is out of range.

    Examples
    --------
    >>> rounded({"x": [1.23456789, 2.0]}, 3)["x"].tolist()
    [1.23, 2.0]
    """
    if not isinstance(data, Mapping):
        raise TypeError(f"data must be a mapping, got {type(data).__name__}")
    digits = _check_digits(digits)
    res = _check_resolution(resolution)
    return {str(k): _round_value(v, digits, res) for k, v in data.items()}


def _is_rounded(data: Mapping, digits: int) -> bool:
    again = _jsonable(rounded(data, digits))
    return again == _jsonable(data)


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
        boxes = np.array([ax.get_position().bounds for ax in fig.axes])
        # positions oscillate by ~1e-16 (figure fractions) on some layouts: converged once
        # they move by less than LAYOUT_TOL, far below a pixel (1/960 of a 6.4 in figure)
        if previous is not None and np.max(np.abs(boxes - previous), initial=0.0) < LAYOUT_TOL:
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


def write_data(name: str, data: Mapping, digits: int | None = None) -> Path:
    """Write the data behind figure ``name`` into the output folder; return the file path.

    A mapping of equal-length 1-D real columns becomes ``<name>.csv`` (header row of the keys
    in the given order, values in shortest round-trip ``repr`` form, ``\\n`` line ends);
    anything else (ragged columns, scalars, nested mappings) becomes ``<name>.json`` (sorted
    keys, indent 1). Both are deterministic. The folder is
    :func:`paperlib.paths.output_dir`.

    Parameters
    ----------
    name : str
        File stem (letters, digits, ``_``, ``-``, ``.``).
    data : mapping
        The numbers, already rounded with :func:`rounded` to ``digits``.
    digits : int, optional
        Significant digits the data was rounded to; default :func:`figure_digits` of ``name``.

    Raises
    ------
    ValueError
        If the name is not a plain stem, a column name holds a comma, quote or newline, or
        the data is not rounded to ``digits`` significant digits.
    TypeError
        If ``data`` is not a mapping or holds complex numbers.

    Examples
    --------
    >>> write_data("example", rounded({"x": [0.5, 0.25]}))  # doctest: +SKIP
    """
    _check_name(name)
    if not isinstance(data, Mapping):
        raise TypeError(f"data for figure {name!r} must be a mapping, got {type(data).__name__}")
    digits = _check_digits(figure_digits(name) if digits is None else digits)
    if not _is_rounded(data, digits):
        raise ValueError(f"data for figure {name!r} is not rounded to {digits} significant "
                         "digits: plot from paperlib.figures.rounded(data, digits) and save that")
    out = output_dir()
    cols = _columns(data)
    if cols is not None:
        for key, _ in cols:
            if any(ch in key for ch in ',"\n\r'):
                raise ValueError(f"column name {key!r} contains a comma, quote or newline")
        lines = [",".join(k for k, _ in cols)]
        lines += [",".join(_fmt(c[i]) for _, c in cols) for i in range(cols[0][1].size)]
        path = out / f"{name}.csv"
        payload = ("\n".join(lines) + "\n").encode()
    else:
        path = out / f"{name}.json"
        payload = (json.dumps(_jsonable(data), indent=1, sort_keys=True, allow_nan=False)
                   + "\n").encode()
    _write_if_changed(path, payload)
    return path


def save_figure(fig, name: str, data: Mapping | None = None, digits: int | None = None) -> None:
    """Save ``fig`` as ``<name>.svg`` and ``<name>.png`` in the output folder (byte-stable).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (create it inside :func:`paper_style` for a fixed look), drawn from
        ``data``.
    name : str
        File stem, e.g. ``"02_weights_magnitude"``; no folder, no extension.
    data : mapping, optional
        The numbers behind the figure, as returned by :func:`rounded` with the same
        ``digits``; written by :func:`write_data`.
    digits : int, optional
        Significant digits of ``data``; default :func:`figure_digits` of ``name``.

    Returns
    -------
    None
        Deliberately: a returned path would print a machine-specific location in notebooks.

    Raises
    ------
    ValueError
        If the name is not a plain file stem or ``data`` is not rounded to ``digits``
        (checked before anything is written).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> with paper_style():                                      # doctest: +SKIP
    ...     data = rounded({"x": [0.0, 1.0], "y": [0.0, 2.0]})
    ...     fig, ax = plt.subplots(); _ = ax.plot(data["x"], data["y"])
    ...     save_figure(fig, "example", data=data)

    The figure's layout engine (constrained layout of :data:`STYLE`) is run to convergence and
    then switched off, so saving the same figure twice gives the same bytes. The folder is
    :func:`paperlib.paths.output_dir` (never ``figures/`` outside ``make reproduce``).
    """
    _check_name(name)
    digits = _check_digits(figure_digits(name) if digits is None else digits)
    if data is not None and not isinstance(data, Mapping):
        raise TypeError(f"data for figure {name!r} must be a mapping, got {type(data).__name__}")
    if data is not None and not _is_rounded(data, digits):
        raise ValueError(f"data for figure {name!r} is not rounded to {digits} significant "
                         "digits: plot from paperlib.figures.rounded(data, digits) and save that")
    _freeze_layout(fig)
    out = output_dir()
    for fmt in ("svg", "png"):
        _write_if_changed(out / f"{name}.{fmt}", _render(fig, fmt))
    if data is not None:
        write_data(name, data, digits)
    return None
