"""Engineering checks of a designed controller: reduction, loop margins, damping, sampling.

A synthesis returns a controller of the generalized plant's order with bounds on weighted norms
(Xie & Yao, IMECE2005-81313, eq. 26-41). Before such a controller is deployed an engineer asks
questions the bounds do not answer; this module answers them for any continuous-time
:class:`control.StateSpace` (it imports no paper part):

- :func:`balanced_reduction`: balanced truncation (SLICOT ``AB09AD`` through
  :func:`control.balred`) with the a-priori bound ``||K - K_r||_inf <= 2 sum(tail Hankel
  singular values)`` checked against the achieved error (computed by
  :func:`paperlib.norms.hinf_norm`), the order chosen from a relative tolerance, and the
  reduced controller verified on a plant (closed loop stable). ``balred`` alone returns no
  bound, silently switches to a stable/unstable split for an unstable K and may return fewer
  states than asked for.
- :func:`loop_margins`: gain, phase, delay and modulus margin (``1 / max|S|``) of a SISO loop
  ``L = P K`` with negative feedback; crossings are located on a grid that resolves lightly
  damped poles and zeros, then refined by root finding.
- :func:`modal_damping`: natural frequency and damping ratio of every pole.
- :func:`discretize` and :func:`sampled_loop`: the controller sampled at a stated period with
  ``delay_samples`` samples of computational delay, closed around a zero-order-hold
  discretization of a plant (exact at the sampling instants), with a spectral-radius check.
- :func:`fit_cover_weight`: a low-order weight ``|W(jw)| >= margin * bound(w)`` on a grid,
  e.g. a multiplicative-uncertainty weight covering a sampled model-error envelope (eq. 18).

Sign convention: ``u = K e`` with ``e = r - y``, the loop gain is ``L = P K`` and
``S = 1 / (1 + L)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
import slycot
from scipy.optimize import brentq, differential_evolution, minimize

from paperlib.errors import VerificationError
from paperlib.norms import hinf_norm, is_stable, spectral_abscissa
from paperlib.validate import check_int, check_positive, check_real

__all__ = ["Reduction", "hankel_singular_values", "balanced_reduction", "LoopMargins",
           "loop_margins", "Mode", "modal_damping", "mode_near", "discretize", "DiscreteLoop",
           "sampled_loop", "CoverWeight", "fit_cover_weight", "row_gains",
           "REDUCTION_BOUND_RTOL", "GRID_PER_DECADE"]

#: Slack of the check ``||K - K_r||_inf <= 2 sum(tail HSV)`` (round-off of the Gramians and
#: of the H-inf norm; the bound itself is exact in exact arithmetic).
REDUCTION_BOUND_RTOL = 1e-6

#: Weight of the mean log magnitude added to the minimax objective of
#: :func:`fit_cover_weight` with a penalty. The minimax leaves the weight free wherever it is
#: not active (below the crossover, where |T| ~ 1 and the error is small), and the search
#: then stopped anywhere there: on the notebook-09 envelope the fitted |W_T(j 0.1)| was 0.15
#: on one machine and 0.43 on another, and the robust design's gamma1 0.4 and 0.8.
COVER_TIE_BREAK = 1e-3

#: Log-spaced points per decade of the margin grid (plus local points around every lightly
#: damped pole and zero, see :func:`_margin_grid`).
GRID_PER_DECADE = 200


# ----------------------------------------------------------------------------- input
def _continuous_ss(sys, name: str) -> ct.StateSpace:
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys)
    if not isinstance(sys, ct.StateSpace):
        raise TypeError(f"{name} must be a control.StateSpace or TransferFunction, "
                        f"got {type(sys).__name__}")
    if not sys.isctime():
        raise ValueError(f"{name} must be continuous-time (dt = {sys.dt!r})")
    for mat in ("A", "B", "C", "D"):
        if not np.all(np.isfinite(np.asarray(getattr(sys, mat), dtype=float))):
            raise ValueError(f"{name}.{mat} contains non-finite entries")
    return sys


def _siso(sys, name: str) -> ct.StateSpace:
    sys = _continuous_ss(sys, name)
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError(f"{name} must be SISO, got {sys.ninputs} inputs and "
                         f"{sys.noutputs} outputs")
    return sys


# ----------------------------------------------------------------------------- reduction
@dataclass(frozen=True)
class Reduction:
    """Result of :func:`balanced_reduction`.

    Attributes
    ----------
    K : control.StateSpace
        The reduced controller (balanced realization, same D as the original).
    order, original_order : int
        States of the reduced and of the original controller.
    hsv : numpy.ndarray
        Hankel singular values of the original controller, decreasing.
    error_bound : float
        ``2 sum(hsv[order:])``: the a-priori bound on ``||K - K_r||_inf``.
    error : float
        The achieved ``||K - K_r||_inf`` (SLICOT AB13DD via :func:`paperlib.norms.hinf_norm`).
    k_norm : float
        ``||K||_inf``.
    closed_loop_abscissa : float or None
        Spectral abscissa [rad/s] of the plant closed with ``K_r`` (None if no plant given).
    """

    K: ct.StateSpace
    order: int
    original_order: int
    hsv: np.ndarray
    error_bound: float
    error: float
    k_norm: float
    closed_loop_abscissa: float | None = None

    @property
    def relative_error(self) -> float:
        """``||K - K_r||_inf / ||K||_inf``."""
        return self.error / self.k_norm

    @property
    def relative_bound(self) -> float:
        """``2 sum(tail HSV) / ||K||_inf``."""
        return self.error_bound / self.k_norm


def hankel_singular_values(K) -> np.ndarray:
    """Hankel singular values of a stable continuous-time system, decreasing.

    Parameters
    ----------
    K : control.StateSpace or TransferFunction
        Asymptotically stable (:func:`paperlib.norms.is_stable`).

    Returns
    -------
    numpy.ndarray
        ``sqrt(eig(W_c W_o))``, one per state.

    Raises
    ------
    ValueError
        If ``K`` is unstable or not continuous-time (the Gramians do not exist).

    Examples
    --------
    >>> import control as ct
    >>> hankel_singular_values(ct.ss([[-2.0]], [[1.0]], [[1.0]], [[0.0]]))  # 1/(2a)
    array([0.25])
    """
    K = _continuous_ss(K, "K")
    if not is_stable(K):
        raise ValueError(f"K must be asymptotically stable for balanced truncation "
                         f"(spectral abscissa {spectral_abscissa(K):.3g} rad/s)")
    if K.nstates == 0:
        return np.zeros(0)
    # SLICOT AB09AD's square-root method (Cholesky factors of the Gramians, an SVD): real and
    # accurate down to round-off; control.hsvd takes eig(Wc Wo), whose tiny values can come
    # out complex on some BLAS builds
    A, B, C = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (K.A, K.B, K.C))
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    hsv = slycot.ab09ad("C", "B", "N", n, m, p, A.copy(), B.copy(), C.copy(), nr=n, tol=0.0)[-1]
    return np.sort(np.asarray(hsv, dtype=float))[::-1]


def _closed_loop(P: ct.StateSpace, Kr: ct.StateSpace) -> ct.StateSpace:
    return P.lft(Kr, nu=Kr.noutputs, ny=Kr.ninputs)


def balanced_reduction(K, rtol: float = 1e-2, order: int | None = None,
                       P=None, decay_rate: float = 0.0) -> Reduction:
    """Balanced truncation of a stable controller with its error bound checked.

    The order is the smallest ``r`` whose bound ``2 sum_{i > r} sigma_i`` is at most
    ``rtol ||K||_inf`` (and, if a plant ``P`` is given, whose closed loop ``lft(P, K_r)`` is
    stable with every pole at ``Re p <= -decay_rate``); or ``order`` if given.

    Parameters
    ----------
    K : control.StateSpace
        Asymptotically stable continuous-time controller, ``u = K y``.
    rtol : float
        Allowed relative error bound, in (0, 1). Ignored when ``order`` is given.
    order : int, optional
        Fixed reduced order, ``1 <= order <= K.nstates``.
    P : control.StateSpace, optional
        Generalized plant whose last ``K.ninputs`` outputs are measurements and last
        ``K.noutputs`` inputs are controls (python-control ``lft`` convention, ``u = K y``).
    decay_rate : float
        Decay rate [rad/s], >= 0, that the loop with ``P`` must keep (e.g. the design's own
        floor, ``Design.info.decay_rate``): a reduced loop that is stable only by a pole
        much slower than the design's is not the same controller. Needs ``P``.

    Returns
    -------
    Reduction

    Raises
    ------
    ValueError
        If K is unstable, ``rtol`` or ``order`` is out of range, or P's shape does not fit K.
    paperlib.errors.VerificationError
        If the achieved error exceeds the bound (by more than :data:`REDUCTION_BOUND_RTOL`),
        the reduced K is unstable, or (with P) no order up to ``K.nstates`` closes a stable
        loop / the fixed ``order`` does not.

    Examples
    --------
    >>> import control as ct
    >>> K = ct.ss(ct.tf([1.0], [1.0, 1.0]) * ct.tf([1.0, 100.0], [1.0, 101.0]))
    >>> red = balanced_reduction(K, rtol=0.05)
    >>> red.order, bool(red.error <= red.error_bound * (1 + REDUCTION_BOUND_RTOL))
    (1, True)
    """
    K = _continuous_ss(K, "K")
    n = K.nstates
    if order is None:
        check_real("rtol", rtol, 0.0, 1.0)
        check_positive("rtol", rtol)
    else:
        check_int("order", order, 1, max(n, 1))
    check_real("decay_rate", decay_rate, 0.0, math.inf)
    if decay_rate > 0 and P is None:
        raise ValueError("decay_rate needs the plant P")
    if P is not None:
        P = _continuous_ss(P, "P")
        if P.ninputs <= K.noutputs or P.noutputs <= K.ninputs:
            raise ValueError(f"P has {P.ninputs} inputs and {P.noutputs} outputs: too few for a "
                             f"controller with {K.ninputs} inputs and {K.noutputs} outputs")
    hsv = hankel_singular_values(K)
    k_norm = hinf_norm(K)
    tails = np.array([2.0 * hsv[r:].sum() for r in range(n + 1)])
    candidates = [order] if order is not None else [
        r for r in range(1, n + 1) if tails[r] <= rtol * k_norm] or [n]
    for r in candidates if order is not None else range(candidates[0], n + 1):
        Kr = K if r == n else ct.balred(K, r, method="truncate")
        if Kr.nstates != r:
            raise VerificationError(f"balred returned {Kr.nstates} states, asked for {r}",
                                    status="reduction")
        if not is_stable(Kr):
            raise VerificationError(f"reduced controller of order {r} is unstable",
                                    status="reduction")
        error = 0.0 if r == n else hinf_norm(ct.ss(K.A, K.B, K.C, K.D) - Kr)
        if error > tails[r] * (1 + REDUCTION_BOUND_RTOL) + 1e-12 * k_norm:
            raise VerificationError(f"||K - K_r||_inf = {error:.6g} exceeds the balanced-"
                                    f"truncation bound {tails[r]:.6g} (order {r})",
                                    status="reduction")
        abscissa = None
        if P is not None:
            abscissa = spectral_abscissa(_closed_loop(P, Kr))
            if not (is_stable(_closed_loop(P, Kr)) and abscissa <= -decay_rate):
                if order is not None:
                    raise VerificationError(f"the plant closed with the order-{r} controller "
                                            f"is unstable or decays slower than {decay_rate:g} "
                                            f"rad/s (spectral abscissa {abscissa:.3g} rad/s)",
                                            status="reduction")
                continue
        return Reduction(K=Kr, order=r, original_order=n, hsv=hsv, error_bound=float(tails[r]),
                         error=float(error), k_norm=float(k_norm),
                         closed_loop_abscissa=abscissa)
    raise VerificationError(f"no reduced order closes a stable loop with P with decay rate "
                            f"{decay_rate:g} rad/s", status="reduction")


# ----------------------------------------------------------------------------- margins
@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of a SISO loop ``L`` under negative feedback.

    Attributes
    ----------
    gain_margin : float
        Smallest factor ``k > 1`` with ``k L(j w) = -1`` at a phase crossover (``inf`` if
        none).
    gain_margin_lower : float
        Largest factor ``k < 1`` at a phase crossover (0 if none): reducing the gain below it
        destabilises a conditionally stable loop.
    phase_crossover : float
        Frequency of ``gain_margin`` [rad/s] (NaN if none).
    phase_margin : float
        ``180 + angle L(j w_c)`` wrapped into [-180, 180) [deg], at the gain crossover where
        its magnitude is smallest (the smallest phase rotation, lag or lead, that puts
        ``L`` on -1; the convention of :func:`control.stability_margins`); ``inf`` if
        ``|L| = 1`` nowhere. Negative at a crossover of a phase-stabilised resonance.
    gain_crossover : float
        Frequency of ``phase_margin`` [rad/s] (NaN if none).
    delay_margin : float
        Smallest output delay [s] that destabilises the loop, ``min (pm_i / w_i)`` with
        ``pm_i`` in [0, 2 pi) (``inf`` if no crossover).
    modulus_margin : float
        ``1 / ||S||_inf``, the smallest distance of ``L(j w)`` to -1.
    crossovers : tuple of float
        Every gain crossover found [rad/s].
    """

    gain_margin: float
    gain_margin_lower: float
    phase_crossover: float
    phase_margin: float
    gain_crossover: float
    delay_margin: float
    modulus_margin: float
    crossovers: tuple[float, ...]

    @property
    def gain_margin_db(self) -> float:
        """``20 log10(gain_margin)`` [dB]."""
        return 20.0 * math.log10(self.gain_margin) if math.isfinite(self.gain_margin) else math.inf

    @property
    def peak_sensitivity(self) -> float:
        """``||S||_inf = 1 / modulus_margin``."""
        return 1.0 / self.modulus_margin


def _margin_grid(L: ct.StateSpace, w_min: float | None, w_max: float | None) -> np.ndarray:
    roots = np.concatenate([L.poles(), L.zeros()]) if L.nstates else np.zeros(0)
    mags = np.abs(roots[np.isfinite(roots)])
    mags = mags[mags > 0]
    lo = w_min if w_min is not None else (1e-3 * mags.min() if mags.size else 1e-3)
    hi = w_max if w_max is not None else (1e3 * mags.max() if mags.size else 1e3)
    decades = max(math.log10(hi / lo), 1.0)
    grid = [np.logspace(math.log10(lo), math.log10(hi), int(GRID_PER_DECADE * decades) + 1)]
    for r in roots[np.isfinite(roots)]:
        wn = abs(r)
        if wn == 0 or not lo <= wn <= hi:
            continue
        zeta = max(-r.real / wn, 1e-6)
        if zeta < 0.2:  # resolve a lightly damped resonance or notch
            grid.append(wn * (1.0 + zeta * np.linspace(-30.0, 30.0, 121)))
    w = np.unique(np.concatenate(grid))
    return w[(w >= lo) & (w <= hi)]


def _response(L: ct.StateSpace, w) -> np.ndarray:
    return np.asarray(L(1j * np.atleast_1d(np.asarray(w, dtype=float)), squeeze=True),
                      dtype=complex).reshape(-1)


def _roots_on_grid(f, w: np.ndarray) -> list[float]:
    vals = f(w)
    out = [float(x) for x in w[vals == 0]]
    for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
        lo, hi = math.log(w[i]), math.log(w[i + 1])

        def g(x: float) -> float:
            return float(f(np.array([math.exp(x)]))[0])

        glo, ghi = g(lo), g(hi)     # exp(log(w)) may differ from w in the last bit
        if glo * ghi > 0:
            out.append(float(w[i] if abs(glo) <= abs(ghi) else w[i + 1]))
            continue
        out.append(math.exp(brentq(g, lo, hi, xtol=1e-14, rtol=1e-12)))
    return sorted(out)


def loop_margins(L, w_min: float | None = None, w_max: float | None = None) -> LoopMargins:
    """Gain, phase, delay and modulus margins of the SISO loop ``L = P K`` (negative feedback).

    Crossings are found as sign changes of ``log|L| `` (gain crossover) and of ``Im L`` with
    ``Re L < 0`` (phase crossover) on a log grid of :data:`GRID_PER_DECADE` points per decade
    plus 121 points across every pole or zero with damping below 0.2, then refined by Brent's
    method. The modulus margin comes from ``||S||_inf`` (AB13DD), not from the grid. A
    crossing between two grid points that cancels itself (two crossings within one grid
    step) is not resolved.

    Parameters
    ----------
    L : control.StateSpace or TransferFunction
        SISO continuous-time loop gain.
    w_min, w_max : float, optional
        Frequency range [rad/s]; default three decades beyond the smallest and largest pole
        or zero magnitude.

    Returns
    -------
    LoopMargins

    Raises
    ------
    ValueError
        If L is not SISO/continuous, the range is invalid, or the closed loop
        ``1 / (1 + L)`` is unstable (margins of an unstable loop are not defined here).

    Examples
    --------
    >>> import control as ct
    >>> m = loop_margins(ct.tf([4.0], [1.0, 3.0, 2.0, 0.0]))  # 4 / (s (s+1) (s+2))
    >>> round(m.gain_margin, 6), round(m.phase_crossover ** 2, 6)
    (1.5, 2.0)
    """
    L = _siso(L, "L")
    for name, v in (("w_min", w_min), ("w_max", w_max)):
        if v is not None:
            check_positive(name, v)
    if w_min is not None and w_max is not None and not w_min < w_max:
        raise ValueError(f"w_min = {w_min!r} is out of range: allowed below w_max = {w_max!r}")
    S = ct.feedback(ct.ss([], [], [], [[1.0]]), L)
    if not is_stable(S):
        raise ValueError(f"the closed loop 1 / (1 + L) is unstable (spectral abscissa "
                         f"{spectral_abscissa(S):.3g} rad/s): margins need a stable loop")
    w = _margin_grid(L, w_min, w_max)
    gc = _roots_on_grid(lambda x: np.log(np.abs(_response(L, x))), w)
    pc = [x for x in _roots_on_grid(lambda x: _response(L, x).imag, w)
          if _response(L, x)[0].real < 0]
    k = [1.0 / abs(_response(L, x)[0]) for x in pc]
    upper = [(kk, x) for kk, x in zip(k, pc) if kk > 1.0]
    lower = [kk for kk in k if kk < 1.0]
    gm, wpc = min(upper) if upper else (math.inf, math.nan)
    pms, delays = [], []
    for x in gc:
        ang = math.degrees(np.angle(_response(L, x)[0]))
        lag = (ang + 180.0) % 360.0           # phase left before -180 deg, in [0, 360)
        pms.append(lag if lag < 180.0 else lag - 360.0)
        delays.append(math.radians(lag) / x)
    i = int(np.argmin(np.abs(pms))) if pms else -1
    return LoopMargins(gain_margin=float(gm), gain_margin_lower=float(max(lower, default=0.0)),
                       phase_crossover=float(wpc),
                       phase_margin=float(pms[i]) if pms else math.inf,
                       gain_crossover=float(gc[i]) if pms else math.nan,
                       delay_margin=float(min(delays)) if delays else math.inf,
                       modulus_margin=float(1.0 / hinf_norm(S)), crossovers=tuple(gc))


# ----------------------------------------------------------------------------- damping
@dataclass(frozen=True)
class Mode:
    """One real pole or complex pair: ``frequency = |p|`` [rad/s], ``damping = -Re p / |p|``."""

    frequency: float
    damping: float


def modal_damping(sys) -> tuple[Mode, ...]:
    """Natural frequency and damping ratio of every pole (one entry per complex pair).

    Parameters
    ----------
    sys : control.StateSpace or TransferFunction
        Continuous-time system (e.g. a closed loop).

    Returns
    -------
    tuple of Mode
        Sorted by frequency; a pole at 0 has damping NaN.

    Raises
    ------
    TypeError, ValueError
        If ``sys`` is not a finite continuous-time LTI system.

    Examples
    --------
    >>> import control as ct
    >>> modal_damping(ct.tf([1.0], [1.0, 0.2, 1.0]))   # wn = 1, zeta = 0.1
    (Mode(frequency=1.0, damping=0.1),)
    """
    sys = _continuous_ss(sys, "sys")
    poles = np.linalg.eigvals(np.asarray(sys.A, dtype=float)) if sys.nstates else []
    modes = []
    for p in poles:
        if p.imag < 0:
            continue
        wn = abs(p)
        modes.append(Mode(float(np.round(wn, 12)),
                          float(np.round(-p.real / wn, 12)) if wn > 0 else math.nan))
    return tuple(sorted(modes, key=lambda m: m.frequency))


def mode_near(modes, omega: float) -> Mode:
    """The mode of ``modes`` whose frequency is closest to ``omega`` [rad/s] (log distance).

    Raises
    ------
    ValueError
        If ``modes`` is empty or ``omega`` is not > 0.

    Examples
    --------
    >>> mode_near((Mode(1.0, 0.1), Mode(40.0, 0.01)), 36.0)
    Mode(frequency=40.0, damping=0.01)
    """
    check_positive("omega", omega)
    cand = [m for m in modes if m.frequency > 0]
    if not cand:
        raise ValueError("modes has no mode with non-zero frequency")
    return min(cand, key=lambda m: abs(math.log(m.frequency / omega)))


# ----------------------------------------------------------------------------- sampling
def discretize(K, dt: float, delay_samples: int = 1, method: str = "zoh") -> ct.StateSpace:
    """Sampled controller: ``c2d(K, dt, method)`` followed by ``delay_samples`` unit delays.

    The delay models the computation time of a controller whose output is written at the
    next sampling instant (``u_k = v_{k-1}`` for one sample).

    Parameters
    ----------
    K : control.StateSpace or TransferFunction
        Continuous-time controller.
    dt : float
        Sampling period [s], > 0.
    delay_samples : int
        Whole samples of delay, 0..100.
    method : {"zoh", "tustin", "foh"}
        Discretization of K (:func:`control.c2d`).

    Returns
    -------
    control.StateSpace
        Discrete-time with ``dt``; ``K.nstates + delay_samples * K.noutputs`` states.

    Raises
    ------
    ValueError
        If ``dt``, ``delay_samples`` or ``method`` is out of range.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> Kd = discretize(ct.tf([1.0], [1.0, 1.0]), 0.1, delay_samples=0)
    >>> bool(np.isclose(Kd.poles()[0], np.exp(-0.1)))
    True
    """
    K = _continuous_ss(K, "K")
    check_positive("dt", dt)
    check_int("delay_samples", delay_samples, 0, 100)
    if method not in ("zoh", "tustin", "foh"):
        raise ValueError(f"method = {method!r} is out of range: allowed 'zoh', 'tustin', 'foh'")
    Kd = ct.c2d(ct.ss(K.A, K.B, K.C, K.D), dt, method=method)
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (Kd.A, Kd.B, Kd.C, Kd.D))
    n, ny, nu = A.shape[0], C.shape[0], B.shape[1]
    for _ in range(delay_samples):
        A = np.block([[A, np.zeros((n, ny))], [C, np.zeros((ny, ny))]])
        B = np.vstack([B, D])
        C = np.hstack([np.zeros((ny, n)), np.eye(ny)])
        D = np.zeros((ny, nu))
        n += ny
    return ct.ss(A, B, C, D, dt)


@dataclass(frozen=True)
class DiscreteLoop:
    """A sampled-data loop closed by :func:`sampled_loop`.

    Attributes
    ----------
    closed_loop : control.StateSpace
        Discrete-time, input ``r``, outputs ``u`` then every plant output (at the samples).
    dt : float
        Sampling period [s].
    delay_samples : int
    spectral_radius : float
        Largest ``|eig|`` of the closed-loop A (stable iff < 1).
    """

    closed_loop: ct.StateSpace
    dt: float
    delay_samples: int
    spectral_radius: float

    @property
    def stable(self) -> bool:
        """True iff the spectral radius is below ``1 - 1e-12``."""
        return self.spectral_radius < 1.0 - 1e-12


def sampled_loop(plant, K, dt: float, delay_samples: int = 1, feedback_output: int = 0,
                 method: str = "zoh") -> DiscreteLoop:
    """Close ``u = K_d e``, ``e = r - y_fb`` around the zero-order-hold sampled ``plant``.

    The plant (one input u, any outputs) is discretized exactly for a piecewise-constant
    input (ZOH, :func:`control.c2d`), the controller by :func:`discretize`. Intersample
    behaviour is not represented: outputs are the values at the sampling instants.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time, one input (the force u).
    K : control.StateSpace or TransferFunction
        Continuous-time SISO controller.
    dt : float
        Sampling period [s], > 0.
    delay_samples : int
        Samples of computational delay (:func:`discretize`).
    feedback_output : int
        Index of the plant output that is fed back.
    method : str
        Discretization of K (:func:`discretize`).

    Returns
    -------
    DiscreteLoop

    Raises
    ------
    ValueError
        For a plant with more than one input, a non-SISO K, a bad index, or an algebraic
        loop that cannot be solved (``1 + D_K D_P = 0``).

    Examples
    --------
    >>> import control as ct
    >>> lp = sampled_loop(ct.tf([1.0], [1.0, 0.0]), 5.0, dt=0.1)   # 0.5 / (z (z - 1))
    >>> lp.stable, round(lp.spectral_radius ** 2, 12)
    (True, 0.5)
    """
    P = _continuous_ss(plant, "plant")
    if P.ninputs != 1:
        raise ValueError(f"plant must have one input (u), got {P.ninputs}")
    check_int("feedback_output", feedback_output, 0, P.noutputs - 1)
    if not isinstance(K, (ct.StateSpace, ct.TransferFunction)):
        K = ct.ss([], [], [], [[float(K)]])
    K = _siso(K, "K")
    Kd = discretize(K, dt, delay_samples, method)
    Pd = ct.c2d(ct.ss(P.A, P.B, P.C, P.D), dt, method="zoh")
    Ap, Bp, Cp, Dp = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (Pd.A, Pd.B, Pd.C, Pd.D))
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (Kd.A, Kd.B, Kd.C, Kd.D))
    Ak, Bk = Ak.reshape(Kd.nstates, Kd.nstates), Bk.reshape(Kd.nstates, 1)
    Ck = Ck.reshape(1, Kd.nstates)
    cy, dy = Cp[feedback_output:feedback_output + 1], float(Dp[feedback_output, 0])
    gain = 1.0 + float(Dk[0, 0]) * dy
    if abs(gain) < 1e-12:
        raise ValueError("algebraic loop 1 + D_K D_P = 0: the sampled loop is not well posed")
    # u = (Ck xk + Dk r - Dk cy x) / gain ; e = r - cy x - dy u
    dk = float(Dk[0, 0])
    u_x, u_xk, u_r = -dk * cy / gain, Ck / gain, np.array([[dk / gain]])
    e_x, e_xk, e_r = -cy - dy * u_x, -dy * u_xk, 1.0 - dy * u_r
    A = np.block([[Ap + Bp @ u_x, Bp @ u_xk], [Bk @ e_x, Ak + Bk @ e_xk]])
    B = np.vstack([Bp @ u_r, Bk @ e_r])
    C = np.vstack([np.hstack([u_x, u_xk]), np.hstack([Cp + Dp @ u_x, Dp @ u_xk])])
    D = np.vstack([u_r, Dp @ u_r])
    outputs = ["u"] + list(P.output_labels)
    cl = ct.ss(A, B, C, D, dt, inputs=["r"], outputs=outputs)
    rho = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    return DiscreteLoop(closed_loop=cl, dt=float(dt), delay_samples=int(delay_samples),
                        spectral_radius=rho)


# ----------------------------------------------------------------------------- weights
@dataclass(frozen=True)
class CoverWeight:
    """A weight ``W(s) = gain prod_i (s/z_i + 1)/(s/p_i + 1) N(s)`` from :func:`fit_cover_weight`.

    ``N(s) = (s^2 + 2 zeta_n w_n s + w_n^2) / (s^2 + 2 zeta_d w_n s + w_n^2)`` is the optional
    notch (1 without one).

    Attributes
    ----------
    W : control.StateSpace
        The weight (``order`` states, plus 2 with a notch; biproper).
    gain : float
        Low-frequency gain.
    zeros, poles : tuple of float
        Corner frequencies of the lead sections [rad/s].
    notch : tuple of float or None
        ``(w_n, zeta_n, zeta_d)`` of the notch.
    max_ratio : float
        ``max(bound / |W|)`` on the full grid (``<= 1 / margin``).
    objective : float
        Final value of the objective (``max |W| penalty``, or the mean ``log|W|``).
    """

    W: ct.StateSpace
    gain: float
    zeros: tuple[float, ...]
    poles: tuple[float, ...]
    notch: tuple[float, float, float] | None
    max_ratio: float
    objective: float

    @property
    def order(self) -> int:
        """Number of lead sections."""
        return len(self.zeros)


def _sections_magnitude(w: np.ndarray, zeros, poles) -> np.ndarray:
    mag = np.ones_like(w)
    for z, p in zip(zeros, poles):
        mag = mag * np.abs(1.0 + 1j * w / z) / np.abs(1.0 + 1j * w / p)
    return mag


def _notch_magnitude(w: np.ndarray, wn: float, zn: float, zd: float) -> np.ndarray:
    s = 1j * w
    return np.abs((s * s + 2 * zn * wn * s + wn * wn) / (s * s + 2 * zd * wn * s + wn * wn))


def _compress(w: np.ndarray, target: np.ndarray, penalty, bins: int):
    """Per log-frequency bin: the point of largest target and the point of largest penalty."""
    edges = np.linspace(math.log(w[0]), math.log(w[-1]), bins + 1)
    k = np.clip(np.searchsorted(edges, np.log(w), side="right") - 1, 0, bins - 1)
    keep = set()
    for b in np.unique(k):
        idx = np.flatnonzero(k == b)
        keep.add(int(idx[np.argmax(target[idx])]))
        if penalty is not None:
            keep.add(int(idx[np.argmax(penalty[idx])]))
    keep = np.array(sorted(keep))
    return w[keep], target[keep], None if penalty is None else penalty[keep]


def fit_cover_weight(omega, bound, order: int = 4, margin: float = 1.25, penalty=None,
                     notch: tuple[float, float] | None = None,
                     omega_max: float | None = None) -> CoverWeight:
    """A low-order weight ``|W(j w)| >= margin * bound(w)`` on a grid, as small as possible.

    For given corners the gain is the smallest that covers ``margin * bound`` at every grid
    point. The corners (and the notch depth) minimise ``max |W(j w)| penalty(w)`` if
    ``penalty`` is given (e.g. ``|T|`` of a loop: the weight that keeps ``||W T||_inf`` of
    the small-gain test, eq. 18, smallest), else the mean of ``log|W|``. The minimax has a
    local minimum per envelope peak, so a global search (differential evolution, fixed seed)
    runs on the per-bin maxima of 600 log-frequency bins; the gain is then set on the full
    grid. Coverage holds on the grid only: between grid points the bound is not checked.

    Parameters
    ----------
    omega : array_like
        Strictly increasing frequencies [rad/s], > 0.
    bound : array_like
        Magnitudes to cover (e.g. a multiplicative model-error envelope), >= 0, same shape.
    order : int
        Largest number of first-order lead sections ``(s/z + 1)/(s/p + 1)``, 1..8 (a section
        whose fitted corners coincide is dropped).
    margin : float
        Factor >= 1 above the bound.
    penalty : array_like, optional
        Non-negative weights of the minimax objective, shape of ``omega``.
    notch : (w_n, zeta_n), optional
        Add ``N(s)`` with zeros of natural frequency ``w_n`` [rad/s] and damping ``zeta_n``
        (e.g. a lightly damped mode of the nominal model, where a multiplicative error dips
        to 1); its pole damping ``zeta_d`` in ``[zeta_n, 1]`` is fitted.
    omega_max : float, optional
        Upper limit of every corner [rad/s] (default the last grid frequency).

    Returns
    -------
    CoverWeight

    Raises
    ------
    ValueError
        For a bad grid, a negative or non-finite bound or penalty, or parameters out of range.

    Examples
    --------
    >>> import numpy as np
    >>> w = np.logspace(-1, 3, 200)
    >>> cw = fit_cover_weight(w, 0.1 * np.abs(1 + 1j * w / 10.0), order=1, margin=1.0)
    >>> bool(cw.max_ratio <= 1.0 + 1e-12)
    True
    """
    w = np.asarray(omega, dtype=float)
    b = np.asarray(bound, dtype=float)
    if w.ndim != 1 or w.size < 2 or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise ValueError("omega must be a strictly increasing 1-D grid of frequencies > 0")
    if b.shape != w.shape or not np.all(np.isfinite(b)) or np.any(b < 0):
        raise ValueError("bound must be finite, >= 0 and have the shape of omega")
    check_int("order", order, 1, 8)
    check_real("margin", margin, 1.0, 1e6)
    w_top = w[-1] if omega_max is None else omega_max
    check_real("omega_max", w_top, w[0], math.inf)
    if penalty is not None:
        penalty = np.asarray(penalty, dtype=float)
        if penalty.shape != w.shape or not np.all(np.isfinite(penalty)) or np.any(penalty < 0):
            raise ValueError("penalty must be finite, >= 0 and have the shape of omega")
    if notch is not None:
        if len(notch) != 2:
            raise ValueError(f"notch = {notch!r} is out of range: allowed (w_n, zeta_n)")
        check_positive("notch[0]", notch[0])
        check_real("notch[1]", notch[1], 0.0, 1.0)
    target = margin * b
    # the search sees the data rounded to 6 digits (environment-independent), the final gain
    # covers the unrounded bound
    wc, tc, pc = _compress(w, target, penalty, 600)
    tc = np.asarray([float(f"{v:.6g}") for v in tc]) * (1 + 1e-6)
    if pc is not None:
        pc = np.asarray([float(f"{v:.6g}") for v in pc])
    n = order

    def shape(x, grid):
        z = np.exp(x[:n])
        p = np.minimum(np.maximum(np.exp(x[n:2 * n]), z), w_top)
        mag = _sections_magnitude(grid, z, p)
        zd = None
        if notch is not None:
            zd = float(np.clip(math.exp(x[2 * n]), notch[1], 1.0))
            mag = mag * _notch_magnitude(grid, notch[0], notch[1], zd)
        return mag, z, p, zd

    def cost(x):
        mag = shape(x, wc)[0]
        g = np.max(tc / mag)
        value = np.mean(np.log(g * mag))
        if pc is not None:   # minimax, the mean log magnitude as a tie-break (COVER_TIE_BREAK)
            value = np.log(np.max(g * mag * pc)) + COVER_TIE_BREAK * value
        # rounded to 10 digits so that last-bit differences of exp/log between numerical
        # environments do not change the comparisons of the search (and hence its path)
        return float(f"{value:.10g}")

    lo, hi = math.log(w[0]), math.log(w_top)
    bounds = [(lo, hi)] * (2 * n)
    if notch is not None:
        bounds.append((math.log(max(notch[1], 1e-6)), 0.0))
    res = differential_evolution(cost, bounds, seed=0, tol=1e-6, maxiter=300, popsize=15,
                                 polish=False)
    mag, z, p, zd = shape(res.x, w)
    g = float(np.max(target / mag))
    live = np.abs(np.log(p / z)) > 1e-9        # a section with z = p is 1: dropped
    z, p = z[live], p[live]
    W = ct.ss([], [], [], [[g]])
    for zi, pi in zip(z, p):
        W = ct.ss([[-pi]], [[pi]], [[1.0 - pi / zi]], [[pi / zi]]) * W   # (s/z + 1)/(s/p + 1)
    if notch is not None:
        wn, zn = notch
        W = ct.ss(ct.tf([1.0, 2 * zn * wn, wn * wn], [1.0, 2 * zd * wn, wn * wn])) * W
    objective = (float(np.max(g * mag * penalty)) if penalty is not None
                 else float(np.mean(np.log(g * mag))))
    return CoverWeight(W=W, gain=g, zeros=tuple(float(v) for v in z),
                       poles=tuple(float(v) for v in p),
                       notch=None if notch is None else (float(notch[0]), float(notch[1]), zd),
                       max_ratio=float(np.max(b / (g * mag))), objective=objective)


def row_gains(sys, omega) -> dict[str, np.ndarray]:
    """Per output row, ``sigma_max`` of that row of ``G(j w)`` (the 2-norm over the inputs).

    Shows which performance output sets an H-inf level at each frequency: the level of the
    stacked channel is at least the largest row gain.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system with labelled outputs.
    omega : array_like
        Frequencies [rad/s], >= 0.

    Returns
    -------
    dict
        ``{output_label: array of row gains}``.

    Raises
    ------
    ValueError
        For a bad grid.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> G = ct.ss([], [], [], [[3.0, 4.0]], outputs=["z"])
    >>> row_gains(G, [0.0, 1.0])["z"]
    array([5., 5.])
    """
    sys = _continuous_ss(sys, "sys")
    w = np.asarray(omega, dtype=float)
    if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("omega must be a 1-D array of finite frequencies >= 0")
    G = np.asarray(sys(1j * w, squeeze=False), dtype=complex)   # (ny, nu, nw)
    return {lab: np.sqrt(np.sum(np.abs(G[i]) ** 2, axis=0))
            for i, lab in enumerate(sys.output_labels)}
