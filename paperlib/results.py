"""``results.json``: the machine-readable paper-vs-ours record written by the notebooks.

Shape (issue 4)::

    {"reading": {...the default reading's options...},
     "quantities": {NAME: {"paper": float, "ours": float, "bound": float|None,
                           "achieved": float|None, "notebook": str}}}

Each notebook records the quantities it computes with :func:`record` into the run's output
folder (:func:`paperlib.paths.output_dir`: scratch, or the staging folder of ``make
reproduce``, which publishes it as ``figures/results.json``); the file is merged, not
overwritten, and written with sorted keys.

**Digits.** Every number is stored, and shown in the README, with the significant digits
that its measured spread between numerical environments supports (:data:`SPREAD`,
:func:`digits`): the last stored digit is at least ten times the spread. The spread is
measured by ``tests/benchmark_spread.py`` (default environment against OpenBLAS's Prescott
kernel with numpy's SIMD dispatch reduced to its baseline and one thread) and by
``tests/benchmark_perturbation.py``. The H-inf design alone keeps three digits: its bound is
measured from the exact optimum (to 7e-8), but its achieved norm, the conditioning point's,
moves by 3.7e-5; that is the honest precision of this engine, not a formatting choice.
"""
from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import json
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .paths import README_PATH, committed_results, output_dir
from .reference import get

RESULTS_NAME = "results.json"

#: Largest relative spread of each recorded quantity (over its bound and achieved value),
#: measured on the engine of the synthesis subpackage, with the default reading's decay-rate
#: floor, by two benchmarks, the larger kept (2026-12-17; H-inf 2026-12-18):
#: ``tests/benchmark_spread.py`` under the default OpenBLAS kernel against
#: OPENBLAS_CORETYPE=Prescott with numpy's SIMD dispatch at its baseline and one thread
#: (hinf 1.6e-6, h2 4.4e-6, mixed 1.7e-5 / 2.5e-5 / 3.0e-5, scaled 4.6e-6 / 2.3e-5 / 2.2e-5),
#: and ``tests/benchmark_perturbation.py`` (plant data times 1 + 1e-10 N(0, 1), 10 seeds:
#: hinf 3.7e-5 (bound 7.1e-8, achieved 3.7e-5), h2 6.3e-6; the mixed and scaled designs as
#: recorded, without the conditioning stage: levels 3.0e-5 and 2.3e-5, indices 3.9e-5 and
#: 3.0e-5). The H-inf bound is measured from the exact optimum
#: (:mod:`paperlib.synthesis.riccati`); before that it moved with the solver's stopping point
#: (2.2e-4, two digits). Before the floor and the tight conditioning stage these were 5e-4 to
#: 4.4e-3. scaled.alpha is a grid value (step 0.1). Re-measured 2026-12-24 by
#: ``tests/benchmark_spread.py`` after the mixed problems below lyapunov_scale 1 are probed at
#: 1 and re-solved (7d6144b): hinf 7.5e-10, h2 2.2e-7, mixed 1.4e-5 / 5.1e-6 / 1.9e-5, scaled
#: 3.9e-5 / 3.8e-5 / 1.2e-5; the scaled levels are raised to that.
SPREAD: dict[str, float] = {
    "hinf_alone.gamma1": 3.7e-5,
    "h2_alone.gamma2": 6.3e-6,
    "mixed.gamma1": 3.0e-5,
    "mixed.gamma2": 3.0e-5,
    "mixed.index": 3.9e-5,
    "scaled.alpha": 0.05,
    "scaled.gamma1": 3.9e-5,
    "scaled.gamma2": 3.9e-5,
    "scaled.index": 3.0e-5,
    # not a recorded quantity: the largest pointwise relative change of notebook 03's loop
    # curves (|W_s S|, |W_u K S|, |W_T T| of both designs) between the two environments,
    # 9.1e-2 (|W_u K S| and |W_T T| of the H-inf design), measured before the decay-rate
    # floor and kept as a conservative bound; its peaks are printed with it
    "loops.peak": 9.1e-2,
}
#: Spread of the quantities as the calibration and the reading search compute them
#: (:data:`paperlib.calibration.FIT_OPTIONS`: the optimisation stage's bounds, without the
#: conditioning stage), where it is larger than :data:`SPREAD`. Only the H-inf level differs:
#: notebook 03 records a conditioned design, whose bound is measured from the exact optimum,
#: while a fit design's bound is the solver's own stopping point (3.7e-4 on gamma1^2 under the
#: 1e-10 perturbation of ``tests/benchmark_perturbation.py``, the optimum column: 1.9e-4 on
#: gamma1).
FIT_SPREAD: dict[str, float] = {"hinf_alone.gamma1": 1.9e-4}
#: Spread assumed for a quantity not in :data:`SPREAD` (three digits).
DEFAULT_SPREAD = 1e-4
#: The last stored digit is at least this many times the spread.
SPREAD_MARGIN = 10.0


def spread(name: str, fit: bool = False) -> float:
    """Measured relative spread of quantity ``name`` (:data:`SPREAD`; with ``fit``, as the
    calibration computes it, :data:`FIT_SPREAD`; :data:`DEFAULT_SPREAD` if unknown).

    Examples
    --------
    >>> spread("hinf_alone.gamma1") < spread("hinf_alone.gamma1", fit=True)
    True
    """
    value = SPREAD.get(name, DEFAULT_SPREAD)
    return max(value, FIT_SPREAD.get(name, 0.0)) if fit else value


def digits(name: str, fit: bool = False) -> int:
    """Significant digits stored for quantity ``name``: the last digit >= 10 x its spread
    (:func:`spread`; ``fit`` for the calibration's values).

    A value with d significant digits is resolved to at worst 10^-d relative (leading digit
    9), so d = floor(-log10(SPREAD_MARGIN x spread)), at least 1.

    Examples
    --------
    >>> digits("h2_alone.gamma2"), digits("scaled.alpha"), digits("hinf_alone.gamma1", fit=True)
    (4, 1, 2)
    """
    return max(1, math.floor(-math.log10(SPREAD_MARGIN * spread(name, fit))))


#: Significant digits of the stored relative deviation from the paper (fewer where the
#: spread says so, :func:`rounded_deviation`).
DEVIATION_DIGITS = 2
#: Recorded quantities that are grid values (exact where computed; their :data:`SPREAD` is
#: the grid step's).
GRID_QUANTITIES = ("scaled.alpha",)


def spread_rtol(*names: str, fit: bool = False) -> float:
    """Relative uncertainty to print values of the kind of quantities ``names`` with:
    :data:`SPREAD_MARGIN` times their largest :func:`spread` (``fit`` for values computed as
    the calibration computes them).

    Examples
    --------
    >>> spread_rtol("hinf_alone.gamma1") == SPREAD_MARGIN * SPREAD["hinf_alone.gamma1"]
    True
    """
    return SPREAD_MARGIN * max(spread(n, fit) for n in names)


def format_uncertain(x: float, err: float, signed: bool = False) -> str:
    """``x`` known to +-``err``, printed with the digits that ``x - err`` and ``x + err`` share.

    The rendering is the same for every value in the interval unless a rounding boundary
    falls inside it, in which case fewer digits are used (down to one); an interval that
    contains 0 prints as "0" (so a sign that round-off decides is not printed). This is
    how unchecked notebook cells print design-derived numbers that move between machines.

    Raises
    ------
    ValueError
        ``err`` negative or not finite.

    Examples
    --------
    >>> format_uncertain(0.0345, 1e-6), format_uncertain(0.0345, 2e-4)
    ('0.0345', '0.03')
    >>> format_uncertain(9.63, 0.05, signed=True)
    '+10'
    >>> format_uncertain(-0.02, 0.05, signed=True)
    '0'
    """
    if not (math.isfinite(err) and err >= 0):
        raise ValueError(f"err = {err!r} is out of range: allowed a finite value >= 0")
    if not math.isfinite(x):
        return str(x)
    lo, hi = x - err, x + err
    if lo <= 0.0 <= hi:
        return "0"
    sign = "+" if signed else ""
    def shown(v: float, d: int) -> str:
        return f"{float(f'{v:.{d}g}'):{sign}g}"

    for d in (4, 3, 2, 1):
        if shown(lo, d) == shown(hi, d):
            return shown(lo, d)
    return shown(x, 1)


def decade(x: float) -> str:
    """The decade ``x`` lies in, "1e{k} .. 1e{k+1}" with k = floor(log10 x): how notebooks print
    solver figures that move by factors between machines (cond(I - XY), margins, fastest
    controller poles). Rounding log10 instead flipped the beam's H-inf conditioning margin
    (0.0030 .. 0.0044 under 1e-10 perturbations) between "1e-3" and "1e-2".

    Raises
    ------
    ValueError
        ``x`` not a finite number > 0.

    Examples
    --------
    >>> decade(0.0044), decade(894.0)
    ('1e-3 .. 1e-2', '1e2 .. 1e3')
    """
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"x = {x!r} is out of range: allowed a finite number > 0")
    k = math.floor(math.log10(x))
    return f"1e{k} .. 1e{k + 1}"


def deviation(name: str, ours: float, fit: bool = False) -> float:
    """(ours - paper) / |paper| from the unrounded value, stored as :func:`rounded_deviation`.

    Examples
    --------
    >>> deviation("mixed.gamma1", 0.151965)
    -0.37
    """
    paper = get(name).value
    return rounded_deviation(name, (float(ours) - paper) / abs(paper), fit)


def rounded_deviation(name: str, d: float, fit: bool = False) -> float:
    """Relative deviation ``d`` of quantity ``name`` as stored: :data:`DEVIATION_DIGITS`
    significant digits, and no more decimals than the spread of ``name`` supports.

    ``d = ours / paper - 1`` moves by ``|1 + d|`` times the relative spread of ``ours``
    (:data:`SPREAD`); its last stored decimal is at least :data:`SPREAD_MARGIN` times that.
    Two significant digits alone failed near 0: the calibrated mixed.gamma2's 0.8 % was
    stored as 0.0082 and as 0.0081 under the second numerical environment. A grid quantity
    (:data:`GRID_QUANTITIES`) is exact where it is computed: two digits.

    Examples
    --------
    >>> rounded_deviation("mixed.gamma1", -0.36947), rounded_deviation("mixed.gamma2", 0.00815)
    (-0.37, 0.008)
    >>> rounded_deviation("scaled.alpha", 0.142857)
    0.14
    """
    d = float(d)
    if d == 0.0 or not math.isfinite(d):
        return d
    decimals = DEVIATION_DIGITS - 1 - math.floor(math.log10(abs(d)))
    if name not in GRID_QUANTITIES:
        err = SPREAD_MARGIN * abs(1.0 + d) * spread(name, fit)
        decimals = min(decimals, math.floor(-math.log10(err)))
    return float(round(d, max(decimals, 0)))


def _round(x: float | None, name: str, fit: bool = False) -> float | None:
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"results.json cannot store a non-finite number ({x}) for {name}")
    return float(f"{x:.{digits(name, fit) - 1}e}")


def results_path() -> Path:
    """``results.json`` of this run's output folder (:func:`paperlib.paths.output_dir`)."""
    return output_dir() / RESULTS_NAME


def load(path: Path | None = None) -> dict[str, Any]:
    """The record: this run's (output folder) if it has quantities, else the committed one.

    A run record without quantities (e.g. only the ``calibrated`` block that notebook 07
    wrote when run alone) does not hide the committed table.

    Parameters
    ----------
    path : pathlib.Path, optional
        Read exactly this file instead (empty skeleton if it does not exist).
    """
    if path is None:
        run = results_path()
        has_table = run.exists() and bool(json.loads(run.read_text()).get("quantities"))
        path = run if has_table else committed_results()
    if path.exists():
        return json.loads(path.read_text())
    return {"reading": {}, "quantities": {}}


def _write(data: dict[str, Any], path: Path) -> None:
    text = json.dumps(data, indent=2, sort_keys=True) + "\n"
    if not path.exists() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(path)


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """Exclusive lock for a read-modify-write of ``path`` (notebooks may run in parallel)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(f".{path.name}.lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _merge(path: Path, update: Callable[[dict[str, Any]], None]) -> None:
    """Apply ``update`` to the record at ``path`` under the lock and write it atomically."""
    with _locked(path):
        data = load(path)
        update(data)
        _write(data, path)


def record(name: str, ours: float, bound: float | None = None, achieved: float | None = None,
           notebook: str = "", path: Path | None = None) -> None:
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
    path : pathlib.Path, optional
        File to merge into; default :func:`results_path` (this run's output folder).

    Raises
    ------
    KeyError
        If ``name`` is not in :mod:`paperlib.reference`.
    ValueError
        If a value is not finite (nothing is written).

    Examples
    --------
    >>> record("mixed.gamma1", 0.152, bound=0.152, achieved=0.129)  # doctest: +SKIP
    """
    path = results_path() if path is None else path
    paper = get(name).value
    row = {"paper": paper, "ours": _round(ours, name), "bound": _round(bound, name),
           "achieved": _round(achieved, name), "digits": digits(name), "notebook": notebook,
           "deviation": deviation(name, ours)}
    _merge(path, lambda data: data["quantities"].__setitem__(name, row))


def finding_digits(spread: float) -> int:
    """Significant digits kept for a finding whose measured relative spread is ``spread``.

    The same rule as :func:`digits`: the last stored digit is at least
    :data:`SPREAD_MARGIN` times the spread; an exact (integer-valued) finding passes 0.

    Raises
    ------
    ValueError
        If ``spread`` is negative or not finite.

    Examples
    --------
    >>> finding_digits(1e-4), finding_digits(0.0)
    (3, 6)
    """
    if not (math.isfinite(spread) and spread >= 0):
        raise ValueError(f"spread = {spread!r} is out of range: allowed a finite value >= 0")
    if spread == 0:
        return FINDING_MAX_DIGITS
    return max(1, min(FINDING_MAX_DIGITS, math.floor(-math.log10(SPREAD_MARGIN * spread))))


#: Digits of a finding with zero spread (an integer such as a controller order).
FINDING_MAX_DIGITS = 6


def record_finding(name: str, value: float, spread: float, notebook: str = "",
                   path: Path | None = None) -> None:
    """Store a result that has no paper counterpart (``findings`` block of the record).

    Issues 12, 13 and 15 add numbers the paper does not print (the engineering view of the
    final controller, the true trade-off, the calibrated reading). Each is stored under
    ``data["findings"][name]`` as ``{"value", "spread", "digits", "notebook"}``, rounded to
    :func:`finding_digits` of its measured relative ``spread``; the stale check compares it
    with ten times that spread.

    Parameters
    ----------
    name : str
        Dotted name, e.g. ``"engineering.k_order_reduced"``.
    value : float
        The number (finite).
    spread : float
        Its measured relative spread between numerical environments (0 for exact integers).
    notebook : str
        Notebook that computed it.
    path : pathlib.Path, optional
        File to merge into; default :func:`results_path`.

    Raises
    ------
    ValueError
        If ``name`` is empty, ``value`` is not finite or ``spread`` is out of range
        (nothing is written).

    Examples
    --------
    >>> record_finding("engineering.k_order_reduced", 5, spread=0.0)  # doctest: +SKIP
    """
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"name = {name!r} is not allowed: expected a non-empty dotted name")
    d = finding_digits(spread)
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"results.json cannot store a non-finite number ({value}) for {name}")
    row = {"value": float(f"{value:.{d - 1}e}"), "spread": float(spread), "digits": d,
           "notebook": notebook}
    path = results_path() if path is None else path
    _merge(path, lambda data: data.setdefault("findings", {}).__setitem__(name, row))


@dataclass(frozen=True)
class Claim:
    """One claim of section 6 and how far this repository reproduces it.

    Attributes
    ----------
    claim : str
        The claim, in the paper's words or numbers.
    verdict : str
        One of :data:`VERDICTS`.
    evidence : str
        Where the evidence is (notebook cell or figure) and what it shows, in words.
    """

    claim: str
    verdict: str
    evidence: str

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict = {self.verdict!r} is not allowed: expected one of "
                             f"{VERDICTS}")


#: The classification of a claim (issue 12).
VERDICTS: tuple[str, ...] = ("reproduced", "reproduced under the calibrated reading",
                             "not reproduced")


def record_calibrated(structure: str, reading: dict[str, Any],
                      bound: dict[str, float | None], achieved: dict[str, float | None],
                      deviations: dict[str, float | None], ratios: dict[str, float | None],
                      claims: list[Claim], notebook: str = "",
                      path: Path | None = None) -> None:
    """Store the calibrated reading of notebook 07 (``calibrated`` block of the record).

    Parameters
    ----------
    structure : str
        Name of the fitted structure (e.g. "D_k = 0 with an H2 channel").
    reading : dict
        ``Reading.describe()`` of the fitted reading (its scales are search-lattice values,
        stored as they are).
    bound, achieved : dict
        Quantity name (:data:`TABLE_QUANTITIES`) -> LMI bound / achieved norm at the fit;
        stored with :func:`digits` of each quantity as the calibration computes it
        (``fit=True``).
    deviations : dict
        Quantity name -> the fit's relative deviation (scaled.alpha: the flat-band deviation
        of :class:`paperlib.calibration.AlphaResult`), two digits.
    ratios : dict
        "gamma1", "gamma2" -> mixed over single-objective levels at the fit (2 digits: a
        ratio of two levels, each known to about 1e-3).
    claims : list of Claim
        Every claim of section 6, classified.
    notebook, path : str, pathlib.Path
        The notebook that fitted the reading, and the record to merge into (default
        :func:`results_path`).

    Raises
    ------
    KeyError
        A quantity name unknown to :mod:`paperlib.reference`.
    ValueError
        A missing or non-finite value (nothing is written).

    Examples
    --------
    >>> record_calibrated("D_k free", {}, {}, {}, {}, {}, [])   # doctest: +SKIP
    """
    rows = {}
    for name in TABLE_QUANTITIES:
        b, a, d = bound.get(name), achieved.get(name), deviations.get(name)
        if b is None or d is None:
            raise ValueError(f"the calibrated record needs {name} (bound and deviation)")
        rows[name] = {"paper": get(name).value, "ours": _round(b, name, fit=True),
                      "bound": _round(b, name, fit=True),
                      "achieved": _round(a, name, fit=True),
                      "digits": digits(name, fit=True),
                      "deviation": rounded_deviation(name, d, fit=True)}
    for k, v in ratios.items():
        if v is None or not math.isfinite(v):
            raise ValueError(f"ratio {k} = {v!r} cannot be stored")
    block = {"structure": structure, "reading": reading, "quantities": rows,
             "ratios": {k: float(f"{v:.1e}") for k, v in ratios.items()},
             "claims": [dataclasses.asdict(c) for c in claims], "notebook": notebook}
    path = results_path() if path is None else path
    _merge(path, lambda data: data.__setitem__("calibrated", block))


def record_reading(reading: dict[str, Any], path: Path | None = None) -> None:
    """Store the default reading's options (``Reading.describe()``) in this run's record."""
    path = results_path() if path is None else path
    _merge(path, lambda data: data.__setitem__("reading", reading))


#: Section-6 quantities of the paper-vs-ours table, in table order.
TABLE_QUANTITIES: tuple[str, ...] = (
    "hinf_alone.gamma1", "h2_alone.gamma2", "mixed.gamma1", "mixed.gamma2", "mixed.index",
    "scaled.alpha", "scaled.gamma1", "scaled.gamma2", "scaled.index",
)


def flat_band_deviation(band: tuple[float, float]) -> float:
    """Deviation of the paper's alpha = 0.7 from a flat band of the alpha search: 0 inside
    ``band`` (ends included), else its distance from the band over 0.7 (unsigned).

    The index is flat near its optimum (notebook 05: grid alphas within 0.5 % of the best),
    so the best grid point alone means no more than the band it lies in.

    Examples
    --------
    >>> flat_band_deviation((0.7, 0.9)), round(flat_band_deviation((0.8, 0.9)), 4)
    (0.0, 0.1429)
    """
    lo, hi = (float(b) for b in band)
    paper = get("scaled.alpha").value
    if lo <= paper <= hi:
        return 0.0
    return min(abs(lo - paper), abs(hi - paper)) / paper


def _alpha_band(data: dict[str, Any]) -> tuple[float, float] | None:
    """The flat band notebook 05 recorded (``alpha_search.flat_band_low/high``), if any."""
    f = data.get("findings", {})
    ends = [f.get(f"alpha_search.flat_band_{e}", {}).get("value") for e in ("low", "high")]
    return None if None in ends else (float(ends[0]), float(ends[1]))


def markdown_table(data: dict[str, Any] | None = None) -> str:
    """Paper-vs-ours Markdown table of ``data`` (default: :func:`load`).

    Columns ``quantity | paper | ours | bound | achieved | relative deviation``; the rows are
    :data:`TABLE_QUANTITIES` then any other recorded quantity (sorted). Our numbers are shown
    with the digits stored for them (:func:`digits`); the paper's as printed. A quantity not
    in ``data`` reads "not computed"; a missing bound/achieved value "-". The relative
    deviation is the stored :func:`deviation` (from the unrounded value); for
    ``scaled.alpha`` it is :func:`flat_band_deviation` of the recorded flat band, with the
    band, where notebook 05 recorded one (the calibrated column counts it the same way).
    Ends with a newline.

    Examples
    --------
    >>> markdown_table({"quantities": {}}).splitlines()[0]
    '| quantity | paper | ours | bound | achieved | relative deviation |'
    """
    data = load() if data is None else data
    q = data.get("quantities", {})
    cal = data.get("calibrated")
    names = list(TABLE_QUANTITIES) + sorted(n for n in q if n not in TABLE_QUANTITIES)

    def f(x: float | None, name: str) -> str:
        return "-" if x is None else f"{float(x):.{digits(name)}g}"

    head = "| quantity | paper | ours | bound | achieved | relative deviation |"
    rule = "|---|---|---|---|---|---|"
    if cal is not None:
        head += " calibrated | calibrated deviation |"
        rule += "---|---|"
    lines = [head, rule]
    for name in names:
        paper = get(name).value
        row = q.get(name)
        extra = ""
        if cal is not None:
            c = cal["quantities"].get(name)
            extra = " - | - |" if c is None else f" {f(c['ours'], name)} | {c['deviation']:+.2f} |"
        if row is None or row.get("ours") is None:
            lines.append(f"| {name} | {paper:.3g} | not computed | - | - | - |{extra}")
            continue
        dev = row.get("deviation")
        dev = deviation(name, row["ours"]) if dev is None else dev
        dev_cell = f"{dev:+.2f}"
        band = _alpha_band(data) if name == "scaled.alpha" else None
        if band is not None:
            dev_cell = f"{flat_band_deviation(band):+.2f} (flat band {band[0]:g}-{band[1]:g})"
        lines.append(f"| {name} | {paper:.3g} | {f(row['ours'], name)} | "
                     f"{f(row.get('bound'), name)} | {f(row.get('achieved'), name)} | "
                     f"{dev_cell} |{extra}")
    out = "\n".join(lines) + "\n"
    if cal is not None:
        out += "\n" + calibrated_text(data)
    return out


def _ratio_range(rows: dict[str, Any], names: tuple[str, ...]) -> tuple[float, float]:
    """Smallest and largest ours / paper over ``names`` (absent or alpha rows skipped), as
    1 + the stored deviation (computed from the unrounded value, two digits)."""
    r = [1.0 + (rows[n]["deviation"] if rows[n].get("deviation") is not None
                else deviation(n, rows[n]["ours"]))
         for n in names if n in rows and rows[n].get("ours") is not None and n != "scaled.alpha"]
    return min(r), max(r)


def calibrated_text(data: dict[str, Any]) -> str:
    """The verdict under the table and the claims table, from the ``calibrated`` block.

    Three sentences generated from the record (so they never disagree with it): how many
    quantities each reading reproduces within the paper's printed digits, the signed ratios
    ours/paper of the default and the calibrated reading, the closest reading and the
    mixed/single ratios it reaches; then one table row per claim of section 6.
    Ends with a newline.
    """
    cal = data["calibrated"]
    rows_c = cal["quantities"]
    rows_d = data.get("quantities", {})
    names = tuple(n for n in TABLE_QUANTITIES if n != "scaled.alpha")
    def hit(rows: dict[str, Any]) -> int:
        return sum(1 for n in names if n in rows and rows[n].get("ours") is not None
                   and get(n).agrees(rows[n]["ours"]))
    lo_c, hi_c = _ratio_range(rows_c, names)
    r = cal["reading"]
    scales = ", ".join(f"{k} = {r[k]:g}" for k in ("W_u_gain", "sigma_n", "W_s_gain", "m")
                       if k in r)
    worst = max(abs(rows_c[n]["deviation"]) for n in TABLE_QUANTITIES)
    text = []
    if all(n in rows_d for n in names):
        lo_d, hi_d = _ratio_range(rows_d, names)
        text.append(f"Under the printed scales (default reading) {hit(rows_d)} of the 8 "
                    f"section-6 levels and indices are reproduced within the paper's printed "
                    f"digits; ours/paper lies between {lo_d:.2f} and {hi_d:.2f}.")
    text.append(f"The closest reading found by the calibration of notebook 07 is "
                f"'{cal['structure']}' with {scales}: ours/paper between {lo_c:.2f} and "
                f"{hi_c:.2f} (worst relative deviation {worst:.2f}; {hit(rows_c)} of 8 within "
                f"the printed digits).")
    text.append(f"Its mixed/single ratios are {cal['ratios']['gamma1']:.2g} (gamma1) and "
                f"{cal['ratios']['gamma2']:.2g} (gamma2) against the paper's "
                f"{get('mixed.gamma1').value / get('hinf_alone.gamma1').value:.2f} and "
                f"{get('mixed.gamma2').value / get('h2_alone.gamma2').value:.2f}.")
    out = " ".join(text) + "\n"
    if cal.get("claims"):
        out += "\n| claim of section 6 | verdict | evidence |\n|---|---|---|\n"
        out += "".join(f"| {c['claim']} | {c['verdict']} | {c['evidence']} |\n"
                       for c in cal["claims"])
    return out


README_START = "<!-- paper-vs-ours:start -->"
README_END = "<!-- paper-vs-ours:end -->"


def readme_text(text: str, data: dict[str, Any]) -> str:
    """``text`` (a README) with :func:`markdown_table` of ``data`` between the markers.

    Raises
    ------
    ValueError
        If the markers are missing.
    """
    if README_START not in text or README_END not in text:
        raise ValueError(f"the README lacks the {README_START} / {README_END} markers")
    head, rest = text.split(README_START, 1)
    tail = rest.split(README_END, 1)[1]
    return f"{head}{README_START}\n{markdown_table(data)}{README_END}{tail}"


def update_readme(readme: Path = README_PATH, data: dict[str, Any] | None = None) -> bool:
    """Write :func:`markdown_table` between the README's paper-vs-ours markers.

    Called by ``make reproduce`` when it publishes a run, so the README shows what this run
    computed. Returns True if the file changed.

    Raises
    ------
    ValueError
        If the README lacks the markers (nothing is written).
    """
    text = readme.read_text()
    new = readme_text(text, load() if data is None else data)
    if new == text:
        return False
    tmp = readme.with_name(f".{readme.name}.tmp")
    tmp.write_text(new)
    tmp.replace(readme)
    return True
