"""Time-domain simulation of the tip-tracking loop of Xie & Yao, section 6 and Figs. 5-7.

The 1-DOF loop of Fig. 2 is closed around a beam model (the 2-mode design model or a truth
model with more flexible modes, :func:`paperlib.plant.truth_beam`) without sensor noise::

    r -> [F] -> r_f      e = r_f - p_tip      u = K e      u -> beam -> p_tip, w_tip

``F`` is an optional pre-filter (for instance ``W_r = W_f T_id``, the paper's "shaping filter
that transforms w_in to the desired trajectory r"); by default ``r_f = r`` and the set point
``r`` is a 1 m step, as in section 6 ("the desired tip trajectory is a set-point value of
p(L,t) = 1m"). The sign convention is the synthesis one: ``u = K y`` with ``y = e``.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import control as ct
import numpy as np
import scipy.linalg as sla

from .errors import IllConditionedModesError, UnstableLoopError
from .norms import is_stable, spectral_abscissa, transmission_zeros
from .plant import Reading, design_beam, truth_beam

__all__ = ["UnstableLoopError", "IllConditionedModesError", "closed_loop_tracking",
           "step_metrics", "simulate_step", "robustness_table", "ModalStep", "modal_step",
           "Settling", "settling_times", "Dipoles", "slow_dipoles", "dipole_prefilter",
           "SETTLING_BAND", "RESIDUAL_FRACTION", "MODAL_RTOL", "MAX_SAMPLES"]

#: Settling band, relative to the set point (2 %).
SETTLING_BAND = 0.02
#: Final fraction of the horizon over which the residual tip vibration is measured.
RESIDUAL_FRACTION = 0.2
#: Outputs of :func:`closed_loop_tracking`, in order.
OUTPUTS = ("u", "w_tip", "p_tip")


def _siso(sys, name: str) -> ct.StateSpace:
    sys = ct.ss(sys)
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError(f"{name} must be SISO, got {sys.ninputs} inputs and "
                         f"{sys.noutputs} outputs")
    return sys


def closed_loop_tracking(K, beam: ct.StateSpace, reference_filter=None) -> ct.StateSpace:
    """Closed loop ``r -> (u, w_tip, p_tip)`` of Fig. 2 with ``e = r - p_tip``, ``u = K e``.

    Parameters
    ----------
    K : control.StateSpace or TransferFunction
        SISO controller (``Design.K``), driven by the error e, output the base force u [N].
    beam : control.StateSpace
        Beam model with input ``u`` and outputs including ``p_tip`` and ``w_tip``
        (:func:`paperlib.beam.plant`, :func:`paperlib.plant.truth_beam`).
    reference_filter : SISO system, optional
        Pre-filter from the set point r to the reference actually tracked (e.g.
        :func:`paperlib.weights.W_r`). None (default): the step is applied to r directly.

    Returns
    -------
    control.StateSpace
        Input ``r`` [m]; outputs ``u`` [N], ``w_tip`` [m], ``p_tip`` [m].
    """
    missing = {"u"} - set(beam.input_labels) | ({"p_tip", "w_tip"} - set(beam.output_labels))
    if missing:
        raise ValueError(f"beam lacks signals {sorted(missing)} (inputs {beam.input_labels}, "
                         f"outputs {beam.output_labels})")
    Kss = _siso(K, "K")
    ctrl = ct.ss(Kss.A, Kss.B, Kss.C, Kss.D, inputs=["e"], outputs=["u"], name="K")
    plant = ct.ss(beam.A, beam.B, beam.C, beam.D, inputs=beam.input_labels,
                  outputs=beam.output_labels, name="beam")
    blocks = [plant, ctrl]
    ref = "r"
    if reference_filter is not None:
        F = _siso(reference_filter, "reference_filter")
        blocks.append(ct.ss(F.A, F.B, F.C, F.D, inputs=["r"], outputs=["r_f"], name="F"))
        ref = "r_f"
    blocks.append(ct.summing_junction(inputs=[ref, "-p_tip"], output="e", name="sum"))
    return ct.interconnect(blocks, inplist=["r"], outlist=list(OUTPUTS), inputs=["r"],
                           outputs=list(OUTPUTS), name="tracking", check_unused=False)


def step_metrics(t, y, u, w_tip, setpoint: float = 1.0, band: float = SETTLING_BAND) -> dict:
    """Step-response metrics of a tracking simulation.

    Parameters
    ----------
    t : array_like
        Increasing time grid [s].
    y : array_like
        Tracked output (tip position p(L,t)) [m].
    u : array_like
        Control force [N].
    w_tip : array_like
        Elastic tip deflection w(L,t) [m].
    setpoint : float
        Commanded value (non-zero).
    band : float
        Settling band relative to the set point, in (0, 1) (default 2 %).

    Returns
    -------
    dict
        ``overshoot`` [%] ``= 100 max(0, max(y / setpoint) - 1)``; ``undershoot`` [%]
        ``= 100 max(0, -min(y / setpoint))`` (the initial wrong-way motion of a
        non-minimum-phase output); ``settling_time`` [s]: first time after which
        ``|y - setpoint| <= band |setpoint|`` for the rest of the horizon (``inf`` if the last
        sample is outside the band); ``peak_force`` [N] ``= max |u|``; ``residual_vibration``
        [m] ``= max |w_tip|`` over the last 20 % of the horizon; ``final_value`` = last y.
    """
    t, y, u, w = (np.asarray(a, dtype=float).ravel() for a in (t, y, u, w_tip))
    if not (t.size == y.size == u.size == w.size) or t.size < 2:
        raise ValueError("t, y, u, w_tip must have the same length (>= 2)")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if setpoint == 0 or not math.isfinite(setpoint):
        raise ValueError(f"setpoint must be finite and non-zero, got {setpoint!r}")
    if not (isinstance(band, (int, float)) and 0.0 < band < 1.0):
        raise ValueError(f"band = {band!r} is out of range: allowed a real in (0, 1)")
    yn = y / setpoint
    outside = np.abs(yn - 1.0) > band
    if outside[-1]:
        settling = math.inf
    elif not outside.any():
        settling = float(t[0])
    else:
        settling = float(t[np.flatnonzero(outside)[-1] + 1])
    tail = t >= t[0] + (1.0 - RESIDUAL_FRACTION) * (t[-1] - t[0])
    return {
        "overshoot": float(100.0 * max(0.0, yn.max() - 1.0)),
        "undershoot": float(100.0 * max(0.0, -yn.min())),
        "settling_time": settling,
        "peak_force": float(np.max(np.abs(u))),
        "residual_vibration": float(np.max(np.abs(w[tail]))),
        "final_value": float(y[-1]),
    }


def simulate_step(K, beam: ct.StateSpace, t_final: float = 5.0, n: int = 5001,
                  setpoint: float = 1.0, reference_filter=None) -> tuple[np.ndarray, dict]:
    """Response of the loop of :func:`closed_loop_tracking` to a step of ``setpoint`` in r.

    Raises
    ------
    UnstableLoopError
        If the closed loop is not asymptotically stable (:func:`paperlib.norms.is_stable`);
        the message gives the spectral abscissa.

    Returns
    -------
    t : ndarray
        ``numpy.linspace(0, t_final, n)`` [s].
    outputs : dict
        ``{"u": ..., "w_tip": ..., "p_tip": ...}``, arrays of length n, zero initial state.
    """
    cl = closed_loop_tracking(K, beam, reference_filter)
    if not is_stable(cl):
        raise UnstableLoopError(f"closed loop with {beam.nstates}-state beam is unstable: "
                                f"spectral abscissa {spectral_abscissa(cl):.4g} rad/s")
    t = np.linspace(0.0, float(t_final), int(n))
    resp = ct.forced_response(cl, T=t, U=np.full(t.size, float(setpoint)))
    y = np.atleast_2d(resp.outputs)
    return t, {name: np.asarray(y[i], dtype=float) for i, name in enumerate(OUTPUTS)}


def robustness_table(K, reading: Reading, masses: Sequence[float] = (0, 0.125, 0.25, 0.375, 0.5),
                     n_modes_truth: int = 6, t_final: float = 5.0, n: int = 5001,
                     setpoint: float = 1.0) -> list[dict]:
    """Stability and step metrics of the fixed controller K across tip payloads.

    For each mass ``m`` the reading is copied with that payload; K is closed around the
    design model (``reading.n_modes`` flexible modes) and around the truth model
    (``n_modes_truth`` flexible modes) at that payload.

    Returns
    -------
    list of dict
        One row per mass: ``m``; ``stable_design``, ``abscissa_design``; ``stable_truth``,
        ``abscissa_truth`` (closed-loop spectral abscissa [rad/s]); and, if the truth loop is
        stable, the :func:`step_metrics` of the truth-model step response (else NaN).
    """
    if n_modes_truth < reading.n_modes:
        raise ValueError(f"n_modes_truth = {n_modes_truth} < design n_modes = {reading.n_modes}")
    keys = ("overshoot", "undershoot", "settling_time", "peak_force", "residual_vibration",
            "final_value")
    rows = []
    for m in masses:
        r = dataclasses.replace(reading, m=float(m))
        row: dict = {"m": float(m)}
        for tag, beam in (("design", design_beam(r)), ("truth", truth_beam(r, n_modes_truth))):
            cl = closed_loop_tracking(K, beam)
            row[f"stable_{tag}"] = is_stable(cl)
            row[f"abscissa_{tag}"] = spectral_abscissa(cl)
        if row["stable_truth"]:
            t, out = simulate_step(K, truth_beam(r, n_modes_truth), t_final, n, setpoint)
            row.update(step_metrics(t, out["p_tip"], out["u"], out["w_tip"], setpoint))
        else:
            row.update({k: math.nan for k in keys})
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------
# Settling over an unbounded horizon, and the slow dipole (notebook 06)

#: Relative tolerance of the modal expansion's self-checks (initial value and slope).
MODAL_RTOL = 1e-8
#: Largest grid :func:`settling_times` evaluates (samples); a longer certified horizon at the
#: requested step is refused rather than allocated.
MAX_SAMPLES = 50_000_000
#: Samples per block when the modal sum is evaluated (bounds the memory to ~ block x modes).
_BLOCK = 65_536


@dataclasses.dataclass(frozen=True)
class ModalStep:
    """Step response of one output, ``y(t) = steady + sum_i a_i exp(lam_i t)`` for t >= 0.

    Attributes
    ----------
    setpoint : float
        Size of the step [m].
    steady : float
        ``y(inf)`` [m].
    poles : numpy.ndarray
        Closed-loop eigenvalues ``lam_i`` [rad/s] (all in the open left half plane).
    amplitudes : numpy.ndarray
        Their amplitudes ``a_i`` [m] (complex; conjugate pairs for complex poles).
    """

    setpoint: float
    steady: float
    poles: np.ndarray
    amplitudes: np.ndarray

    def __call__(self, t) -> np.ndarray:
        """``y(t)`` [m] at the times ``t`` [s] (array_like, >= 0)."""
        t = np.asarray(t, dtype=float)
        flat = t.ravel()
        out = np.empty(flat.size)
        for k in range(0, flat.size, _BLOCK):
            tt = flat[k:k + _BLOCK]
            out[k:k + _BLOCK] = np.real(np.exp(np.multiply.outer(tt, self.poles))
                                        @ self.amplitudes)
        return self.steady + out.reshape(t.shape)

    def slow_part(self, t, w_max: float) -> np.ndarray:
        """``sum a_i exp(lam_i t)`` over the modes with ``|lam_i| < w_max`` [rad/s] only, at
        the times ``t`` [s]: the tail a slow dipole leaves, without the flexible modes'
        ringing."""
        slow = np.abs(self.poles) < w_max
        part = ModalStep(self.setpoint, 0.0, self.poles[slow], self.amplitudes[slow])
        return part(t)

    def envelope(self, t) -> np.ndarray:
        """``sum_i |a_i| exp(Re(lam_i) t)`` [m]: non-increasing in t and, by the triangle
        inequality, a bound of ``|y(tau) - steady|`` for every ``tau >= t``."""
        t = np.asarray(t, dtype=float)
        return np.exp(np.multiply.outer(t, self.poles.real)) @ np.abs(self.amplitudes)


@dataclasses.dataclass(frozen=True)
class Settling:
    """Settling into a band, over a horizon long enough to be final.

    Attributes
    ----------
    band : float
        Band relative to the set point.
    time : float
        First grid time after the last sample outside the band [s] (0 if none is;
        ``inf`` if the steady state itself is outside the band).
    certified_after : float
        From this time on ``|steady - setpoint| + envelope(t) <= band |setpoint|`` (see
        :meth:`ModalStep.envelope`): no later exit is possible, so ``time`` does not depend
        on the horizon [s]. ``time <= certified_after + step`` (the last sample outside is
        at or before ``certified_after``).
    step : float
        Grid step [s]: ``time`` is resolved to it.
    """

    band: float
    time: float
    certified_after: float
    step: float


def _output_index(sys: ct.StateSpace, output: str | int) -> int:
    if isinstance(output, str):
        if output not in sys.output_labels:
            raise ValueError(f"output = {output!r} is not an output of the loop "
                             f"(outputs {sys.output_labels})")
        return sys.output_labels.index(output)
    if not (isinstance(output, (int, np.integer)) and 0 <= output < sys.noutputs):
        raise ValueError(f"output = {output!r} is out of range: allowed an output label or "
                         f"an integer in [0, {sys.noutputs})")
    return int(output)


def modal_step(cl, output: str | int = "p_tip", setpoint: float = 1.0) -> ModalStep:
    """Modal expansion of the response of ``output`` to a step of ``setpoint`` (zero state).

    With ``x(t) = (exp(A t) - I) A^-1 B r`` and ``A = V diag(lam) V^-1``:
    ``a = (C V) o (V^-1 A^-1 B) r`` and ``steady = (D - C A^-1 B) r``. The expansion is
    checked against the response computed directly with the matrix exponential at t = 0,
    at the fastest pole's and at the slowest pole's time constant, to :data:`MODAL_RTOL`
    of the response's scale ``|steady| + |r| + |D r|`` (a nearly defective eigenvalue gives
    huge cancelling amplitudes and fails it).

    Parameters
    ----------
    cl : control.StateSpace
        Stable single-input loop (e.g. :func:`closed_loop_tracking`).
    output : str or int
        Output label or index (default the tip position ``"p_tip"``).
    setpoint : float
        Step size, finite and non-zero.

    Returns
    -------
    ModalStep

    Raises
    ------
    ValueError
        More than one input, an unknown output, or a bad set point.
    UnstableLoopError
        The loop is not asymptotically stable.
    IllConditionedModesError
        The eigenvector basis is too ill-conditioned for the expansion to pass its checks.

    Examples
    --------
    >>> import control as ct
    >>> ms = modal_step(ct.ss([[-2.0]], [[2.0]], [[1.0]], [[0.0]]), output=0)
    >>> round(float(ms(1.0)), 6), round(float(ms.steady), 6)
    (0.864665, 1.0)
    """
    sys = ct.ss(cl)
    if sys.ninputs != 1:
        raise ValueError(f"cl must have one input, got {sys.ninputs}")
    idx = _output_index(sys, output)
    if not (isinstance(setpoint, (int, float)) and math.isfinite(setpoint) and setpoint != 0):
        raise ValueError(f"setpoint = {setpoint!r} is out of range: allowed finite, non-zero")
    if not is_stable(sys):
        raise UnstableLoopError(f"the loop is unstable: spectral abscissa "
                                f"{spectral_abscissa(sys):.4g} rad/s")
    A, B, C, D = (np.asarray(getattr(sys, k), dtype=float) for k in "ABCD")
    lam, V = np.linalg.eig(A)
    g = np.linalg.solve(A, B[:, 0])
    a = (C[idx] @ V) * np.linalg.solve(V, g) * setpoint
    steady = float((D[idx, 0] - C[idx] @ g) * setpoint)
    ms = ModalStep(float(setpoint), steady, lam, a)
    scale = abs(steady) + abs(setpoint) + abs(D[idx, 0] * setpoint)
    for t in (0.0, 1.0 / float(np.max(np.abs(lam))), 1.0 / float(np.min(-lam.real))):
        want = (C[idx] @ (sla.expm(A * t) @ g - g) + D[idx, 0]) * setpoint
        err = abs(float(ms(t)) - want)
        if not err <= MODAL_RTOL * scale:
            raise IllConditionedModesError(
                f"modal expansion off by {err:.3g} at t = {t:.4g} s (allowed {MODAL_RTOL:g} x "
                f"{scale:.3g}); largest amplitude {np.max(np.abs(a)):.3g}")
    return ms


def _certified_time(ms: ModalStep, target: float) -> float:
    """Smallest t (to 1e-9 relative) with ``|steady - setpoint| + envelope(t) <= target``."""
    slack = target - abs(ms.steady - ms.setpoint)
    if float(ms.envelope(0.0)) <= slack:
        return 0.0
    hi = 1.0 / float(np.min(-ms.poles.real))
    while float(ms.envelope(hi)) > slack:
        hi *= 2.0
    lo = 0.0
    while hi - lo > 1e-9 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if float(ms.envelope(mid)) <= slack else (mid, hi)
    return hi


def _last_exit(ms: ModalStep, target: float, horizon: float, dt: float) -> float:
    """First grid time after the last sample in [0, horizon] with |y - setpoint| > target.

    Blocks are scanned from the end. In each, the modes whose envelope at the block's start
    sums to at most 1e-3 target are dropped; their sum ``r`` bounds what they add, so a
    sample is inside if the kept modes give at most ``target - r``, outside if they give more
    than ``target + r``; only a block with a sample in between is evaluated in full.
    """
    n = int(math.ceil(horizon / dt)) + 1
    contrib_rate, size = ms.poles.real, np.abs(ms.amplitudes)
    for end in range(n, 0, -_BLOCK):
        k = np.arange(max(end - _BLOCK, 0), end)
        t = k * dt
        contrib = size * np.exp(contrib_rate * t[0])
        order = np.argsort(contrib)
        dropped = order[np.cumsum(contrib[order]) <= 1e-3 * target]
        rest = float(np.sum(contrib[dropped]))
        kept = np.setdiff1d(np.arange(ms.poles.size), dropped)
        part = ModalStep(ms.setpoint, ms.steady, ms.poles[kept], ms.amplitudes[kept])
        err = np.abs(part(t) - ms.setpoint)
        if np.any((err > target - rest) & (err <= target + rest)):
            err = np.abs(ms(t) - ms.setpoint)
        outside = np.flatnonzero(err > target)
        if outside.size:
            return float((k[outside[-1]] + 1) * dt)
    return 0.0


def settling_times(ms: ModalStep, bands: Sequence[float] = (SETTLING_BAND,),
                   dt: float = 1e-3) -> tuple[Settling, ...]:
    """Settling times into each band, final whatever the horizon.

    For each band the response is sampled at ``k dt`` up to the time after which its
    envelope (:meth:`ModalStep.envelope`) keeps it inside the band for ever, and the last
    sample outside is found: unlike :func:`step_metrics` over a fixed horizon, a slow tail
    that leaves the band after the horizon cannot be missed.

    Parameters
    ----------
    ms : ModalStep
        From :func:`modal_step`.
    bands : sequence of float
        Bands relative to the set point, each in (0, 1).
    dt : float
        Grid step [s], > 0 (default 1 ms); the times are resolved to it.

    Returns
    -------
    tuple of Settling
        One per band, in the order given.

    Raises
    ------
    ValueError
        A band outside (0, 1), a bad ``dt``, or a certified horizon longer than
        :data:`MAX_SAMPLES` steps of ``dt``.

    Examples
    --------
    >>> import control as ct
    >>> ms = modal_step(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), output=0)
    >>> s = settling_times(ms, (0.02,))[0]       # exp(-t) = 0.02 at t = 3.912 s
    >>> round(s.time, 6), round(s.certified_after, 3)
    (3.913, 3.912)
    """
    for band in bands:
        if not (isinstance(band, (int, float)) and 0.0 < band < 1.0):
            raise ValueError(f"band = {band!r} is out of range: allowed a real in (0, 1)")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} is out of range: allowed finite > 0")
    out = []
    for band in bands:
        target = band * abs(ms.setpoint)
        if abs(ms.steady - ms.setpoint) >= target:
            out.append(Settling(float(band), math.inf, math.inf, float(dt)))
            continue
        horizon = _certified_time(ms, target)
        if horizon / dt > MAX_SAMPLES:
            raise ValueError(f"dt = {dt!r} is too small for the certified horizon "
                             f"{horizon:.4g} s: allowed dt >= {horizon / MAX_SAMPLES:.3g} s")
        out.append(Settling(float(band), _last_exit(ms, target, horizon, dt), horizon,
                            float(dt)))
    return tuple(out)


@dataclasses.dataclass(frozen=True)
class Dipoles:
    """Slow closed-loop poles and the zeros of the same channel next to them.

    Attributes
    ----------
    poles, zeros : numpy.ndarray
        Paired: ``zeros[i]`` is the zero nearest ``poles[i]`` [rad/s].
    amplitudes : numpy.ndarray
        The poles' amplitudes in the step response (:func:`modal_step`) [m].
    """

    poles: np.ndarray
    zeros: np.ndarray
    amplitudes: np.ndarray


def slow_dipoles(cl, output: str | int = "p_tip", w_max: float = 0.1,
                 setpoint: float = 1.0, zeros=None) -> Dipoles:
    """Closed-loop poles with ``|lam| < w_max`` and their nearest zeros of input -> output.

    Parameters
    ----------
    cl : control.StateSpace
        Stable single-input loop.
    output : str or int
        Output label or index.
    w_max : float
        Largest pole magnitude counted as slow [rad/s], > 0.
    setpoint : float
        Step size for the amplitudes.
    zeros : array_like, optional
        Candidate zeros [rad/s]; default: the zeros of input -> output, polished
        (:func:`paperlib.norms.transmission_zeros`). The pencil zeros alone were off by
        1.3e-5 relative at the beam loop's slow dipole (against the polished ones and K's
        own), and a cancelling pre-filter inherits such an error as a residue.

    Returns
    -------
    Dipoles
        Empty arrays if no pole is slower than ``w_max``.

    Raises
    ------
    ValueError, UnstableLoopError, IllConditionedModesError
        As :func:`modal_step`, or a bad ``w_max``, or a slow pole with no zero left to pair.

    Examples
    --------
    >>> import control as ct
    >>> cl = ct.ss(ct.tf([1.0, 0.011], [1.0, 0.01]) * ct.tf([1.0], [1.0, 1.0]))
    >>> d = slow_dipoles(cl, output=0)
    >>> round(complex(d.poles[0]).real, 6), round(complex(d.zeros[0]).real, 6)
    (-0.01, -0.011)
    """
    if not (isinstance(w_max, (int, float)) and math.isfinite(w_max) and w_max > 0):
        raise ValueError(f"w_max = {w_max!r} is out of range: allowed finite > 0")
    ms = modal_step(cl, output, setpoint)
    sys = ct.ss(cl)
    if zeros is None:
        zeros = transmission_zeros(sys[_output_index(sys, output), 0])
    zeros = list(np.atleast_1d(np.asarray(zeros, dtype=complex)))
    slow = np.flatnonzero(np.abs(ms.poles) < w_max)
    pz = []
    for i in slow[np.argsort(np.abs(ms.poles[slow]))]:
        if not zeros:
            raise ValueError(f"slow pole {ms.poles[i]:.4g} has no zero left to pair with")
        j = int(np.argmin(np.abs(np.asarray(zeros) - ms.poles[i])))
        pz.append((ms.poles[i], zeros.pop(j), ms.amplitudes[i]))
    p, z, a = (np.array([x[k] for x in pz], dtype=complex) for k in range(3))
    return Dipoles(p, z, a)


def dipole_prefilter(dipoles: Dipoles) -> ct.StateSpace:
    """Reference pre-filter ``F(s) = k prod (s - p_i) / (s - z_i)``, ``F(0) = 1``.

    In series with the set point it cancels the dipoles of :func:`slow_dipoles` in the
    response r -> output (its zeros on the slow poles, its poles on the zeros next to them);
    the feedback loop is untouched. It only cancels what it was built from: the slow poles
    move with the plant (payload) and with the controller.

    Raises
    ------
    ValueError
        No dipole, a zero in the closed right half plane (F would be unstable), or a set of
        poles/zeros that is not closed under conjugation.

    Examples
    --------
    >>> import numpy as np
    >>> F = dipole_prefilter(Dipoles(np.array([-0.01]), np.array([-0.011]), np.array([0.1])))
    >>> round(float(np.real(F.dcgain())), 12), F.nstates
    (1.0, 1)
    """
    if dipoles.poles.size == 0:
        raise ValueError("dipoles is empty: no slow pole to cancel")
    if np.any(dipoles.zeros.real >= 0):
        raise ValueError(f"a dipole zero is not in the open left half plane "
                         f"({dipoles.zeros}): the pre-filter would be unstable")
    num, den = np.poly(dipoles.poles), np.poly(dipoles.zeros)
    for name, c in (("poles", num), ("zeros", den)):
        if np.max(np.abs(c.imag)) > 1e-9 * np.max(np.abs(c)):
            raise ValueError(f"the dipoles' {name} are not closed under conjugation")
    num, den = num.real, den.real
    return ct.ss(ct.tf(num * den[-1] / num[-1], den))
