"""Calibration of the paper's unstated scales against its section-6 numbers (notebook 07).

The structural search of :mod:`paperlib.readings` fixes the *scales* at their printed values.
This module fits them: for each discrete structural choice (a base :class:`Reading`, e.g.
``controller_feedthrough="zero_with_h2"``) it searches the continuous scales

- ``W_u_gain`` (sec. 6 prints 0.001), ``W_s_gain`` (0.09, "with gain adjustment"),
- ``sigma_n`` (sensor-noise intensity, unstated: n is "unit variance"),
- ``m`` (payload, Table 1: "0 till 0.5kg")

to minimise the worst relative deviation ``|ours - paper| / paper`` over the section-6
quantities (:data:`paperlib.results.TABLE_QUANTITIES`), in four steps (:func:`calibrate`):

1. a coarse grid (:data:`COARSE_GRID`: ``W_u_gain`` x ``sigma_n``, the printed-value suspect
   and the unstated noise scale), for every structure, evaluated on 2 processes
   (:func:`paperlib.readings.search`);
2. a coordinate (pattern) search from each structure's best grid point over all four scales
   (:func:`refine`): each round tries every scale once up and once down (a factor
   :data:`STEP_FACTOR` for the gains, a step :data:`STEP_M` for m; both proposals of a scale
   in parallel), keeps the best improvement, and halves the steps (square root of the factor)
   after a round without one;
3. the influence of each scale (:attr:`Refinement.influence`): the largest change of the worst
   deviation that one first-round step of that scale made, from the point the search stood
   at; it ranks the scales (:meth:`Calibration.scale_ranking`);
4. the worst-deviation map of the best structure (:class:`DeviationMap`): a 3 x 3 grid over
   its two most influential scales, centred on the fit, spaced by the first steps of the
   search (:func:`map_values`), the other scales at the fit's values.

No reading is evaluated twice in one calibration (the evaluations are kept by
:func:`calibrate` for its own run; a map point the grid or the search has made is reused).

The alpha search of section 6 (eq. 40-41, ``P_2 = alpha P_inf``) gives the four ``scaled.*``
quantities (:func:`alpha_search`, the sweep of :mod:`paperlib.sweeps` on a coarse grid of
alpha). With ``fit_alpha=True`` (the default, notebook 07's runs) all nine quantities enter
the search's objective: a candidate gets an alpha search (committed run: :data:`ALPHA_FIT_GRID`,
the paper's 0.7 and 1; wide run: :data:`WIDE_ALPHA_FIT_GRID`) unless its five fixed-weight
quantities alone already deviate as much as the best point's nine (it cannot win); the coarse
grid only picks the starting points, by the five fixed-weight quantities. The fit
then gets the finer alpha search of :data:`ALPHA_GRID`. ``fit_alpha=False`` minimises the five
fixed-weight quantities only.

The alpha deviation is that of a flat optimum: the paper's 0.7 counts as met (deviation 0)
when it lies in the band of grid alphas whose index bound is within :data:`FLAT_RTOL` of the
best; otherwise the distance from the band, relative to 0.7.

All designs use :data:`FIT_OPTIONS`: ``condition=False``, as notebook 05's alpha sweep (the
bounds are those of the optimisation stage; every design is still verified), and the mixed
design's scaling probe at alpha = 1 as the alpha sweep takes it
(:data:`paperlib.sweeps.SHARED_PROBE`; at alpha = 1 that is the design's own probe). So an
evaluation's mixed design is the alpha search's point at alpha = 1 and notebook 05's at the
default reading, and a run with a design store (:mod:`paperlib.synthesis.store`) computes it
once.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from . import reference
from .plant import Reading, generalized_plant
from .readings import MIXED_WEIGHTS, QUANTITIES, label, map_jobs, search
from .results import VERDICTS, flat_band_deviation
from .sweeps import SHARED_PROBE, alpha_sweep, best_point, successful

__all__ = ["SCALES", "BOUNDS", "FIT_OPTIONS", "ALPHA_FIT_GRID", "WIDE_ALPHA_FIT_GRID",
           "ALPHA_GRID", "STRUCTURES", "WIDE_STRUCTURES", "COARSE_GRID", "WIDE_COARSE_GRID",
           "PRINTED_SCALES", "AlphaResult", "Evaluation", "Step", "Refinement", "DeviationMap",
           "Calibration", "add_alpha", "fixed_part", "alpha_search", "with_alpha", "evaluate",
           "rank_scales", "refine", "map_values", "deviation_map", "calibrate", "with_scales",
           "design_setup", "describe_scales", "paper_values", "number_verdict",
           "paper_reduction_range", "reduction_verdict"]

#: The scales fitted, in the order the coordinate search tries them.
SCALES: tuple[str, ...] = ("W_u_gain", "sigma_n", "W_s_gain", "m")
#: Search range of each scale (m: Table 1's payload range [kg]).
BOUNDS: dict[str, tuple[float, float]] = {"W_u_gain": (1e-4, 0.1), "W_s_gain": (0.01, 1.0),
                                          "sigma_n": (0.01, 10.0), "m": (0.0, 0.5)}
#: Scales searched by factors (the others, m, by additive steps).
LOG_SCALES = frozenset({"W_u_gain", "W_s_gain", "sigma_n"})
#: First factor of the coordinate search on a gain (then its square root, and so on).
STEP_FACTOR = 1.5
#: First step of the coordinate search on m [kg] (then halved).
STEP_M = 0.125
#: Design options of every calibration design (the optimisation stage's bounds; the mixed
#: design's probe at alpha = 1 as in the alpha search, see the module docstring).
FIT_OPTIONS: dict[str, Any] = {"condition": False, **SHARED_PROBE}
#: alpha grid of the alpha search inside the objective (``fit_alpha=True``) of the committed
#: run: the paper's alpha and 1 (the reduction's reference, the evaluation's own mixed design,
#: so one more design per candidate). 0.7 counts as met when its index bound is within
#: :data:`FLAT_RTOL` of alpha = 1's or below it; the fit's own search is on :data:`ALPHA_GRID`.
ALPHA_FIT_GRID: tuple[float, ...] = (0.7, 1.0)
#: alpha grid of the objective in the wide run (four designs per candidate).
WIDE_ALPHA_FIT_GRID: tuple[float, ...] = (0.5, 0.7, 1.0, 1.5)
#: alpha grid of the alpha search at the fitted reading (steps of 0.1 around the optimum
#: the default reading's full search finds, notebook 05; includes 1 for the reduction).
ALPHA_GRID: tuple[float, ...] = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2)
#: Index bounds within this fraction of the best count as the flat optimum of the alpha search.
FLAT_RTOL = 5e-3
#: Discrete structures calibrated by the committed run.
STRUCTURES: dict[str, Reading] = {
    "D_k free": Reading(),
    "D_k = 0 with an H2 channel": Reading(controller_feedthrough="zero_with_h2"),
}
#: Structures of the wide run (adds D_k = 0 everywhere and separate inputs per channel).
WIDE_STRUCTURES: dict[str, Reading] = {
    **STRUCTURES,
    "D_k = 0 everywhere": Reading(controller_feedthrough="zero"),
    "separate inputs": Reading(channel_inputs="separate"),
    "separate inputs, D_k = 0 with an H2 channel":
        Reading(channel_inputs="separate", controller_feedthrough="zero_with_h2"),
}
#: Coarse grid of the committed run: W_u (printed 0.001; its one-digit slip 0.01 is a grid
#: point) and the unstated noise intensity sigma_n. Only the starting points of the search:
#: the map is drawn over the scales the search finds most influential (:class:`DeviationMap`).
COARSE_GRID: dict[str, tuple[float, ...]] = {"W_u_gain": (0.005, 0.01, 0.02),
                                             "sigma_n": (0.3, 1.0)}
#: Coarse grid of the wide run.
WIDE_COARSE_GRID: dict[str, tuple[float, ...]] = {"W_u_gain": (0.002, 0.005, 0.01, 0.02, 0.05),
                                                  "sigma_n": (0.1, 0.3, 1.0, 3.0)}
#: The paper's own value of each scale where it prints one (sec. 6: W_u = 0.001, W_s gain
#: 0.09; sec. 3: unit-variance noise, sigma_n = 1). The payload has none (Table 1: a range).
#: (The ledger's defaults of :class:`Reading` are these printed values.)
PRINTED_SCALES: dict[str, float] = {k: getattr(Reading(), k)
                                    for k in ("W_u_gain", "W_s_gain", "sigma_n")}
#: The section-6 quantities of the alpha search.
SCALED: tuple[str, ...] = ("scaled.alpha", "scaled.gamma1", "scaled.gamma2", "scaled.index")
PAPER_ALPHA = reference.get("scaled.alpha").value


# ----------------------------------------------------------------------------- records
@dataclass(frozen=True)
class AlphaResult:
    """Alpha search of one reading (eq. 40-41, weights 0.6 / 0.4).

    Attributes
    ----------
    alphas, index_bounds : tuple
        The grid and each point's index bound (None where the design failed).
    best_alpha : float
        Grid alpha of the smallest index bound.
    gamma1_bound, gamma2_bound, gamma1, gamma2, index_bound, index_achieved : float
        Bounds and achieved norms at ``best_alpha``.
    index_at_one : float or None
        Index bound at alpha = 1 (the design of eq. 33), if 1 is on the grid.
    band : (float, float)
        Smallest and largest grid alpha within :data:`FLAT_RTOL` of the best index bound.
    """

    alphas: tuple[float, ...]
    index_bounds: tuple[float | None, ...]
    best_alpha: float
    gamma1_bound: float
    gamma2_bound: float
    gamma1: float
    gamma2: float
    index_bound: float
    index_achieved: float
    index_at_one: float | None
    band: tuple[float, float]

    @property
    def reduction(self) -> float | None:
        """Relative reduction of the index bound from alpha = 1 to the best alpha."""
        if self.index_at_one is None:
            return None
        return 1.0 - self.index_bound / self.index_at_one

    @property
    def alpha_deviation(self) -> float:
        """0 if the paper's alpha lies in the flat band, else its distance from it / 0.7."""
        return flat_band_deviation(self.band)

    def bound(self) -> dict[str, float]:
        """The four scaled.* quantities from the bounds (alpha: the best grid alpha)."""
        return {"scaled.alpha": self.best_alpha, "scaled.gamma1": self.gamma1_bound,
                "scaled.gamma2": self.gamma2_bound, "scaled.index": self.index_bound}

    def achieved(self) -> dict[str, float]:
        """The same from the achieved norms of the best grid point's controller."""
        return {"scaled.alpha": self.best_alpha, "scaled.gamma1": self.gamma1,
                "scaled.gamma2": self.gamma2, "scaled.index": self.index_achieved}


@dataclass(frozen=True)
class Evaluation:
    """Section-6 quantities of one reading and their deviations from the paper.

    Attributes
    ----------
    reading : Reading
    bound, achieved : dict
        Quantity name -> LMI bound / achieved norm (None where a design failed); the scaled.*
        quantities only if an alpha search was run.
    errors : dict
        Design -> error text of the failed designs.
    alpha : AlphaResult or None
        The alpha search, if run.
    """

    reading: Reading
    bound: dict[str, float | None]
    achieved: dict[str, float | None]
    errors: dict[str, str] = field(default_factory=dict)
    alpha: AlphaResult | None = None

    @property
    def deviations(self) -> dict[str, float | None]:
        """Signed relative deviation (ours - paper) / paper of every quantity (bounds);
        scaled.alpha: :attr:`AlphaResult.alpha_deviation` (unsigned, flat band)."""
        out: dict[str, float | None] = {}
        for name, v in self.bound.items():
            if name == "scaled.alpha":
                out[name] = None if self.alpha is None else self.alpha.alpha_deviation
            else:
                ref = reference.get(name).value
                out[name] = None if v is None else (float(v) - ref) / ref
        return out

    @property
    def worst(self) -> float:
        """Largest |deviation| (inf if a design failed)."""
        devs = self.deviations
        if any(d is None for d in devs.values()) or not devs:
            return math.inf
        return max(abs(d) for d in devs.values())

    @property
    def ratios(self) -> dict[str, float | None]:
        """Mixed over single-objective levels (paper: 0.241 / 0.219 and 0.327 / 0.286)."""
        b = self.bound
        out = {}
        for key, mixed, single in (("gamma1", "mixed.gamma1", "hinf_alone.gamma1"),
                                   ("gamma2", "mixed.gamma2", "h2_alone.gamma2")):
            m, s = b.get(mixed), b.get(single)
            out[key] = None if m is None or s is None else m / s
        return out

    @property
    def scales(self) -> dict[str, float]:
        """The fitted scales of this reading."""
        return {k: getattr(self.reading, k) for k in SCALES}


@dataclass(frozen=True)
class Step:
    """One batch of the coordinate search: the proposals along one scale from ``centre``.

    Attributes
    ----------
    round : int
        Round of :func:`refine` (0 = the first, at the largest steps).
    scale : str
        The scale moved (one of :data:`SCALES`).
    centre : Evaluation
        The search's best point when the batch was proposed.
    proposals : list of Evaluation
        The (up to two) neighbours of ``centre`` along ``scale``, evaluated or reused.
    """

    round: int
    scale: str
    centre: Evaluation
    proposals: list[Evaluation]

    @property
    def change(self) -> float:
        """Largest |worst(proposal) - worst(centre)| over the five fixed-weight quantities
        (those of the map; every proposal has them, see :func:`refine`); inf if a proposal or
        the centre failed."""
        if not self.proposals:
            return 0.0
        c = fixed_part(self.centre).worst
        ws = [fixed_part(e).worst for e in self.proposals]
        return max(abs(w - c) if math.isfinite(w) and math.isfinite(c) else math.inf for w in ws)


@dataclass(frozen=True)
class Refinement:
    """Result of :func:`refine`.

    Attributes
    ----------
    best : Evaluation
        Best evaluation found (the start if nothing improved it).
    history : list of Evaluation
        Every evaluation made by the search, in order (reused ones are not repeated here).
    steps : list of Step
        Every batch, in order.
    """

    best: Evaluation
    history: list[Evaluation]
    steps: list[Step]

    @property
    def influence(self) -> dict[str, float]:
        """Scale -> :attr:`Step.change` of its first-round batch (the largest steps, from the
        point the search stood at); scales whose proposals all left :data:`BOUNDS` are absent."""
        return {st.scale: st.change for st in self.steps if st.round == 0 and st.proposals}


@dataclass(frozen=True)
class DeviationMap:
    """Worst deviation over a grid of two scales (:func:`deviation_map`).

    Attributes
    ----------
    structure : str
        Name of the structure mapped.
    scales : (str, str)
        The two scales (x, y), most influential first.
    values : dict
        Scale -> its grid values (ascending).
    centre : Reading
        The reading the map is centred on (the other scales keep its values).
    evaluations : list of Evaluation
        One per grid point, ``itertools.product`` order over ``scales`` (y fastest).
    """

    structure: str
    scales: tuple[str, str]
    values: dict[str, tuple[float, ...]]
    centre: Reading
    evaluations: list[Evaluation]


@dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    structures : dict
        Structure name -> base Reading.
    grid : dict
        Structure name -> the coarse-grid evaluations (order of :func:`itertools.product`
        over the grid spec).
    best : dict
        Structure name -> best evaluation found (refined where it was refined).
    refinements : dict
        Structure name -> its :class:`Refinement` (the refined structures only).
    best_structure : str
        Name of the structure with the smallest worst deviation.
    fit : Evaluation
        The best structure's best reading with its alpha search (all nine quantities).
    map : DeviationMap or None
        The best structure's map over its two most influential scales (None if fewer than
        two scales have an influence).
    wall_time : float
        Wall time of the whole calibration [s].
    """

    structures: dict[str, Reading]
    grid: dict[str, list[Evaluation]]
    best: dict[str, Evaluation]
    refinements: dict[str, Refinement]
    best_structure: str
    fit: Evaluation
    map: DeviationMap | None
    wall_time: float

    @property
    def ranking(self) -> list[str]:
        """Structure names, smallest worst deviation first."""
        return sorted(self.best, key=lambda n: self.best[n].worst)

    @property
    def history(self) -> dict[str, list[Evaluation]]:
        """Structure name -> the refinement's evaluations in the order they were made."""
        return {n: r.history for n, r in self.refinements.items()}

    def influence(self, structure: str | None = None) -> dict[str, float]:
        """:attr:`Refinement.influence` of ``structure`` (default: the best structure)."""
        name = self.best_structure if structure is None else structure
        return self.refinements[name].influence if name in self.refinements else {}

    def scale_ranking(self, structure: str | None = None) -> list[str]:
        """Scales of ``structure`` (default: the best), most influential first."""
        return rank_scales(self.influence(structure))

    @property
    def evaluations(self) -> list[Evaluation]:
        """Every reading evaluated (grids, refinements and the map's new points), each once:
        the refinement's evaluation (with its alpha search, if any) where there are two."""
        out: dict[Reading, Evaluation] = {e.reading: e for es in self.grid.values() for e in es}
        out.update({e.reading: e for r in self.refinements.values() for e in r.history})
        if self.map is not None:
            for e in self.map.evaluations:
                out.setdefault(e.reading, e)
        return list(out.values())


# ----------------------------------------------------------------------------- pieces
def with_scales(base: Reading, scales: Mapping[str, float]) -> Reading:
    """``base`` with the given scales, each clipped to :data:`BOUNDS` and rounded to 4
    significant digits (the search lattice; keeps the fitted reading printable exactly).

    Raises
    ------
    ValueError
        For a name that is not one of :data:`SCALES`.

    Examples
    --------
    >>> with_scales(Reading(), {"W_u_gain": 0.012345}).W_u_gain
    0.01235
    """
    bad = sorted(set(scales) - set(SCALES))
    if bad:
        raise ValueError(f"unknown scales {bad}: allowed {SCALES}")
    out = {}
    for k, v in scales.items():
        lo, hi = BOUNDS[k]
        v = min(max(float(v), lo), hi)
        out[k] = float(f"{v:.4g}")
    return dataclasses.replace(base, **out)


def design_setup(reading: Reading) -> tuple[Any, dict[str, Any]]:
    """The generalized plant of ``reading`` and the keyword arguments of its mixed and
    scaled-Lyapunov designs (:data:`FIT_OPTIONS`, H2 convention, channel columns, D_k,
    decay-rate floor)."""
    gp = generalized_plant(reading)
    w_inf, w2 = gp.channel_columns
    kw = dict(FIT_OPTIONS, h2_strictly_proper=gp.h2_strictly_proper, w_inf=w_inf, w2=w2,
              strictly_proper=reading.dk_zero(has_h2=True), decay_rate=gp.decay_rate)
    return gp, kw


def alpha_search(reading: Reading, alphas: Sequence[float] = ALPHA_GRID,
                 processes: int = 2) -> AlphaResult | None:
    """Section 6's alpha search for ``reading`` on the grid ``alphas`` (None if every design
    failed). Designs as in :func:`evaluate` (same D_k and channel convention as the mixed one).

    Examples
    --------
    >>> alpha_search(Reading(W_u_gain=0.01), (0.7, 1.0)).best_alpha       # doctest: +SKIP
    0.7
    """
    gp, kw = design_setup(reading)
    points = alpha_sweep(gp.P, gp.nmeas, gp.ncon, gp.nz2, list(alphas), weights=MIXED_WEIGHTS,
                         processes=processes, progress=False, **kw)
    good = successful(points)
    if not good:
        return None
    best = best_point(points)
    flat = [p.parameter for p in good if p.index_bound <= best.index_bound * (1 + FLAT_RTOL)]
    at_one = [p.index_bound for p in good if p.parameter == 1.0]
    return AlphaResult(
        alphas=tuple(float(a) for a in alphas),
        index_bounds=tuple(p.index_bound for p in points), best_alpha=best.parameter,
        gamma1_bound=best.gamma1_bound, gamma2_bound=best.gamma2_bound, gamma1=best.gamma1,
        gamma2=best.gamma2, index_bound=best.index_bound, index_achieved=best.index_achieved,
        index_at_one=at_one[0] if at_one else None, band=(min(flat), max(flat)))


def with_alpha(e: Evaluation, alphas: Sequence[float], processes: int = 2) -> Evaluation:
    """``e`` with the alpha search on ``alphas`` added (its four ``scaled.*`` quantities;
    None for them if the reading's fixed-weight designs or every alpha design failed).

    Examples
    --------
    >>> e = evaluate([Reading(W_u_gain=0.01)])[0]                  # doctest: +SKIP
    >>> with_alpha(e, (0.7, 1.0)).alpha.best_alpha                  # doctest: +SKIP
    0.7
    """
    complete = all(v is not None for k, v in e.bound.items() if k in QUANTITIES)
    alpha = alpha_search(e.reading, alphas, processes) if complete and not e.errors else None
    bound, achieved = dict(e.bound), dict(e.achieved)
    src = {} if alpha is None else alpha.bound()
    src_a = {} if alpha is None else alpha.achieved()
    for q in SCALED:
        bound[q], achieved[q] = src.get(q), src_a.get(q)
    return Evaluation(e.reading, bound, achieved, dict(e.errors), alpha)


def evaluate(readings: Sequence[Reading], processes: int = 2,
             alphas: Sequence[float] | None = None) -> list[Evaluation]:
    """The five fixed-weight quantities of each reading (and an alpha search if ``alphas``).

    The designs of all readings run on ``processes`` processes
    (:func:`paperlib.readings.search` with :data:`FIT_OPTIONS`, which applies each reading's
    D_k and channel convention); with ``alphas``, then their alpha searches
    (:func:`add_alpha`: the readings in parallel, each search in one worker).
    """
    rows = search(list(readings), processes=processes, options=FIT_OPTIONS)
    out = [Evaluation(r, dict(row["bound"]), dict(row["achieved"]), dict(row["errors"]))
           for r, row in zip(readings, rows)]
    return out if alphas is None else add_alpha(out, alphas, processes)


def rank_scales(influence: Mapping[str, float]) -> list[str]:
    """Scale names by decreasing influence (ties: the order of :data:`SCALES`).

    Examples
    --------
    >>> rank_scales({"m": 0.01, "W_s_gain": 0.3, "sigma_n": 0.3})
    ['sigma_n', 'W_s_gain', 'm']
    """
    return sorted(influence, key=lambda k: (-influence[k], SCALES.index(k)))


def _proposals(current: Reading, name: str, step: float) -> list[Reading]:
    """The two neighbours of ``current`` along one scale (inside :data:`BOUNDS`, distinct)."""
    v = getattr(current, name)
    if name in LOG_SCALES:
        vals = [v * step, v / step]
    else:
        vals = [v + step, v - step]
    out = []
    for x in vals:
        r = with_scales(current, {name: x})
        if getattr(r, name) != v and r not in out:
            out.append(r)
    return out


def _evaluate_known(readings: Sequence[Reading], known: dict, processes: int,
                    alphas: Sequence[float] | None) -> tuple[list[Evaluation], list[Evaluation]]:
    """Evaluations of ``readings`` (in order), reusing those in ``known`` (the caller's record
    of one calibration, keyed by reading and alpha grid) and adding the new ones to it.

    Returns (all, new): the evaluations of ``readings`` and those made by this call.
    """
    key = None if alphas is None else tuple(alphas)
    if key is None:   # an evaluation with an alpha search holds the fixed-weight one
        for (r, k), e in list(known.items()):
            if k is not None and (r, None) not in known:
                known[(r, None)] = fixed_part(e)
    todo = list(dict.fromkeys(r for r in readings if (r, key) not in known))
    made = [known[(r, None)] for r in todo if key is not None and (r, None) in known]
    todo = [r for r in todo if key is None or (r, None) not in known]
    # readings whose fixed-weight designs are made get their alpha search only
    new = (evaluate(todo, processes=processes, alphas=alphas) if todo else []) + \
        (add_alpha(made, alphas, processes) if made else [])
    known.update({(e.reading, key): e for e in new})
    return [known[(r, key)] for r in readings], new


def add_alpha(evaluations: Sequence[Evaluation], alphas: Sequence[float],
              processes: int = 2) -> list[Evaluation]:
    """:func:`with_alpha` of each evaluation, one per worker (the alpha designs of a batch in
    parallel; :func:`paperlib.readings.map_jobs`), in order. An alpha search per evaluation on
    the pool instead left a batch's alpha < 1 designs one after another.

    Examples
    --------
    >>> add_alpha(evaluate([Reading(W_u_gain=0.01)]), (0.7, 1.0))[0].alpha.band  # doctest: +SKIP
    (0.7, 0.7)
    """
    jobs = [(e, tuple(float(a) for a in alphas)) for e in evaluations]
    return map_jobs(_with_alpha_job, jobs, processes)


def _with_alpha_job(job: tuple[Evaluation, tuple[float, ...]]) -> Evaluation:
    e, alphas = job
    return with_alpha(e, alphas, processes=1)


def fixed_part(e: Evaluation) -> Evaluation:
    """``e`` without its alpha search: the five fixed-weight quantities only.

    Examples
    --------
    >>> e = Evaluation(Reading(), {"mixed.index": 0.03, "scaled.index": 0.02}, {})
    >>> sorted(fixed_part(e).bound)
    ['mixed.index']
    """
    bound, achieved = ({k: v for k, v in d.items() if k not in SCALED}
                       for d in (e.bound, e.achieved))
    return Evaluation(e.reading, bound, achieved, dict(e.errors), None)


def refine(start: Evaluation, scales: Sequence[str] = SCALES, rounds: int = 1,
           processes: int = 2, alphas: Sequence[float] | None = None,
           known: dict | None = None) -> Refinement:
    """Coordinate search on the worst deviation from ``start`` (see the module docstring).

    Parameters
    ----------
    start : Evaluation
        Starting point (its reading is the centre of the first round).
    scales : sequence of str
        Scales to move (subset of :data:`SCALES`), in the order they are tried.
    rounds : int
        Number of rounds (>= 1); a round tries every scale once up and once down.
    processes : int
        Processes of each batch (a batch is the two proposals of one scale).
    alphas : sequence of float, optional
        With an alpha grid the nine quantities are the objective (``start`` must then carry
        an alpha search): a candidate gets its alpha search unless its five fixed-weight
        quantities alone already reach the best point's worst deviation (then it cannot
        improve on it, as the worst over nine is at least the worst over five). Every
        candidate has its five fixed-weight quantities (they rank the scales, see
        :attr:`Step.change`).
    known : dict, optional
        Evaluations already made in this calibration (see :func:`calibrate`); a proposal
        found there is reused, not designed again. Updated with the new ones.

    Returns
    -------
    Refinement
        The best evaluation, the new evaluations in order, and every batch.

    Raises
    ------
    ValueError
        Bad ``scales`` or ``rounds``.

    Examples
    --------
    >>> res = refine(evaluate([Reading(W_u_gain=0.01)])[0], ("W_u_gain",))  # doctest: +SKIP
    >>> sorted(res.influence)                                               # doctest: +SKIP
    ['W_u_gain']
    """
    bad = sorted(set(scales) - set(SCALES))
    if bad or not scales:
        raise ValueError(f"scales = {tuple(scales)!r}: expected a non-empty subset of {SCALES}")
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 1:
        raise ValueError(f"rounds = {rounds!r} is out of range: allowed an integer >= 1")
    known = {} if known is None else known
    key = None if alphas is None else tuple(alphas)
    known.setdefault((start.reading, key), start)
    best, history, steps = start, [], []
    step_size = {k: (STEP_FACTOR if k in LOG_SCALES else STEP_M) for k in scales}
    for rnd in range(rounds):
        improved = False
        for name in scales:
            cands = _proposals(best.reading, name, step_size[name])
            evals, new = _evaluate_known(cands, known, processes, None)
            if alphas is not None:
                # the nine-quantity worst is at least the five-quantity one: a proposal whose
                # five already reach the best's nine cannot win, and skips its alpha search
                hopeful = [e.reading for e in evals if e.worst < best.worst]
                full, new9 = _evaluate_known(hopeful, known, processes, alphas)
                by = {e.reading: e for e in full}
                evals = [by.get(e.reading, e) for e in evals]
                new = [e for e in new if e.reading not in by] + new9
            history.extend(new)
            steps.append(Step(rnd, name, best, evals))
            top = min(evals, key=lambda e: e.worst, default=None)
            if top is not None and top.worst < best.worst:
                best, improved = top, True
        if not improved:
            step_size = {k: (math.sqrt(s) if k in LOG_SCALES else s / 2)
                         for k, s in step_size.items()}
    return Refinement(best, history, steps)


def map_values(centre: Reading, scale: str) -> tuple[float, ...]:
    """Grid values of one map axis: the centre's value and one first step of the search to
    each side (a factor :data:`STEP_FACTOR`, m: :data:`STEP_M`), inside :data:`BOUNDS`,
    ascending and distinct (with :func:`with_scales`'s rounding).

    Raises
    ------
    ValueError
        If ``scale`` is not a fitted scale (:data:`SCALES`).

    Examples
    --------
    >>> map_values(Reading(W_u_gain=0.01), "W_u_gain")
    (0.006667, 0.01, 0.015)
    >>> map_values(Reading(m=0.5), "m")
    (0.375, 0.5)
    """
    if scale not in SCALES:
        raise ValueError(f"scale = {scale!r}: expected one of {SCALES}")
    vals = {getattr(r, scale) for r in [centre] + _proposals(centre, scale, STEP_FACTOR
                                                            if scale in LOG_SCALES else STEP_M)}
    return tuple(sorted(vals))


def deviation_map(structure: str, centre: Reading, scales: Sequence[str], known: dict,
                  processes: int = 2) -> DeviationMap:
    """The worst-deviation map over two scales around ``centre`` (:func:`map_values` per
    axis), reusing the evaluations in ``known`` (five fixed-weight quantities).

    Raises
    ------
    ValueError
        Unless ``scales`` are two distinct names of :data:`SCALES`.
    """
    scales = tuple(scales)
    if len(scales) != 2 or len(set(scales)) != 2 or not set(scales) <= set(SCALES):
        raise ValueError(f"scales = {scales!r}: expected two distinct names of {SCALES}")
    values = {k: map_values(centre, k) for k in scales}
    points = [with_scales(centre, dict(zip(scales, combo)))
              for combo in itertools.product(*(values[k] for k in scales))]
    evals, _ = _evaluate_known(points, known, processes, None)
    return DeviationMap(structure, scales, values, centre, evals)


def calibrate(structures: Mapping[str, Reading] | None = None,
              grid: Mapping[str, Sequence[float]] | None = None,
              refine_all: bool = True, rounds: int = 1, processes: int = 2,
              fit_alpha: bool = True, fit_alphas: Sequence[float] = ALPHA_FIT_GRID,
              alphas: Sequence[float] = ALPHA_GRID,
              draw_map: bool = True) -> Calibration:
    """Fit the scales for every structure and return the best fit with its alpha search.

    Parameters
    ----------
    structures : mapping name -> Reading, optional
        Discrete structural choices (default :data:`STRUCTURES`); their scale fields are
        overwritten by the grid and the search.
    grid : mapping scale -> values, optional
        Coarse grid (default :data:`COARSE_GRID`), a Cartesian product over its scales (the
        other scales keep the structure's value).
    refine_all : bool
        Refine the best grid point of every structure (True) or of the best structure only
        (False: the refinement's cost is per structure).
    rounds : int
        Rounds of :func:`refine`.
    processes : int
        Processes of every batch (>= 1).
    fit_alpha : bool
        Put the alpha search on ``fit_alphas`` into the refinement's objective (all nine
        quantities; False: the five fixed-weight ones, the alpha search at the fit only).
    fit_alphas : sequence of float
        alpha grid of the objective's alpha search (default :data:`ALPHA_FIT_GRID`; the wide
        run: :data:`WIDE_ALPHA_FIT_GRID`); it must include 1 (the index reduction).
    alphas : sequence of float
        Grid of the final alpha search at the fitted reading.
    draw_map : bool
        Evaluate the best structure's :class:`DeviationMap` over its two most influential
        scales (:meth:`Calibration.scale_ranking`), centred on the fit.

    Returns
    -------
    Calibration

    Raises
    ------
    ValueError
        Bad grid scales, rounds or processes (before any design).

    Examples
    --------
    >>> cal = calibrate(grid={"W_u_gain": (0.01,), "sigma_n": (1.0,)})   # doctest: +SKIP
    >>> sorted(cal.fit.bound) == sorted(QUANTITIES + SCALED)              # doctest: +SKIP
    True
    >>> cal.map.scales == tuple(cal.scale_ranking()[:2])                  # doctest: +SKIP
    True
    """
    t0 = time.perf_counter()
    structures = dict(STRUCTURES if structures is None else structures)
    grid = dict(COARSE_GRID if grid is None else grid)
    bad = sorted(set(grid) - set(SCALES))
    if bad or not grid or any(not list(v) for v in grid.values()):
        raise ValueError(f"grid = {grid!r}: expected non-empty value lists of scales in {SCALES}")
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise ValueError(f"processes = {processes!r} is out of range: allowed an integer >= 1")
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 1:
        raise ValueError(f"rounds = {rounds!r} is out of range: allowed an integer >= 1")
    _check_alpha_grid("fit_alphas", fit_alphas)
    _check_alpha_grid("alphas", alphas)
    keys = list(grid)
    points = {name: [with_scales(base, dict(zip(keys, combo)))
                     for combo in itertools.product(*(grid[k] for k in keys))]
              for name, base in structures.items()}
    known: dict = {}   # this calibration's evaluations: no reading is designed twice
    flat, _ = _evaluate_known([r for rs in points.values() for r in rs], known, processes, None)
    grid_evals, k = {}, 0
    for name, rs in points.items():
        grid_evals[name] = flat[k:k + len(rs)]
        k += len(rs)
    best = {name: min(es, key=lambda e: e.worst) for name, es in grid_evals.items()}
    order = sorted(best, key=lambda n: best[n].worst)
    todo = order if refine_all else order[:1]
    fit_grid = tuple(float(a) for a in fit_alphas) if fit_alpha else None
    refinements: dict[str, Refinement] = {}
    for name in todo:
        start = best[name]
        if fit_grid is not None:   # the start's fixed-weight designs are made: add its alpha search
            start = known.setdefault((start.reading, tuple(fit_grid)),
                                     with_alpha(start, fit_grid, processes))
        res = refine(start, SCALES, rounds, processes, fit_grid, known)
        # the start's alpha search is part of the refinement's cost (the wide run)
        hist = ([start] if fit_grid is not None else []) + res.history
        refinements[name] = Refinement(res.best, hist, res.steps)
        best[name] = res.best
    winner = min(todo, key=lambda n: best[n].worst)
    fit = with_alpha(fixed_part(best[winner]), alphas, processes)
    ranking = rank_scales(refinements[winner].influence)
    dmap = (deviation_map(winner, fit.reading, ranking[:2], known, processes)
            if draw_map and len(ranking) >= 2 else None)
    return Calibration(structures=structures, grid=grid_evals, best=best,
                       refinements=refinements, best_structure=winner, fit=fit, map=dmap,
                       wall_time=time.perf_counter() - t0)


def _check_alpha_grid(name: str, alphas: Sequence[float]) -> None:
    """An alpha grid: finite values > 0, among them 1 (the index reduction's reference)."""
    vals = list(alphas)
    if not vals or 1.0 not in vals or any(not (math.isfinite(a) and a > 0) for a in vals):
        raise ValueError(f"{name} = {tuple(vals)!r} is out of range: allowed finite alphas > 0 "
                         "including 1.0")


def describe_scales(reading: Reading) -> str:
    """``W_u = 0.01, sigma_n = 0.3, ...`` text of a reading's scales and its structure label."""
    parts = [f"{k} = {getattr(reading, k):g}" for k in SCALES]
    structure = label(dataclasses.replace(reading, **{k: getattr(Reading(), k) for k in SCALES}))
    return ", ".join(parts) + f" ({structure})"


def paper_values(names: Sequence[str] = QUANTITIES + SCALED) -> dict[str, float]:
    """The paper's printed value of each quantity."""
    return {n: reference.get(n).value for n in names}



# ----------------------------------------------------------------------------- claims
def number_verdict(name: str, default: float | None, calibrated: float | None) -> str:
    """Classification of one section-6 number (:data:`paperlib.results.VERDICTS`).

    "reproduced" if the default reading's value agrees with the paper within its printed
    digits (:meth:`paperlib.reference.Reference.agrees`); else "reproduced under the
    calibrated reading" if the calibrated value does; else "not reproduced".

    Examples
    --------
    >>> number_verdict("mixed.gamma1", 0.15, 0.2412)
    'reproduced under the calibrated reading'
    """
    ref = reference.get(name)
    if default is not None and ref.agrees(default):
        return VERDICTS[0]
    if calibrated is not None and ref.agrees(calibrated):
        return VERDICTS[1]
    return VERDICTS[2]


def alpha_verdict(default_band: tuple[float, float] | None,
                  calibrated_band: tuple[float, float] | None) -> str:
    """Classification of "alpha = 0.7" (:data:`paperlib.results.VERDICTS`) by flat bands.

    The index is flat near its best alpha, so the paper's alpha is reproduced when it lies
    in the band of grid alphas whose index bound is within :data:`FLAT_RTOL` of the best
    (as :attr:`AlphaResult.alpha_deviation` counts it): "reproduced" for the default
    reading's band, "reproduced under the calibrated reading" for the fit's, else "not
    reproduced". A band is (smallest, largest) grid alpha, or None if not computed.

    Examples
    --------
    >>> alpha_verdict((0.7, 0.9), (0.8, 0.8))
    'reproduced'
    >>> alpha_verdict((0.8, 0.9), (0.6, 0.7)), alpha_verdict((0.8, 0.9), None)
    ('reproduced under the calibrated reading', 'not reproduced')
    """
    for band, verdict in ((default_band, VERDICTS[0]), (calibrated_band, VERDICTS[1])):
        if band is not None and band[0] <= PAPER_ALPHA <= band[1]:
            return verdict
    return VERDICTS[2]


def paper_reduction_range() -> tuple[float, float]:
    """Interval of the index reduction 1 - 7.37e-2 / 7.76e-2 that the printed digits allow."""
    a, b = reference.get("mixed.index"), reference.get("scaled.index")
    lo = 1.0 - b.value * (1 + b.rtol) / (a.value * (1 - a.rtol))
    hi = 1.0 - b.value * (1 - b.rtol) / (a.value * (1 + a.rtol))
    return lo, hi


def reduction_verdict(default: float | None, calibrated: float | None,
                      err: float = 0.0) -> str:
    """Classification of "the index is reduced from 7.76e-2 to 7.37e-2" by its reduction.

    A reduction agrees with the paper's when ``[value - err, value + err]`` (``err``: the
    uncertainty of our reduction, a difference of two index bounds) meets the interval the
    paper's printed digits allow (:func:`paper_reduction_range`).

    Examples
    --------
    >>> reduction_verdict(0.01, 0.05)
    'reproduced under the calibrated reading'
    >>> reduction_verdict(0.01, 0.06, err=0.005)
    'not reproduced'
    """
    lo, hi = paper_reduction_range()
    if default is not None and default - err <= hi and default + err >= lo:
        return VERDICTS[0]
    if calibrated is not None and calibrated - err <= hi and calibrated + err >= lo:
        return VERDICTS[1]
    return VERDICTS[2]
