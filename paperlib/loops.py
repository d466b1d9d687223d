"""Loop transfer functions of the 1-DOF tracking loop of Fig. 2 (paper eq. 18-21).

The synthesis engine returns ``K`` with ``u = K y`` and the measurement is the error
``y = e = r - (p_tip + n)`` (python-control ``lft`` sign convention, see
:mod:`paperlib.plant`). The loop gain is therefore ``L = P_nom K`` (negative feedback of
``p_tip`` through ``e``) and

    S = 1 / (1 + L),    K S,    T = L / (1 + L) = 1 - S,

the functions that the weights ``W_s``, ``W_u`` and ``W_T`` bound in eq. (18)-(20).
"""
from __future__ import annotations

from collections.abc import Iterable

import control
import numpy as np

from .weights import frequency_response

__all__ = ["sensitivities"]


def _siso(sys, name: str, output: str, input: str) -> control.LTI:
    """The ``output <- input`` channel of ``sys`` if it has those names, else ``sys`` if SISO."""
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise TypeError(f"{name} must be a control.StateSpace or TransferFunction, "
                        f"got {type(sys).__name__}")
    if output in sys.output_labels and input in sys.input_labels:
        return sys[output, input]
    if sys.ninputs == 1 and sys.noutputs == 1:
        return sys
    raise ValueError(f"{name} has {sys.ninputs} inputs and {sys.noutputs} outputs and no "
                     f"'{input}' -> '{output}' channel: a single-loop (SISO) system is required")


def sensitivities(beam_or_P_nom, K, omega: Iterable[float]) -> dict[str, np.ndarray]:
    """``|S|``, ``|KS|``, ``|T|`` of the loop ``L = P_nom K`` on the grid ``omega`` [rad/s].

    Parameters
    ----------
    beam_or_P_nom : control.StateSpace or control.TransferFunction
        The beam of :func:`paperlib.plant.design_beam` (its ``u -> p_tip`` channel is used)
        or any SISO nominal plant.
    K : control.StateSpace or control.TransferFunction
        SISO controller with ``u = K y``, ``y = e = r - p_tip - n`` (a 2-measurement
        controller of the "tip_and_base" reading is not a single loop: ValueError).
    omega : array_like
        Frequencies [rad/s], >= 0.

    Returns
    -------
    dict
        ``{"omega", "S", "KS", "T"}``: the grid and the magnitudes (real arrays).
        ``S`` is ``1 / (1 + L)``, ``T`` is ``L / (1 + L)``.

    Raises
    ------
    ValueError
        If ``L`` is not finite on the grid (a pole of ``P_nom`` or ``K`` on it, e.g.
        omega = 0 with the beam's rigid-body mode) or a system is not SISO.
    """
    omega = np.asarray(omega, dtype=float)
    P = _siso(beam_or_P_nom, "beam_or_P_nom", "p_tip", "u")
    Kc = _siso(K, "K", "u", "y")
    p = frequency_response(P, omega)
    k = frequency_response(Kc, omega)
    L = p * k
    if not np.all(np.isfinite(L)):
        bad = omega[~np.isfinite(L)]
        raise ValueError(f"the loop gain P_nom K has a pole on the grid (omega = {bad[0]!r}): "
                         "leave poles out of the frequency grid")
    S = 1.0 / (1.0 + L)
    KS = k * S
    T = L * S
    return {"omega": omega, "S": np.abs(S), "KS": np.abs(KS), "T": np.abs(T)}
