"""Frequency weights of Xie & Yao, section 6 (used in the generalized plant of Figs. 2-3).

Paper values (section 6, paragraph on the weighting selection):

========  ==================================================================  ==================
weight    transfer function                                                   constructor
========  ==================================================================  ==================
W_f       (-0.01 s + 1) / (0.01 s + 1), all-pass (first-order Pade delay)      :func:`W_f`
T_id      25 / (s^2 + 10 s + 25), ideal complementary sensitivity             :func:`T_id`
S_id      1 - T_id = s (s + 10) / (s^2 + 10 s + 25), ideal sensitivity        :func:`S_id`
W_r       W_f T_id, shaping filter w_in -> r                                  :func:`W_r`
W_u       0.001, control-effort weight                                        :func:`W_u`
W_s       0.09 (s^2 + 10 s + 25) / ((s + 0.01)(s + 10)), performance weight   :func:`W_s`
W_T       0.5 (s^2 + 60 s + 864) / (s^2 + 1200 s + 600^2), unmodelled dyn.    :func:`W_T`
========  ==================================================================  ==================

The paper first proposes ``W_s = S_id^-1 = (s^2 + 10 s + 25) / (s (s + 10))`` (printed with a
typo as ``s(+10)``), which has a pole at 0; it then moves that pole to ``-0.01`` so W_s is
strictly stable and scales by 0.09 ("with gain adjustment").

Every constructor returns a named, single-input single-output :class:`control.StateSpace`
(``control.ss(tf, inputs=..., outputs=..., name=...)``) so that it can be wired with
:func:`control.interconnect` by signal names, and passes it through :func:`check_weight`
(proper and strictly stable; S_id, which is only used for plots, is also stable). The numbers
are keyword parameters with the paper's values as defaults so that other readings of the paper
can be tried.

The module also holds the helpers of notebook 02 for the question "does W_T cover the
unmodelled dynamics?": :func:`frequency_response`, :func:`multiplicative_error`,
:func:`critical_frequencies`, :func:`frequency_grid` and :func:`weight_coverage`.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from numbers import Real

import control
import numpy as np

from . import norms

__all__ = [
    "W_f", "T_id", "S_id", "W_r", "W_u", "W_s", "W_T",
    "check_weight", "frequency_response", "multiplicative_error", "critical_frequencies",
    "frequency_grid", "weight_coverage", "Coverage",
]


# ----------------------------------------------------------------------------- validation
def _positive(name: str, value: object, *, allow_zero: bool = False) -> float:
    """Return ``float(value)`` or raise ValueError naming the parameter and its allowed range."""
    rng = ">= 0" if allow_zero else "> 0"
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} = {value!r} is not allowed: expected a finite real number {rng}")
    v = float(value)
    if not math.isfinite(v) or (v < 0.0 if allow_zero else v <= 0.0):
        raise ValueError(f"{name} = {value!r} is not allowed: expected a finite real number {rng}")
    return v


def _strip(coeffs: np.ndarray) -> np.ndarray:
    coeffs = np.atleast_1d(np.asarray(coeffs, dtype=float))
    nz = np.flatnonzero(coeffs)
    return coeffs[nz[0]:] if nz.size else np.zeros(1)


def check_weight(sys, name: str):
    """Raise ValueError naming the weight ``name`` unless ``sys`` is proper and strictly stable.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        SISO weight. A transfer function is checked for properness (numerator degree <=
        denominator degree) before any state-space conversion (which would fail obscurely).
    name : str
        Name used in the error message, e.g. ``"W_s"``.

    Returns
    -------
    sys
        The argument, unchanged, so constructors can ``return check_weight(...)``.

    Raises
    ------
    ValueError
        ``"<name> is not proper ..."`` or ``"<name> is not stable: pole(s) ... with Re >= 0"``.
    """
    if isinstance(sys, control.TransferFunction):
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise ValueError(f"{name} must be SISO, got {sys.noutputs}x{sys.ninputs}")
        num, den = _strip(sys.num[0][0]), _strip(sys.den[0][0])
        if not np.any(den):
            raise ValueError(f"{name} has a zero denominator")
        if num.size > den.size:
            raise ValueError(
                f"{name} is not proper: numerator degree {num.size - 1} > denominator degree "
                f"{den.size - 1}"
            )
        poles = np.roots(den)
    elif isinstance(sys, control.StateSpace):
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise ValueError(f"{name} must be SISO, got {sys.noutputs}x{sys.ninputs}")
        poles = np.linalg.eigvals(sys.A) if sys.nstates else np.zeros(0)
    else:
        raise TypeError(f"{name} must be a control.TransferFunction or StateSpace, "
                        f"got {type(sys).__name__}")
    if not sys.isctime(strict=False):
        raise ValueError(f"{name} must be a continuous-time system")
    bad = poles[np.real(poles) >= 0.0]
    if bad.size:
        listed = ", ".join(f"{complex(p):.6g}" for p in bad)
        raise ValueError(f"{name} is not stable: pole(s) {listed} with Re >= 0")
    return sys


def _build(num: Sequence[float], den: Sequence[float], name: str, inputs: str,
           outputs: str) -> control.StateSpace:
    tf = control.tf(list(num), list(den))
    check_weight(tf, name)
    sys = control.ss(tf, inputs=inputs, outputs=outputs, name=name)
    return check_weight(sys, name)


# ----------------------------------------------------------------------------- weights
#: Location -W_S_POLE [rad/s] of W_s's moved integrator (sec. 6: "(s + 0.01)").
W_S_POLE = 0.01


def W_f(*, tau: float = 0.01, inputs: str = "W_f_in", outputs: str = "W_f_out") -> control.StateSpace:
    """All-pass delay approximation ``W_f = (-tau s + 1) / (tau s + 1)``, section 6.

    "the time delay from the actuator at the base to the tip is taken into account by the all
    pass filter (W_f = (-0.01 s + 1)/(0.01 s + 1))". ``|W_f(j w)| = 1`` for every ``w``.

    Parameters
    ----------
    tau : float
        Time constant [s], > 0 (paper: 0.01; equivalent to a delay of about ``2 tau``).
    inputs, outputs : str
        Signal names for :func:`control.interconnect`.
    """
    tau = _positive("tau", tau)
    return _build([-tau, 1.0], [tau, 1.0], "W_f", inputs, outputs)


def _second_order(wn: float, zeta: float) -> list[float]:
    return [1.0, 2.0 * zeta * wn, wn * wn]


def T_id(*, wn: float = 5.0, zeta: float = 1.0, inputs: str = "T_id_in",
         outputs: str = "T_id_out") -> control.StateSpace:
    """Ideal complementary sensitivity ``T_id = wn^2 / (s^2 + 2 zeta wn s + wn^2)``, section 6.

    Paper: ``T_id(s) = 25 / (s^2 + 10 s + 25)`` (``wn = 5`` rad/s, ``zeta = 1``: critically
    damped, a double pole at -5), chosen for the settling time and overshoot of the step.

    Parameters
    ----------
    wn : float
        Natural frequency [rad/s], > 0.
    zeta : float
        Damping ratio, > 0.
    """
    wn, zeta = _positive("wn", wn), _positive("zeta", zeta)
    return _build([wn * wn], _second_order(wn, zeta), "T_id", inputs, outputs)


def S_id(*, wn: float = 5.0, zeta: float = 1.0, inputs: str = "S_id_in",
         outputs: str = "S_id_out") -> control.StateSpace:
    """Ideal sensitivity ``S_id = 1 - T_id = s (s + 2 zeta wn) / (s^2 + 2 zeta wn s + wn^2)``.

    Section 6: ``S_id(s) = 1 - T_id(s) = s (s + 10) / (s^2 + 10 s + 25)``. Used for plots
    (``1/W_s`` against ``S_id``); the paper's first choice of ``W_s`` is ``S_id^-1``.
    """
    wn, zeta = _positive("wn", wn), _positive("zeta", zeta)
    return _build([1.0, 2.0 * zeta * wn, 0.0], _second_order(wn, zeta), "S_id", inputs, outputs)


def W_r(*, tau: float = 0.01, wn: float = 5.0, zeta: float = 1.0, inputs: str = "w_in",
        outputs: str = "r") -> control.StateSpace:
    """Shaping filter ``W_r = W_f T_id`` from the disturbance input to the reference, section 6.

    "So W_r(s) = W_f(s) T_id(s)"; in Fig. 2 it maps ``w_in`` to the desired trajectory ``r``
    (default signal names). Parameters as in :func:`W_f` and :func:`T_id`.
    """
    tau = _positive("tau", tau)
    wn, zeta = _positive("wn", wn), _positive("zeta", zeta)
    num = np.polymul([-tau, 1.0], [wn * wn])
    den = np.polymul([tau, 1.0], _second_order(wn, zeta))
    return _build(num, den, "W_r", inputs, outputs)


def W_u(*, gain: float = 0.001, inputs: str = "u", outputs: str = "z_u") -> control.StateSpace:
    """Constant control-effort weight ``W_u = 0.001``, section 6 (makes the problem well posed).

    Parameters
    ----------
    gain : float
        Weight, > 0 (paper: 0.001). Returned as a static (zero-state) StateSpace.
    """
    gain = _positive("gain", gain)
    return _build([gain], [1.0], "W_u", inputs, outputs)


def W_s(*, gain: float = 0.09, pole: float = W_S_POLE, wn: float = 5.0, zeta: float = 1.0,
        inputs: str = "e", outputs: str = "z_s") -> control.StateSpace:
    """Performance weight ``W_s = gain (s^2 + 10 s + 25) / ((s + pole)(s + 10))``, section 6.

    The paper starts from ``W_s = S_id^-1 = (s^2 + 10 s + 25) / (s (s + 10))`` (pole at 0, not
    allowed in the synthesis), then uses ``W_s = 0.09 (s^2 + 10 s + 25) / ((s + 0.01)(s + 10))``
    "with gain adjustment". Generally ``gain / S_id`` with the integrator replaced by
    ``s + pole`` (``10 = 2 zeta wn`` and ``25 = wn^2`` come from :func:`T_id`).

    Parameters
    ----------
    gain : float
        Overall gain, > 0 (paper: 0.09).
    pole : float
        Location ``-pole`` of the moved integrator [rad/s], > 0 (paper: 0.01). ``pole = 0``
        (the paper's first choice) is rejected as not stable by :func:`check_weight`.
    wn, zeta : float
        Parameters of ``T_id`` (> 0).
    """
    gain = _positive("gain", gain)
    pole = _positive("pole", pole, allow_zero=True)  # 0 reaches check_weight: "not stable"
    wn, zeta = _positive("wn", wn), _positive("zeta", zeta)
    num = np.multiply(gain, _second_order(wn, zeta))
    den = np.polymul([1.0, pole], [1.0, 2.0 * zeta * wn])
    return _build(num, den, "W_s", inputs, outputs)


def W_T(*, gain: float = 0.5, num: Sequence[float] = (60.0, 864.0),
        den: Sequence[float] = (1200.0, 600.0**2), inputs: str = "y_T",
        outputs: str = "z_T") -> control.StateSpace:
    """Unmodelled-dynamics weight ``W_T = 0.5 (s^2 + 60 s + 864) / (s^2 + 1200 s + 600^2)``.

    Section 6: "used to account for the high frequency unmodelled dynamics beyond the first two
    flexible modes"; it bounds the multiplicative model error in the robust stability
    condition (18), ``|| W_T P K / (1 + P K) ||_inf <= 1``. Factored:
    ``0.5 (s + 24)(s + 36) / (s + 600)^2``; DC gain ``0.5 * 864 / 600^2 = 1.2e-3``, high
    frequency gain 0.5.

    Parameters
    ----------
    gain : float
        High-frequency gain, > 0 (paper: 0.5).
    num : (a1, a0)
        Numerator ``s^2 + a1 s + a0``; finite, >= 0 (paper: 60, 864).
    den : (b1, b0)
        Denominator ``s^2 + b1 s + b0``; finite, > 0 (paper: 1200, 600^2).
    """
    gain = _positive("gain", gain)
    if len(num) != 2 or len(den) != 2:
        raise ValueError("num and den must be pairs (a1, a0) of s^2 + a1 s + a0")
    a1, a0 = (_positive(f"num[{i}]", v, allow_zero=True) for i, v in enumerate(num))
    b1, b0 = (_positive(f"den[{i}]", v) for i, v in enumerate(den))
    return _build(np.multiply(gain, [1.0, a1, a0]), [1.0, b1, b0], "W_T", inputs, outputs)


# ----------------------------------------------------------------------------- coverage check
def frequency_response(sys, omega: Iterable[float], output: str | int = 0,
                       input: str | int = 0) -> np.ndarray:
    """Complex response ``G(j omega)`` of one channel of ``sys`` on the grid ``omega`` [rad/s].

    Parameters
    ----------
    sys : control.LTI
        Continuous-time system.
    omega : array_like
        Frequencies [rad/s], >= 0.
    output, input : str or int
        Channel (signal name or index), e.g. ``output="p_tip"``.

    Returns
    -------
    numpy.ndarray
        Complex, same length as ``omega`` (:func:`paperlib.norms.frequency_response`).

    Raises
    ------
    ValueError
        If ``omega`` is not a 1-D array of finite frequencies >= 0.
    """
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 1 or not np.all(np.isfinite(omega)) or np.any(omega < 0):
        raise ValueError("omega must be a 1-D array of finite frequencies >= 0")
    return norms.frequency_response(sys[output, input], omega)[:, 0, 0]


def multiplicative_error(G_true, G_design, omega: Iterable[float],
                         output: str | int = "p_tip", input: str | int = "u") -> np.ndarray:
    """``|(G_true - G_design) / G_design|`` at ``j omega`` for one channel (default u -> p_tip).

    This is the relative (output multiplicative) model error ``Delta_m`` that ``W_T`` must
    bound, ``|Delta_m(j w)| <= |W_T(j w)|``, for the robust-stability condition (18).

    Returns
    -------
    numpy.ndarray
        Real, non-negative, same length as ``omega``; ``inf`` where ``G_design(j w) = 0``.
    """
    gt = frequency_response(G_true, omega, output, input)
    gd = frequency_response(G_design, omega, output, input)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.abs(gt / gd - 1.0)
    return np.where(gd == 0, np.inf, err)


#: Significant digits of :func:`critical_frequencies`: grids refined around them
#: (:func:`frequency_grid`) are then the same on every machine. Transmission zeros computed
#: under another BLAS kernel differ in their last digits, which moved refined grid points and
#: the figure values next to them (notebook 02's 02_WT_cover); a 1e-6 relative shift of a
#: centre is far below the local spacing ``2 width / n_local`` (2.5e-4 by default).
CRITICAL_DIGITS = 6


def critical_frequencies(*systems, max_damping: float = 0.2) -> np.ndarray:
    """Natural frequencies of the lightly damped poles and zeros of the given systems [rad/s].

    Returns ``|p|`` for every pole or transmission zero (of the SISO channel u -> p_tip when the
    system has that input/output, otherwise of ``sys[0, 0]``) with ``Im p > 0`` and damping
    ``-Re p / |p| < max_damping``, rounded to :data:`CRITICAL_DIGITS` significant digits,
    sorted and de-duplicated. A grid must contain these points: at a damping of 0.005 a
    resonance peak is a fraction 0.01 of its frequency wide.

    The zeros are polished by Newton steps on the transfer function itself
    (:func:`paperlib.norms.transmission_zeros`): the pencil method alone gave the 8-mode truth model's lightly
    damped zeros to only about 1e-6 (they moved by up to 2.8e-6 relative between numerical
    environments, its poles by 2e-14), more than :data:`CRITICAL_DIGITS` absorbs.

    Examples
    --------
    >>> import control
    >>> critical_frequencies(control.tf([1.0], [1.0, 0.02, 2.0])).tolist()   # sqrt(2)
    [1.41421]
    """
    freqs: list[float] = []
    for sys in systems:
        try:
            sub = sys["p_tip", "u"]
        except (KeyError, ValueError, IndexError, TypeError):
            sub = sys[0, 0]
        roots = np.concatenate([np.atleast_1d(sub.poles()), norms.transmission_zeros(sub)])
        for r in roots:
            r = complex(r)
            if r.imag > 0 and -r.real / abs(r) < max_damping:
                freqs.append(abs(r))
    return np.unique([float(f"{w:.{CRITICAL_DIGITS - 1}e}") for w in freqs])


def frequency_grid(w_min: float, w_max: float, n: int = 2000,
                   refine: Iterable[float] = (), width: float = 0.05,
                   n_local: int = 401) -> np.ndarray:
    """Log-spaced grid on ``[w_min, w_max]`` plus dense local grids around ``refine`` points.

    Every point of ``refine`` itself is included, and ``n_local`` points spaced linearly on
    ``w0 (1 +- width)`` around it (so a peak of relative width ``2 zeta = 0.01`` is sampled
    about 40 times). Points outside ``[w_min, w_max]`` are dropped.
    """
    w_min, w_max = _positive("w_min", w_min), _positive("w_max", w_max)
    if w_max <= w_min:
        raise ValueError(f"w_max = {w_max!r} must be > w_min = {w_min!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"n = {n!r} is not allowed: expected an integer >= 2")
    parts = [np.logspace(math.log10(w_min), math.log10(w_max), int(n))]
    for w0 in refine:
        w0 = float(w0)
        parts.append(np.array([w0]))
        parts.append(w0 * (1.0 + np.linspace(-width, width, int(n_local))))
    grid = np.unique(np.concatenate(parts))
    return grid[(grid >= w_min) & (grid <= w_max)]


@dataclass(frozen=True)
class Coverage:
    """Result of :func:`weight_coverage`.

    Attributes
    ----------
    max_ratio : float
        ``max_w |E(jw)| / |W(jw)|`` over the grid; the weight covers the error iff <= 1.
    omega_at_max : float
        Frequency of that maximum [rad/s].
    omega_first_fail : float
        Lowest grid frequency with ratio > 1 [rad/s] (``nan`` if covered everywhere).
    """

    max_ratio: float
    omega_at_max: float
    omega_first_fail: float

    @property
    def covered(self) -> bool:
        """True iff the error is below the weight at every grid frequency."""
        return self.max_ratio <= 1.0


def weight_coverage(error: np.ndarray, weight, omega: Iterable[float]) -> Coverage:
    """How well ``|weight(jw)|`` bounds the error magnitudes ``error`` given on ``omega``.

    Parameters
    ----------
    error : array_like
        ``|E(j w)|`` on ``omega`` (e.g. from :func:`multiplicative_error`).
    weight : control.LTI
        SISO weight, e.g. :func:`W_T`.
    omega : array_like
        The grid of ``error`` [rad/s], strictly increasing.
    """
    omega = np.asarray(omega, dtype=float)
    error = np.asarray(error, dtype=float)
    if error.shape != omega.shape:
        raise ValueError(f"error has shape {error.shape}, omega has shape {omega.shape}")
    if omega.ndim != 1 or omega.size == 0 or np.any(np.diff(omega) <= 0):
        raise ValueError("omega must be a non-empty, strictly increasing 1-D grid")
    ratio = error / np.abs(frequency_response(weight, omega))
    k = int(np.nanargmax(ratio))
    fail = ratio > 1.0
    return Coverage(
        max_ratio=float(ratio[k]),
        omega_at_max=float(omega[k]),
        omega_first_fail=float(omega[np.argmax(fail)]) if fail.any() else math.nan,
    )
