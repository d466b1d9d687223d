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

from .norms import is_stable, spectral_abscissa
from .plant import Reading, design_beam, truth_beam

__all__ = ["UnstableLoopError", "closed_loop_tracking", "step_metrics", "simulate_step",
           "robustness_table", "SETTLING_BAND", "RESIDUAL_FRACTION"]

#: Settling band, relative to the set point (2 %).
SETTLING_BAND = 0.02
#: Final fraction of the horizon over which the residual tip vibration is measured.
RESIDUAL_FRACTION = 0.2
#: Outputs of :func:`closed_loop_tracking`, in order.
OUTPUTS = ("u", "w_tip", "p_tip")


class UnstableLoopError(RuntimeError):
    """The closed loop to be simulated is not asymptotically stable."""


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
