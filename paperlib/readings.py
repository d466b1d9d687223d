"""Which reading of the paper reproduces its section-6 numbers? (notebook 07)

A *reading* (:class:`paperlib.plant.Reading`) fixes everything the paper leaves open. This
module designs the section-6 controllers for a reading, scores the result against the paper's
numbers (:mod:`paperlib.reference`) and searches a documented grid of readings:

- :func:`evaluate_reading` -- H-inf alone (eq. 26), H2 alone (eq. 25) and mixed H2/H-inf with
  ``P_2 = P_inf`` (eq. 33-34, weights 0.6/0.4) for one reading; a failed design is recorded
  with its error string (no NaN, no number).
- :func:`score` -- worst relative deviation ``|ours - paper| / |paper|`` and per quantity.
- :func:`reading_grid` -- the Cartesian product of field values (:data:`DEFAULT_GRID`,
  :data:`WIDE_GRID`); :func:`one_at_a_time` -- single-field variations of a base reading.
- :func:`search` -- :func:`evaluate_reading` over many readings on 2 processes, input order kept.

The scaled-Lyapunov numbers (``scaled.*``, eq. 40-41) need a search over alpha per reading
(about 100 designs) and are not part of the reading search.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import multiprocessing
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from . import reference
from . import synthesis as syn
from .plant import Reading, generalized_plant
from .validate import MAX_PROCESSES, check_int

__all__ = ["DESIGNS", "QUANTITIES", "MIXED_WEIGHTS", "DEFAULT_GRID", "WIDE_GRID",
           "ONE_AT_A_TIME", "ONE_AT_A_TIME_WIDE", "score", "evaluate_reading", "reading_grid", "one_at_a_time",
           "search", "map_jobs", "label"]

#: Designs of :func:`evaluate_reading` and the quantities each yields.
DESIGNS: dict[str, tuple[str, ...]] = {
    "hinf_alone": ("hinf_alone.gamma1",),
    "h2_alone": ("h2_alone.gamma2",),
    "mixed": ("mixed.gamma1", "mixed.gamma2", "mixed.index"),
}
#: Every quantity :func:`evaluate_reading` can produce, in table order.
QUANTITIES: tuple[str, ...] = tuple(q for qs in DESIGNS.values() for q in qs)
#: Section 6: alpha_1 = 0.6, alpha_2 = 0.4.
MIXED_WEIGHTS: tuple[float, float] = (reference.get("mixed.alpha1").value,
                                      reference.get("mixed.alpha2").value)

#: Default search grid: 2 x 2 x 2 = 8 readings (with the 3 one-at-a-time readings of
#: notebook 07: 24 s on 2 processes, each reading 3 designs of 1-5 s). m takes the default
#: and the top of Table 1's payload range (m = 0 is a one-at-a-time variation); z_s_error
#: and inputs are the two ambiguities of Fig. 2 / eq. (19)-(22) that change the norms most.
#: char_eq is left to WIDE_GRID.
DEFAULT_GRID: dict[str, list] = {
    "m": [0.25, 0.5],
    "z_s_error": ["measured", "true"],
    "inputs": [("w_in", "n"), ("w_in",)],
}
#: Wider grid (36 readings; 99 s on 2 processes with the 3 one-at-a-time readings):
#: adds d_out to the inputs and the printed characteristic equation.
WIDE_GRID: dict[str, list] = {
    "m": [0.0, 0.25, 0.5],
    "z_s_error": ["measured", "true"],
    "inputs": [("w_in", "n"), ("w_in",), ("w_in", "n", "d_out")],
    "char_eq": ["corrected", "printed"],
}
#: One-at-a-time variations from the default reading (sensitivity of each number).
ONE_AT_A_TIME: dict[str, list] = {
    "m": [0.0, 0.5],
    "char_eq": ["printed"],
    "inputs": [("w_in",), ("w_in", "n", "d_out")],
    "z_s_error": ["true"],
}
#: Further one-at-a-time variations, run with the wide search.
ONE_AT_A_TIME_WIDE: dict[str, list] = {
    **ONE_AT_A_TIME,
    "zeta": [0.002, 0.02],
    "n_modes": [3],
}


def label(reading: Reading, base: Reading | None = None) -> str:
    """Short text of the fields in which ``reading`` differs from ``base`` (default Reading())."""
    base = Reading() if base is None else base
    parts = []
    for f in dataclasses.fields(Reading):
        v = getattr(reading, f.name)
        if v != getattr(base, f.name):
            parts.append(f"{f.name}={'+'.join(v) if isinstance(v, tuple) else v}")
    return ", ".join(parts) if parts else "default"


def score(values: Mapping[str, float | None]) -> tuple[float | None, dict[str, float | None]]:
    """Worst and per-quantity relative deviation of ``values`` from the paper.

    Parameters
    ----------
    values : mapping name -> ours
        Registry names (:mod:`paperlib.reference`); a value None (design failed) gets
        deviation None and does not enter the worst.

    Returns
    -------
    (worst, deviations)
        ``deviations[name] = |ours - paper| / |paper|``; ``worst`` their maximum (None if no
        value was given).

    Raises
    ------
    KeyError
        For a name the registry does not know.
    """
    devs: dict[str, float | None] = {}
    for name, ours in values.items():
        ref = reference.get(name)
        devs[name] = None if ours is None else abs(float(ours) - ref.value) / abs(ref.value)
    present = [d for d in devs.values() if d is not None]
    return (max(present) if present else None), devs


def _opts_dict(options: syn.SynthesisOptions | Mapping[str, Any] | None) -> dict[str, Any]:
    if options is None:
        return {}
    if isinstance(options, syn.SynthesisOptions):
        return dataclasses.asdict(options)
    return dict(options)


def evaluate_reading(reading: Reading, options: syn.SynthesisOptions | Mapping | None = None,
                     which: Sequence[str] = ("hinf_alone", "h2_alone", "mixed"),
                     synthesizer: syn.Synthesizer | None = None) -> dict[str, Any]:
    """Design the section-6 controllers for ``reading`` and compare with the paper.

    Parameters
    ----------
    reading : Reading
    options : SynthesisOptions, mapping or None
        Synthesis options (e.g. :func:`paperlib.synthesis.lmilab_options`); None: engine
        defaults.
    which : sequence of str
        Subset of :data:`DESIGNS`.
    synthesizer : paperlib.synthesis.Synthesizer, optional
        Re-uses compiled problems over a series of readings (a fresh one by default).

    Returns
    -------
    dict
        ``reading`` (``Reading.describe()``), ``label``, ``bound`` and ``achieved`` (name ->
        float or None), ``ours`` (bounds or achieved values according to
        ``reading.gammas_are``), ``errors`` (design -> error string, only failed designs),
        ``worst`` and ``deviations`` (:func:`score` of ``ours``), ``complete`` (no failure).
        The mixed index is ``0.6 gamma1^2 + 0.4 gamma2^2`` of the bounds (or achieved values).
    """
    unknown = [w for w in which if w not in DESIGNS]
    if unknown:
        raise ValueError(f"which = {tuple(which)!r}: unknown designs {unknown}, "
                         f"expected a subset of {tuple(DESIGNS)}")
    opts = _opts_dict(options)
    owner = syn.Synthesizer() if synthesizer is None else synthesizer
    opts["synthesizer"] = owner
    gp = generalized_plant(reading)
    strict = gp.h2_strictly_proper
    w_inf, w2 = gp.channel_columns
    bound: dict[str, float | None] = {}
    achieved: dict[str, float | None] = {}
    errors: dict[str, str] = {}
    for design in which:
        # D_k = 0 where the reading says so (Reading.controller_feedthrough), and the
        # reading's decay-rate floor (both are the problem's, so they override ``options``)
        dk = dict(opts, strictly_proper=reading.dk_zero(has_h2=design != "hinf_alone"),
                  decay_rate=gp.decay_rate)
        try:
            if design == "hinf_alone":
                d = syn.hinfsyn_lmi(gp.channel_plant("P_hinf"), gp.nmeas, gp.ncon, **dk)
                bound["hinf_alone.gamma1"], achieved["hinf_alone.gamma1"] = d.gamma1_bound, d.gamma1
            elif design == "h2_alone":
                d = syn.h2syn_lmi(gp.channel_plant("P_h2"), gp.nmeas, gp.ncon,
                                  h2_strictly_proper=strict, **dk)
                bound["h2_alone.gamma2"], achieved["h2_alone.gamma2"] = d.gamma2_bound, d.gamma2
            else:
                d = syn.h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=MIXED_WEIGHTS,
                                      lyapunov_scale=1.0, h2_strictly_proper=strict,
                                      w_inf=w_inf, w2=w2, **dk)
                for src, dst in ((d.gamma1_bound, bound), (d.gamma1, achieved)):
                    dst["mixed.gamma1"] = src
                for src, dst in ((d.gamma2_bound, bound), (d.gamma2, achieved)):
                    dst["mixed.gamma2"] = src
                for dst in (bound, achieved):
                    g1, g2 = dst["mixed.gamma1"], dst["mixed.gamma2"]
                    dst["mixed.index"] = (None if g1 is None or g2 is None
                                          else syn.mixed_index(*MIXED_WEIGHTS, g1, g2))
        except syn.SynthesisError as exc:
            errors[design] = f"{type(exc).__name__}: {exc}"
            for q in DESIGNS[design]:
                bound[q] = achieved[q] = None
    for dst in (bound, achieved):  # an infinite achieved H2 norm is "no number", not inf
        for q, v in dst.items():
            if v is not None and not math.isfinite(v):
                dst[q] = None
    ours = bound if reading.gammas_are == "bounds" else achieved
    worst, devs = score(ours)
    return {"reading": reading.describe(), "label": label(reading), "bound": bound,
            "achieved": achieved, "ours": dict(ours), "errors": errors, "worst": worst,
            "deviations": devs, "complete": not errors}


def reading_grid(spec: Mapping[str, Iterable], base: Reading | None = None) -> list[Reading]:
    """Every combination of the field values in ``spec`` (Cartesian product), on ``base``.

    The order is that of :func:`itertools.product` over ``spec``'s keys in their given order
    (the last field varies fastest). Fields not in ``spec`` keep ``base``'s value (default
    Reading()). An unknown field raises ValueError; an invalid value Reading's ValueError.
    """
    base = Reading() if base is None else base
    names = {f.name for f in dataclasses.fields(Reading)}
    bad = [k for k in spec if k not in names]
    if bad:
        raise ValueError(f"unknown Reading fields {bad}; known: {sorted(names)}")
    keys = list(spec)
    values = [list(spec[k]) for k in keys]
    if any(not v for v in values):
        raise ValueError("every field of the grid needs at least one value")
    return [dataclasses.replace(base, **dict(zip(keys, combo)))
            for combo in itertools.product(*values)]


def one_at_a_time(variations: Mapping[str, Iterable],
                  base: Reading | None = None) -> list[tuple[str, Any, Reading]]:
    """``(field, value, reading)`` for each single-field change of ``base`` (default Reading())."""
    base = Reading() if base is None else base
    out = []
    for name, vals in variations.items():
        for v in vals:
            out.append((name, v, dataclasses.replace(base, **{name: v})))
    return out


def _evaluate_job(job: tuple[Reading, Any, tuple[str, ...]]) -> dict[str, Any]:
    # looked up at call time so that a monkeypatched evaluate_reading is used (fork inherits it)
    return evaluate_reading(*job)


def search(readings: Sequence[Reading], processes: int = 2, options: Any = None,
           which: Sequence[str] = ("hinf_alone", "h2_alone", "mixed")) -> list[dict[str, Any]]:
    """:func:`evaluate_reading` for each reading; rows in the order of ``readings``.

    ``processes > 1`` uses a ``fork`` multiprocessing pool (:func:`map_jobs`);
    ``processes == 1`` runs in this process.
    """
    jobs = [(r, options, tuple(which)) for r in readings]
    return map_jobs(_evaluate_job, jobs, processes)


def map_jobs(function: Callable[[Any], Any], jobs: Sequence[Any], processes: int) -> list[Any]:
    """``[function(j) for j in jobs]``, on a ``fork`` pool of ``processes`` if > 1.

    The one pool of the reading searches and the calibration: ``Pool.map`` keeps the order,
    chunks of one job balance designs of unequal cost; one job or one process runs here.

    Raises
    ------
    ValueError
        If ``processes`` is not an integer in [1, :data:`paperlib.validate.MAX_PROCESSES`].

    Examples
    --------
    >>> map_jobs(abs, [-1, 2], processes=1)
    [1, 2]
    """
    check_int("processes", processes, 1, MAX_PROCESSES)
    if processes == 1 or len(jobs) <= 1:
        return [function(j) for j in jobs]
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(min(processes, len(jobs))) as pool:
        return pool.map(function, jobs, chunksize=1)
