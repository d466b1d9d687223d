"""Input validation: one place for the checks of arguments and of notebook parameters.

Every check raises before any work is done, with a message that names the argument and the
allowed range. :func:`check_parameters` is called by each notebook in the cell after its
``parameters`` cell: it rejects a parameter the notebook does not know (a misspelt papermill
``-p lyapunov_scal 2`` would otherwise run with the defaults and exit 0) and any value out of
its range, before anything is computed or written.

Examples
--------
>>> check_positive("zeta", 0.005)
>>> check_parameters("04_pareto_sweep", {"n_points": 21, "alpha1_design": 0.6, "processes": 2})
>>> check_parameters("04_pareto_sweep", {"n_points": 21, "alpha1_design": 0.63, "processes": 2})
Traceback (most recent call last):
...
ValueError: alpha1_design = 0.63 is out of range: allowed one of the sweep's grid values ...
"""
from __future__ import annotations

import math
import types
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = ["MAX_PROCESSES", "check_positive", "check_int", "check_real", "check_columns",
           "check_parameters",
           "NOTEBOOK_PARAMETERS"]


def _is_real(value: Any) -> bool:
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def check_positive(name: str, value: Any, allow_zero: bool = False,
                   upper: float | None = None) -> None:
    """Raise ValueError unless ``value`` is a finite real > 0 (>= 0), and <= ``upper``.

    Examples
    --------
    >>> check_positive("t_final", -1.0)
    Traceback (most recent call last):
    ...
    ValueError: t_final = -1.0 is out of range: allowed finite > 0
    """
    ok = _is_real(value) and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    ok = ok and (upper is None or value <= upper)
    if not ok:
        low = ">= 0" if allow_zero else "> 0"
        rng = f"finite {low}" + ("" if upper is None else f" and <= {upper}")
        raise ValueError(f"{name} = {value!r} is out of range: allowed {rng}")


#: Most worker processes a notebook parameter or a reading search may ask for.
MAX_PROCESSES = 64


def check_int(name: str, value: Any, low: int, high: int) -> None:
    """Raise ValueError unless ``value`` is an integer in [low, high].

    Examples
    --------
    >>> check_int("n_modes", 2, 1, 40)
    """
    if (isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer))
            or not low <= value <= high):
        raise ValueError(f"{name} = {value!r} is out of range: allowed integer in [{low}, {high}]")


def check_columns(name: str, cols: Any, nw: int) -> tuple[int, ...] | None:
    """Input columns of one channel (``w_inf`` / ``w2``): None, or distinct ints in [0, nw).

    Returns the columns as a tuple of int (None stays None: all of w).

    Raises
    ------
    ValueError
        Naming the argument and the allowed range.

    Examples
    --------
    >>> check_columns("w2", [1], 2)
    (1,)
    >>> check_columns("w2", [2], 2)
    Traceback (most recent call last):
    ...
    ValueError: w2 = [2] is out of range: allowed a non-empty sequence of distinct integers in [0, 2) (columns of w)
    """
    if cols is None:
        return None
    if isinstance(cols, (str, bytes)) or not hasattr(cols, "__iter__"):
        raise ValueError(f"{name} = {cols!r}: expected a sequence of column indices of w")
    out = tuple(cols)
    if (not out or len(set(out)) != len(out) or any(
            isinstance(c, (bool, np.bool_)) or not isinstance(c, (int, np.integer))
            or not 0 <= c < nw for c in out)):
        raise ValueError(f"{name} = {cols!r} is out of range: allowed a non-empty sequence "
                         f"of distinct integers in [0, {nw}) (columns of w)")
    return tuple(int(c) for c in out)


def check_real(name: str, value: Any, low: float, high: float) -> None:
    """Raise ValueError unless ``value`` is a finite real in [low, high].

    Examples
    --------
    >>> check_real("m_example", 0.25, 0.0, 0.5)
    """
    if not (_is_real(value) and math.isfinite(value) and low <= value <= high):
        raise ValueError(f"{name} = {value!r} is out of range: allowed finite real in "
                         f"[{low:g}, {high:g}]")


# -- notebook parameters -------------------------------------------------------------------
Check = Callable[[str, Any], None]


def _real(low: float, high: float) -> Check:
    return lambda name, value: check_real(name, value, low, high)


def _int(low: int, high: int) -> Check:
    return lambda name, value: check_int(name, value, low, high)


def _bool(name: str, value: Any) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"{name} = {value!r} is out of range: allowed True or False")


def _reals(low: float, high: float, allow_empty: bool = False) -> Check:
    def check(name: str, value: Any) -> None:
        if not isinstance(value, (list, tuple)) or not (value or allow_empty):
            what = "a list" if allow_empty else "a non-empty list"
            raise ValueError(f"{name} = {value!r} is out of range: allowed {what} of "
                             f"reals in [{low:g}, {high:g}]")
        for i, v in enumerate(value):
            check_real(f"{name}[{i}]", v, low, high)
    return check


def _ints(low: int, high: int) -> Check:
    def check(name: str, value: Any) -> None:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{name} = {value!r} is out of range: allowed a list of integers "
                             f"in [{low}, {high}]")
        for i, v in enumerate(value):
            check_int(f"{name}[{i}]", v, low, high)
    return check


def _weights(name: str, value: Any) -> None:
    ok = isinstance(value, (list, tuple)) and len(value) == 2
    ok = ok and all(_is_real(v) and math.isfinite(v) and v >= 0 for v in value)
    if not ok or not math.isclose(sum(value), 1.0, abs_tol=1e-12):
        raise ValueError(f"{name} = {value!r} is out of range: allowed (alpha1, alpha2) with "
                         "alpha1, alpha2 >= 0 and alpha1 + alpha2 = 1 (eq. 34)")


_PROCESSES = _int(1, MAX_PROCESSES)
_PAYLOAD = _real(0.0, 5.0)          # kg (Table 1: 0 .. 0.5; wider for studies)
_ZETA = _real(0.0, 0.5)
_OMEGA = _real(1e-6, 1e8)           # rad/s

#: Parameter checks of every notebook, by notebook stem (ranges are what the code supports).
NOTEBOOK_PARAMETERS: dict[str, dict[str, Check]] = {
    "01_modelling": {"n_modes": _int(1, 40), "n_modes_reference": _int(1, 40),
                     "m_values": _reals(0.0, 5.0), "m_example": _PAYLOAD, "zeta": _ZETA,
                     "n_elements": _int(4, 2000), "n_sweep": _int(2, 10_000)},
    "02_weights": {"n_modes_design": _int(1, 40), "n_modes_true": _int(1, 40),
                   "n_modes_true_check": _int(1, 40), "payloads": _reals(0.0, 5.0),
                   "m_nominal": _PAYLOAD, "zeta": _ZETA, "w_min": _OMEGA, "w_max": _OMEGA,
                   "n_grid": _int(10, 1_000_000), "n_plot": _int(10, 1_000_000)},
    "03_single_objective": {"w_min": _OMEGA, "w_max": _OMEGA, "n_grid": _int(10, 1_000_000),
                            "verify_rtol": _real(0.0, 1.0)},
    "04_pareto_sweep": {"n_points": _int(2, 1001), "alpha1_design": _real(0.0, 1.0),
                        "processes": _PROCESSES},
    "05_alpha_search": {"weights": _weights, "alpha_min_index": _int(1, 10_000),
                        "alpha_max_index": _int(1, 10_000), "refine_halfwidth": _real(1e-3, 10.0),
                        "refine_tol": _real(1e-6, 1.0), "processes": _PROCESSES,
                        "progress": _bool},
    "06_time_simulation": {"lyapunov_scale": _real(1e-3, 1e3), "weights": _weights,
                           "t_final": _real(1e-3, 1e4), "n_time": _int(2, 10_000_000),
                           "n_modes_truth": _int(2, 40), "overlay_masses": _reals(0.0, 0.5),
                           "masses": _reals(0.0, 5.0), "settling_bands": _reals(1e-6, 0.5),
                           "settling_dt": _real(1e-5, 0.1), "dipole_w_max": _real(1e-6, 10.0),
                           # down to 1e-5 the final design is measured to work (below 3e-4
                           # the PBH check used to call the stable W_s mode undetectable)
                           "ws_pole_variant": _real(1e-5, 1.0), "t_tail": _real(20.0, 1e5)},
    "07_reproduction": {"wide_search": _bool, "processes": _PROCESSES, "m_erratum": _PAYLOAD,
                        "calibration_wide": _bool},
    "08_true_tradeoff": {"n_points": _int(2, 1001), "youla_alpha1": _reals(0.0, 1.0),
                         "n_basis": _int(0, 200), "curve_basis": _int(0, 200), "pole_low": _OMEGA, "pole_high": _OMEGA,
                         "samples_per_decade": _int(2, 1000), "grid_exponent": _int(10, 22),
                         "dual_iterations": _int(0, 100_000), "scaled_alpha": _real(1e-3, 1e3),
                         "certified_grid_exponent": _int(10, 18), "certified_iterations": _int(0, 10_000),
                         "convergence_sizes": _ints(0, 200),
                         "constrained_levels": _reals(1e-12, 1e12, allow_empty=True), "processes": _PROCESSES},
    "09_engineering": {"lyapunov_scale": _real(1e-3, 1e3), "weights": _weights,
                       "reduction_rtol": _real(1e-6, 0.5), "payloads": _reals(0.0, 0.5),
                       "n_modes_truth": _int(2, 40), "n_envelope": _int(2, 1001),
                       "cover_order": _int(1, 8), "cover_margin": _real(1.0, 10.0),
                       "dt": _real(1e-5, 0.01), "delay_samples": _int(0, 100),
                       "t_final": _real(0.1, 1e4), "wu_zero": _OMEGA, "wu_pole": _OMEGA},
}


def _order(first: str, second: str) -> Callable[[Mapping[str, Any]], None]:
    def check(p: Mapping[str, Any]) -> None:
        if not p[first] < p[second]:
            raise ValueError(f"{first} = {p[first]!r} is out of range: allowed below "
                             f"{second} = {p[second]!r}")
    return check


def _on_alpha1_grid(p: Mapping[str, Any]) -> None:
    grid = np.round(np.linspace(0.0, 1.0, p["n_points"]), 12)
    if not np.any(np.isclose(grid, p["alpha1_design"])):
        raise ValueError(f"alpha1_design = {p['alpha1_design']!r} is out of range: allowed one "
                         f"of the sweep's grid values (n_points = {p['n_points']}: "
                         f"{grid[0]:g}, {grid[1]:g}, ..., {grid[-1]:g})")


def _needs_design_payload(p: Mapping[str, Any]) -> None:
    """Notebook 06 builds its dipole pre-filter from the design payload's loop (0.25 kg)."""
    if not any(abs(m - 0.25) < 1e-12 for m in p["overlay_masses"]):
        raise ValueError(f"overlay_masses = {p['overlay_masses']!r} is out of range: allowed "
                         "a list that contains the design payload 0.25")


#: Checks that relate two parameters of a notebook (run after the single checks).
NOTEBOOK_RELATIONS: dict[str, tuple[Callable[[Mapping[str, Any]], None], ...]] = {
    "01_modelling": (_order("n_modes", "n_modes_reference"),),
    "02_weights": (_order("w_min", "w_max"), _order("n_modes_design", "n_modes_true"),
                   _order("n_modes_true_check", "n_modes_true")),
    "03_single_objective": (_order("w_min", "w_max"),),
    "04_pareto_sweep": (_on_alpha1_grid,),
    "05_alpha_search": (_order("alpha_min_index", "alpha_max_index"),),
    "06_time_simulation": (_order("t_final", "t_tail"), _needs_design_payload),
    "08_true_tradeoff": (_order("pole_low", "pole_high"),),
    "09_engineering": (_order("wu_zero", "wu_pole"), _order("dt", "t_final")),
}

#: Names IPython puts into a kernel's namespace (never parameters).
_KERNEL_NAMES = frozenset({"In", "Out", "get_ipython", "exit", "quit", "open"})


def _user_names(namespace: Mapping[str, Any]) -> list[str]:
    skip = (types.ModuleType, types.FunctionType, types.BuiltinFunctionType, type)
    return sorted(k for k, v in namespace.items()
                  if not k.startswith("_") and k not in _KERNEL_NAMES and not isinstance(v, skip))


def check_parameters(notebook: str, namespace: Mapping[str, Any]) -> None:
    """Check a notebook's parameters (its ``globals()`` after the parameters cell).

    Parameters
    ----------
    notebook : str
        Notebook stem, a key of :data:`NOTEBOOK_PARAMETERS`.
    namespace : mapping
        The kernel's namespace; names starting with ``_``, modules, functions and classes
        are not parameters.

    Raises
    ------
    KeyError
        If the notebook has no parameter specification.
    ValueError
        If a name is not a parameter of the notebook (misspelt papermill ``-p``), a
        parameter is missing, or a value is out of its range; the message names it.

    Examples
    --------
    >>> check_parameters("07_reproduction", {"wide_search": False, "processes": 2,
    ...                                       "m_erratum": 0.25, "proceses": 2})
    Traceback (most recent call last):
    ...
    ValueError: unknown parameter(s) ['proceses'] for notebook 07_reproduction; allowed: ['calibration_wide', 'm_erratum', 'processes', 'wide_search']
    """
    if notebook not in NOTEBOOK_PARAMETERS:
        raise KeyError(f"no parameter specification for notebook {notebook!r}; known: "
                       f"{sorted(NOTEBOOK_PARAMETERS)}")
    spec = NOTEBOOK_PARAMETERS[notebook]
    names = _user_names(namespace)
    unknown = [n for n in names if n not in spec]
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown} for notebook {notebook}; allowed: "
                         f"{sorted(spec)}")
    missing = [n for n in spec if n not in namespace]
    if missing:
        raise ValueError(f"missing parameter(s) {missing} for notebook {notebook}")
    for name, check in spec.items():
        check(name, namespace[name])
    for relation in NOTEBOOK_RELATIONS.get(notebook, ()):
        relation(namespace)
