"""Generalized plant of Xie & Yao, Figs. 2-3 and eq. (18)-(23), and the "reading" of the paper.

Fig. 2 (control synthesis block diagram) wires the blocks::

    w_in -> W_r -> r        e = r - (p_tip + n)          u = K y
    u -> P_nom -> p_tip     z_s = W_s e   z_u = W_u u     z_T = W_T p_tip

and Fig. 3 / eq. (22)-(23) put it in the standard form ``P`` with inputs ``[w; u]`` and outputs
``[z_1; z_2; y]``, ``z_1 = [z_s; z_u; z_T]`` (H-inf) and ``z_2 = [z_s; z_u]`` (H2), both driven by
the same w. With ``S = 1 / (1 + P_nom K)`` and ``T = 1 - S`` the closed loop realises
(python-control sign convention ``u = K y``, ``y = e``):

==============  ===========================  ==========================================
channel         measured error (default)     true error (``z_s_error="true"``)
==============  ===========================  ==========================================
w_in -> z_s     ``W_s S W_r``  (eq. 19)       ``W_s S W_r``
n -> z_s        ``-W_s S``     (eq. 21)       ``+W_s T``
d_out -> z_s    ``-W_s S``                    ``-W_s S``
w_in -> z_u     ``W_u K S W_r`` (eq. 20)      same
n -> z_u        ``-W_u K S``                  same
w_in -> z_T     ``W_T T W_r``                 same
n, d_out -> z_T ``-W_T T``      (eq. 18)      same
==============  ===========================  ==========================================

``z_T`` weights the *nominal* plant output ``p_tip = P_nom u``: the input of the output
multiplicative uncertainty ``P = (1 + W_T Delta) P_nom`` of eq. (18), so that the map from any
signal entering at the plant output (n, d_out) to z_T is ``-W_T T``.

Everything the paper leaves open is an explicit field of :class:`Reading`; :data:`LEDGER` lists
the assumptions with the text that motivates each (printed by notebook 07).

Numerics
--------
The realization matters for the LMI solver: a companion-form realization (``ss(tf(...))``)
of ``W_T`` has entries of size ``600^2 = 3.6e5`` and makes the SDP unsolvable. Every
weight with states is therefore put in balanced coordinates
(``control.balred(W, W.nstates, method="truncate")`` -- a full-order "reduction", i.e. a pure
similarity transformation; :func:`balanced_weight` checks its frequency response against the
original) and the beam is kept in its physical coordinates from :func:`paperlib.beam.plant`.
The interconnection is built by :func:`control.interconnect` from those named blocks.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import control as ct
import numpy as np

from . import weights as wts
from .beam import FORMS, BeamParams
from .beam import plant as beam_plant

__all__ = [
    "INPUTS", "Z_INF", "Z_2", "Assumption", "LEDGER", "Reading", "GeneralizedPlant",
    "balanced_weight", "design_beam", "truth_beam", "generalized_plant", "regularized",
]

#: Exogenous inputs a reading may include, in the order they appear in ``P``'s inputs.
INPUTS: tuple[str, ...] = ("w_in", "n", "d_out")
#: Output labels of the H-inf channel z_1 (eq. 23).
Z_INF: tuple[str, ...] = ("z_s", "z_u", "z_T")
#: Output labels of the H2 channel z_2 (eq. 23): duplicates of z_s, z_u.
Z_2: tuple[str, ...] = ("z2_s", "z2_u")

#: Controller feedthrough modes (:attr:`Reading.controller_feedthrough`).
FEEDTHROUGH_MODES: tuple[str, ...] = ("free", "zero_with_h2", "zero")
#: Channel input layouts (:attr:`Reading.channel_inputs`).
CHANNEL_LAYOUTS: tuple[str, ...] = ("shared", "separate")

_CHOICES: dict[str, tuple] = {
    "char_eq": FORMS,
    "z_s_error": ("measured", "true"),
    "measure": ("tip", "tip_and_base"),
    "gammas_are": ("bounds", "achieved"),
    "controller_feedthrough": FEEDTHROUGH_MODES,
    "channel_inputs": CHANNEL_LAYOUTS,
}

#: Relative tolerance of the balanced-realization check in :func:`balanced_weight`.
BALANCE_RTOL = 1e-10
#: The same for a weight passed to :func:`generalized_plant` (``weights=``): a fitted
#: weight with corners over six decades balances to ~4e-6 relative (harmless in a weight).
OVERRIDE_BALANCE_RTOL = 1e-5


# ----------------------------------------------------------------------------- ledger
@dataclass(frozen=True)
class Assumption:
    """One unstated or ambiguous choice of the paper (a row of :data:`LEDGER`).

    Attributes
    ----------
    field : str
        Name of the :class:`Reading` field.
    paper : str
        The paper's text (with section / equation) that motivates the choice.
    options : str
        Allowed values.
    default : str
        Default value.
    why : str
        Why the default was chosen.
    """

    field: str
    paper: str
    options: str
    default: str
    why: str


LEDGER: tuple[Assumption, ...] = (
    Assumption("m", "Table 1: 'Payload at the tip m: 0 till 0.5kg'; sec. 2: 'the payload is "
               "attached on the tip'", "float in [0, 0.5] kg", "0.25",
               "No nominal payload is stated; the mid-range value is the design point closest "
               "to both ends of the Table-1 range and makes the characteristic-equation choice "
               "matter (it is moot at m = 0). Searched later."),
    Assumption("zeta", "Sec. 2: 'The flexible beam is lightly damped', xi_i << 1 (eq. 17)",
               "float in [0, 1)", "0.005", "No value is given; 0.5 % is typical of an aluminium "
               "strip and is the BeamParams default."),
    Assumption("char_eq", "Characteristic equation after eq. (7): "
               "'1 + cos b cosh b + m/(rho L)(cos b sinh b - sin b cosh b) = 0'",
               "'corrected' | 'printed'", "'corrected'",
               "The printed equation lacks the factor beta on the mass term and does not follow "
               "from the tip condition (6) (see paperlib.beam)."),
    Assumption("n_modes", "Sec. 6: 'one rigid mode and two flexible modes'", "int >= 1", "2",
               "Stated by the paper for the design model."),
    Assumption("inputs", "Sec. 3: eq. (19)-(20) from w_in, eq. (21) from n; after eq. (22): "
               "'w ... including the input disturbance w_in, output disturbance w_out and the "
               "sensor noise n'", "non-empty subset of ('w_in', 'n', 'd_out')", "('w_in', 'n')",
               "Eq. (19)-(21) name exactly these two; w_out appears only in the text after "
               "eq. (22) and in no norm condition."),
    Assumption("z_s_error", "Fig. 2: e is 'the error signal', z_s = W_s e; eq. (21) "
               "'min ||W_s 1/(1 + P_nom K)||_2' from n", "'measured' | 'true'", "'measured'",
               "Only with e = r - (p_tip + n) is the map n -> z_s equal to -W_s S, so that "
               "eq. (21) holds literally; with the true error it is +W_s T."),
    Assumption("measure", "Sec. 2: 'one position sensor at the base and the displacement sensor "
               "at the tip'; Fig. 2: K is driven by e", "'tip' | 'tip_and_base'", "'tip'",
               "Fig. 2 and eq. (18)-(21) are SISO in e (non-collocated tip tracking)."),
    Assumption("h2_input_scale", "Sec. 6: 'alpha is linearly searched from 0.1 to 10', "
               "optimum alpha = 0.7", "float > 0", "1.0",
               "Unit-variance white noise (sec. 3: 'n is a realization of a unit variance "
               "white noise process'); no other normalisation is stated."),
    Assumption("h2_strictly_proper", "Lemma 1 (eq. 31) requires D_2c = 0; with e measured "
               "W_s S from n has the feedthrough W_s(inf) = 0.09",
               "None (automatic) | True | False", "None",
               "Automatic: True exactly when the H2 rows have a feedthrough no controller can "
               "cancel (the true H2 norm is then infinite), else False."),
    Assumption("gammas_are", "Remark 2: 'the optimal values of gamma_1 and gamma_2 are the "
               "upper bound of the H-inf and H2 norm'", "'bounds' | 'achieved'", "'bounds'",
               "Sec. 6 reports the optimisation's gammas, which Remark 2 calls upper bounds."),
    Assumption("W_s_gain", "Sec. 6: 'W_s = 0.09 (s^2+10s+25)/((s+0.01)(s+10)) with gain "
               "adjustment'", "float > 0", "0.09", "Section-6 value."),
    Assumption("W_T_gain", "Sec. 6: 'W_T = 0.5 (s^2+60s+864)/(s^2+1200s+600^2)'", "float > 0",
               "0.5", "Section-6 value."),
    Assumption("W_u_gain", "Sec. 6: 'W_u(s) = 0.001'", "float > 0", "0.001",
               "Section-6 value."),
    Assumption("sigma_n", "Sec. 3: 'the sensor noise n is a realization of a unit variance "
               "white noise process'; Fig. 2 adds n to the measured output with no scale",
               "float > 0", "1.0",
               "n enters as sigma_n n; unit variance is stated, the sensor's units are not "
               "(1 m of noise on a 1 m set point). With the measured error, n -> z_s has the "
               "feedthrough -W_s(inf) sigma_n, so gamma1 >= W_s(inf) sigma_n in a channel "
               "that sees n."),
    Assumption("controller_feedthrough", "Eq. (24): K with D_k; Lemma 1 (eq. 31): "
               "'D_2c = 0'; ref. [8] (LMI Control Toolbox) solved the mixed problem",
               "'free' | 'zero_with_h2' | 'zero'", "'free'",
               "The paper prints D_k, so it is free. 'zero_with_h2': D_k = 0 in the designs "
               "with an H2 channel (H2 alone, mixed, scaled), as a toolbox run imposing "
               "D_2c = 0 does once z_u = W_u u is in z_2 (n -> z_u is -W_u D_k); "
               "'zero': strictly proper in every design."),
    Assumption("channel_inputs", "Eq. (19)-(20): H-inf 'from input disturbance w_in'; "
               "eq. (21): H2 'from the sensor noise n'; eq. (22): one w for z_1 and z_2",
               "'shared' | 'separate'", "'shared'",
               "Eq. (22) and the text after eq. (24) ('H-inf robust stability from w to z_1 "
               "and the H2 performance from w to z_2') share w; 'separate' takes eq. (19)-(21) "
               "literally: the H-inf channel from w_in (and d_out), the H2 channel from n."),
    Assumption("decay_rate", "Not in the paper (sec. 6 asks for 'fast and oscillation free "
               "tip tracking' and states no pole region)", "float in [0, 0.01) rad/s",
               "0.005",
               "Ours, a regularization: every closed-loop pole Re s <= -decay_rate. Without "
               "it the LMI infimum is approached by loops whose slow closed-loop pair drifts "
               "toward the origin as the solver goes on, so the design is where the solver "
               "stopped (tests/benchmark_drift.py) and differs between machines. Half of "
               "W_s's pole 0.01, which no controller moves (the allowed range ends there); "
               "a time constant of 200 s, invisible in the paper's 5 s responses."),
)


# ----------------------------------------------------------------------------- validation
def _bad(name: str, value: Any, allowed: str) -> ValueError:
    return ValueError(f"Reading.{name} = {value!r} is not allowed: expected {allowed}")


def _real(name: str, value: Any, allowed: str, ok) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise _bad(name, value, allowed)
    v = float(value)
    if not (math.isfinite(v) and ok(v)):
        raise _bad(name, value, allowed)
    return v


# ----------------------------------------------------------------------------- reading
@dataclass(frozen=True)
class Reading:
    """One reading of the paper's unstated or ambiguous choices (see :data:`LEDGER`).

    Parameters
    ----------
    m : float
        Tip payload [kg], ``0 <= m <= 0.5`` (Table 1: "0 till 0.5kg"). Default 0.25: the paper
        gives no nominal value; the middle of the range is closest to both extremes and makes
        ``char_eq`` matter (the two equations coincide at ``m = 0``). Searched later.
    zeta : float
        Modal damping ratio of every clamped-mass mode, ``0 <= zeta < 1`` (sec. 2: "lightly
        damped", eq. 17 ``xi_i << 1``; no value given). Default 0.005.
    char_eq : {"corrected", "printed"}
        Characteristic equation after eq. (7): derived from the tip condition (6), or as
        printed (missing factor beta on the mass term). Default "corrected".
    n_modes : int
        Flexible modes of the design model, >= 1 (sec. 6: "one rigid mode and two flexible
        modes"). Default 2.
    inputs : tuple of str
        Exogenous inputs w, a non-empty subset of ``("w_in", "n", "d_out")``, stored in that
        canonical order (it is the order of ``P``'s inputs). ``w_in`` enters through ``W_r``
        into ``r`` (eq. 19-20); ``n`` is sensor noise added to the measured tip position
        (eq. 21); ``d_out`` is an output disturbance added to ``p_tip`` (it changes the true
        output; "output disturbance w_out" after eq. 22). Default ``("w_in", "n")``: eq.
        (19)-(21) name both.
    z_s_error : {"measured", "true"}
        ``z_s = W_s e`` with the measured error ``e = r - (p_tip + n)`` (then eq. 21's
        ``W_s S`` from n holds literally, up to sign), or with the true tracking error
        ``r - p_tip`` (n -> z_s is then ``W_s T``). Default "measured".
    measure : {"tip", "tip_and_base"}
        Measurement ``y = e`` only (non-collocated tip tracking, Fig. 2), or
        ``y = [e; y_base]`` (sec. 2 mentions a base position sensor; noise-free unless
        :func:`regularized` adds some). Default "tip".
    h2_input_scale : float
        ``c > 0``: every exogenous input enters the plant as ``c w`` (sec. 3: n is "unit
        variance white noise", i.e. ``c = 1``). Scaling the input of the H2 condition by ``c``
        maps its Lyapunov matrix ``P_2`` to ``c^2 P_2`` (Lemma 1, eq. 31: congruence with
        ``diag(c I, I)``), so with ``P_2 = alpha P_inf`` (eq. 40-41) the scale ``alpha`` of the
        paper's search "from 0.1 to 10" only means something after a normalisation of the H2
        input relative to the H-inf one. Note: because eq. (22) drives z_1 and z_2 by the same
        w, this field scales both channels alike (gamma_1, gamma_2 -> c gamma_1, c gamma_2,
        ``P_2, P_inf -> c^2 P_2, c^2 P_inf``), which leaves the optimal alpha unchanged; a
        scaling of the H2 input alone is exactly the synthesis' ``lyapunov_scale`` (alpha ->
        c^2 alpha) and cannot be expressed in a shared-w plant. Default 1.0.
    h2_strictly_proper : bool or None
        Whether the H2 value is Lemma 1 without ``D_2c = 0``, i.e. the H2 norm of the strictly
        proper part of the closed loop. Needed when the H2 rows have a feedthrough that no
        controller can remove (default reading: n -> z_s has ``-W_s(inf) = -0.09``, so the true
        H2 norm is infinite whatever K). None (default): automatic, ``self.h2_feedthrough()``;
        see :attr:`h2_strictly_proper_resolved`.
    gammas_are : {"bounds", "achieved"}
        Whether the paper's reported gammas are the LMI bounds or achieved norms (Remark 2:
        "the optimal values of gamma_1 and gamma_2 are the upper bound"). Affects only the
        comparison with the paper. Default "bounds".
    W_s_gain, W_T_gain, W_u_gain : float
        Gains of ``W_s`` (0.09), ``W_T`` (high-frequency gain 0.5) and ``W_u`` (0.001), sec. 6;
        > 0.
    sigma_n : float
        Sensor-noise intensity, > 0 [m]: n enters the measured tip position as
        ``sigma_n n`` with n unit-variance white noise (sec. 3). With the measured error the
        map n -> z_s has the feedthrough ``-W_s(inf) sigma_n``, a floor
        ``gamma1 >= W_s(inf) sigma_n`` of any H-inf channel that sees n. Default 1.0.
    controller_feedthrough : {"free", "zero_with_h2", "zero"}
        Controller feedthrough D_k (eq. 24): free; 0 in the designs with an H2 channel (H2
        alone, mixed, scaled Lyapunov: what a solver imposing Lemma 1's ``D_2c = 0`` with
        ``z_u = W_u u`` in z_2 forces); 0 in every design. See :meth:`dk_zero`.
        Default "free".
    channel_inputs : {"shared", "separate"}
        Both channels driven by the same w (eq. 22, default), or separately as eq. (19)-(21)
        say: the H-inf channel by w_in (and d_out if present), the H2 channel by n
        (:meth:`GeneralizedPlant.channel_columns`). "separate" needs both w_in and n in
        ``inputs``.
    decay_rate : float
        Closed-loop decay-rate floor of every design [rad/s], in [0, 0.01): all closed-loop
        poles satisfy Re s <= -decay_rate (the engine's option of that name). Not in the
        paper: a regularization that makes the designs a function of the problem (see the
        :data:`LEDGER` row). Below W_s's pole (``paperlib.weights.W_S_POLE``), a mode of
        the weight that no controller moves. Default 0.005.

    Raises
    ------
    ValueError
        Naming the field and its allowed values or range.
    """

    m: float = 0.25
    zeta: float = 0.005
    char_eq: str = "corrected"
    n_modes: int = 2
    inputs: tuple[str, ...] = ("w_in", "n")
    z_s_error: str = "measured"
    measure: str = "tip"
    h2_input_scale: float = 1.0
    h2_strictly_proper: bool | None = None
    gammas_are: str = "bounds"
    W_s_gain: float = 0.09
    W_T_gain: float = 0.5
    W_u_gain: float = 0.001
    sigma_n: float = 1.0
    controller_feedthrough: str = "free"
    channel_inputs: str = "shared"
    decay_rate: float = 0.005

    def __post_init__(self) -> None:
        put = functools.partial(object.__setattr__, self)
        put("m", _real("m", self.m, "a real number in [0, 0.5] [kg] (Table 1)",
                       lambda v: 0.0 <= v <= 0.5))
        put("zeta", _real("zeta", self.zeta, "a real number in [0, 1)", lambda v: 0.0 <= v < 1.0))
        for name, allowed in _CHOICES.items():
            if not isinstance(getattr(self, name), str) or getattr(self, name) not in allowed:
                raise _bad(name, getattr(self, name), f"one of {allowed}")
        n = self.n_modes
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise _bad("n_modes", n, "an integer >= 1")
        put("n_modes", int(n))
        inp = self.inputs
        allowed_inputs = f"a non-empty subset of {INPUTS} without repeats"
        if isinstance(inp, str) or not isinstance(inp, (tuple, list)):
            raise _bad("inputs", inp, allowed_inputs)
        if not inp or len(set(inp)) != len(inp) or any(x not in INPUTS for x in inp):
            raise _bad("inputs", inp, allowed_inputs)
        put("inputs", tuple(x for x in INPUTS if x in inp))
        put("h2_input_scale", _real("h2_input_scale", self.h2_input_scale,
                                    "a finite real number > 0", lambda v: v > 0.0))
        if self.h2_strictly_proper is not None and not isinstance(self.h2_strictly_proper,
                                                                  (bool, np.bool_)):
            raise _bad("h2_strictly_proper", self.h2_strictly_proper, "None, True or False")
        if self.h2_strictly_proper is not None:
            put("h2_strictly_proper", bool(self.h2_strictly_proper))
        for name in ("W_s_gain", "W_T_gain", "W_u_gain", "sigma_n"):
            put(name, _real(name, getattr(self, name), "a finite real number > 0",
                            lambda v: v > 0.0))
        put("decay_rate", _real("decay_rate", self.decay_rate,
                                f"a real number in [0, {wts.W_S_POLE:g}) [rad/s] (below W_s's "
                                "pole, which no controller moves)",
                                lambda v: 0.0 <= v < wts.W_S_POLE))
        if self.channel_inputs == "separate" and not {"w_in", "n"} <= set(self.inputs):
            raise _bad("channel_inputs", self.channel_inputs,
                       "'shared' unless inputs contain both 'w_in' (H-inf channel, eq. 19-20) "
                       "and 'n' (H2 channel, eq. 21)")

    # -- derived -------------------------------------------------------------------------
    def dk_zero(self, has_h2: bool) -> bool:
        """Whether a design of this reading is strictly proper (D_k = 0).

        ``has_h2``: the design has an H2 channel (H2 alone, mixed, scaled Lyapunov).

        Examples
        --------
        >>> Reading(controller_feedthrough="zero_with_h2").dk_zero(has_h2=False)
        False
        """
        mode = self.controller_feedthrough
        return mode == "zero" or (mode == "zero_with_h2" and has_h2)

    @property
    def beam_params(self) -> BeamParams:
        """Table-1 beam with this reading's tip mass and damping."""
        return BeamParams(m=self.m, zeta=self.zeta)

    def h2_feedthrough(self) -> bool:
        """True iff the built plant's H2 rows have a feedthrough no controller can cancel.

        Computed from :func:`generalized_plant`: the closed-loop feedthrough on z_2 is
        ``D11_2 + D12_2 Dk D21``; it can be made zero by some ``Dk`` iff
        ``D12_2 D12_2^+ D11_2 D21^+ D21 = D11_2``. When ``D12_2 = 0`` on a row (z_s: the beam
        is strictly proper) this is just "D11 nonzero on that row". Default reading: D(n -> z_s)
        = -W_s(inf) = -0.09, so True; ``z_s_error="true"`` without ``d_out``: False.
        """
        return _h2_feedthrough(self)

    @property
    def h2_strictly_proper_resolved(self) -> bool:
        """``h2_strictly_proper`` with None replaced by :meth:`h2_feedthrough`."""
        if self.h2_strictly_proper is None:
            return self.h2_feedthrough()
        return self.h2_strictly_proper

    def describe(self) -> dict[str, Any]:
        """JSON-ready dict of every field plus the resolved H2 options (for results.json)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        out["h2_feedthrough"] = self.h2_feedthrough()
        out["h2_strictly_proper_resolved"] = self.h2_strictly_proper_resolved
        return out


@functools.lru_cache(maxsize=128)
def _h2_feedthrough(reading: Reading) -> bool:
    gp = generalized_plant(reading)
    return gp.h2_feedthrough


# ----------------------------------------------------------------------------- blocks
def balanced_weight(W: ct.StateSpace, rtol: float = BALANCE_RTOL) -> ct.StateSpace:
    """``W`` in balanced coordinates, same transfer function, same signal names.

    ``control.balred(W, W.nstates, method="truncate")`` keeps every state, so it is a
    similarity transformation to balanced coordinates. The frequency response is checked on
    a log grid from 1e-4 to 1e5 rad/s (relative error <= ``rtol``). Static weights are
    returned unchanged.

    Raises
    ------
    ValueError
        If the balanced realization does not reproduce ``W`` to ``rtol``.
    """
    if W.nstates == 0:
        return W
    Wb = ct.balred(W, W.nstates, method="truncate")
    omega = np.logspace(-4, 5, 91)
    g0 = np.asarray(W(1j * omega), dtype=complex).reshape(-1)
    g1 = np.asarray(Wb(1j * omega), dtype=complex).reshape(-1)
    err = float(np.max(np.abs(g1 - g0) / np.maximum(np.abs(g0), np.finfo(float).tiny)))
    if not err <= rtol:
        raise ValueError(f"balanced realization of {W.name} is off by {err:.3g} (> {rtol:g})")
    return ct.ss(Wb.A, Wb.B, Wb.C, Wb.D, inputs=W.input_labels, outputs=W.output_labels,
                 states=[f"xb{i}" for i in range(Wb.nstates)], name=W.name)


def design_beam(reading: Reading) -> ct.StateSpace:
    """Design model ``P_nom``: :func:`paperlib.beam.plant` with ``reading.n_modes`` modes.

    Physical coordinates ``[y, q_1..q_n, y_dot, q_dot...]``, input 'u', outputs 'p_tip',
    'w_tip', 'y_base'.
    """
    return beam_plant(reading.beam_params, reading.n_modes, reading.char_eq)


def truth_beam(reading: Reading, n_modes: int = 8) -> ct.StateSpace:
    """The same beam with more modes (default 8), for simulations ("real structure")."""
    return beam_plant(reading.beam_params, n_modes, reading.char_eq)


#: Weights that :func:`generalized_plant` lets a caller replace (``weights=``); W_r shapes the
#: reference and is part of the problem statement, so it is not among them.
OVERRIDABLE_WEIGHTS = ("W_s", "W_u", "W_T")


def _weights(reading: Reading, e_signal: str,
             overrides: dict[str, Any] | None = None) -> dict[str, ct.StateSpace]:
    W = {
        "W_r": balanced_weight(wts.W_r(inputs="w_in_c", outputs="r")),
        "W_s": balanced_weight(wts.W_s(gain=reading.W_s_gain, inputs=e_signal, outputs="z_s")),
        "W_u": wts.W_u(gain=reading.W_u_gain, inputs="u", outputs="z_u"),
        "W_T": balanced_weight(wts.W_T(gain=reading.W_T_gain, inputs="p_tip", outputs="z_T")),
    }
    for name, sys in (overrides or {}).items():
        if name not in OVERRIDABLE_WEIGHTS:
            raise ValueError(f"weights key {name!r} is not allowed: expected one of "
                             f"{', '.join(map(repr, OVERRIDABLE_WEIGHTS))}")
        wts.check_weight(sys, name)
        Wo = ct.ss(sys)
        if Wo.ninputs != 1 or Wo.noutputs != 1:
            raise ValueError(f"weights[{name!r}] must be SISO")
        Wo = ct.ss(Wo.A, Wo.B, Wo.C, Wo.D, inputs=W[name].input_labels,
                   outputs=W[name].output_labels, name=name)
        W[name] = balanced_weight(Wo, rtol=OVERRIDE_BALANCE_RTOL)
    return W


# ----------------------------------------------------------------------------- plant
@dataclass(frozen=True)
class GeneralizedPlant:
    """Generalized plant of Fig. 3 / eq. (22)-(23) for one :class:`Reading`.

    Attributes
    ----------
    P : control.StateSpace
        Mixed plant, inputs ``[w..., u]``, outputs ``[z_s, z_u, z_T, z2_s, z2_u, y...]``
        (MATLAB ``h2hinfsyn`` layout: z_inf = first 3 rows, z_2 = next ``nz2`` rows).
    P_hinf : control.StateSpace
        Outputs ``[z_s, z_u, z_T, y...]`` (H-inf problem, eq. 26).
    P_h2 : control.StateSpace
        Outputs ``[z_s, z_u, y...]`` (H2 problem, eq. 25).
    beam : control.StateSpace
        Design model ``P_nom`` used (u -> p_tip, w_tip, y_base).
    reading : Reading
    weights : dict
        The (balanced) weight blocks used, by name.
    shift : float
        Rigid-body shift applied by :func:`regularized` (0 for the paper's plant).
    added_noise : tuple of str
        Noise inputs added by :func:`regularized` (empty for the paper's plant).
    """

    P: ct.StateSpace
    P_hinf: ct.StateSpace
    P_h2: ct.StateSpace
    beam: ct.StateSpace
    reading: Reading
    weights: dict = field(repr=False)
    shift: float = 0.0
    added_noise: tuple[str, ...] = ()

    nz_inf = 3
    nz2 = 2
    ncon = 1

    @property
    def decay_rate(self) -> float:
        """The reading's closed-loop decay-rate floor [rad/s], passed to every design."""
        return self.reading.decay_rate

    @property
    def nmeas(self) -> int:
        """Number of measurements (1 for "tip", 2 for "tip_and_base")."""
        return 1 if self.reading.measure == "tip" else 2

    @property
    def w(self) -> tuple[str, ...]:
        """Exogenous input labels of ``P`` (``reading.inputs`` plus any added noise)."""
        return tuple(self.P.input_labels[:-self.ncon])

    @property
    def nw(self) -> int:
        return len(self.w)

    @property
    def y(self) -> tuple[str, ...]:
        """Measurement output labels."""
        return tuple(self.P.output_labels[-self.nmeas:])

    def partition(self, P: ct.StateSpace | None = None) -> dict[str, np.ndarray]:
        """Blocks ``A, B1, B2, C1, C2, D11, D12, D21, D22`` of ``P`` (default: the mixed one)."""
        P = self.P if P is None else P
        nw, ny = self.nw, self.nmeas
        A, B, C, D = (np.asarray(x) for x in (P.A, P.B, P.C, P.D))
        return {"A": A, "B1": B[:, :nw], "B2": B[:, nw:], "C1": C[:-ny], "C2": C[-ny:],
                "D11": D[:-ny, :nw], "D12": D[:-ny, nw:], "D21": D[-ny:, :nw],
                "D22": D[-ny:, nw:]}

    def closed_loop(self, K, which: str = "P") -> ct.StateSpace:
        """``lft`` of ``P`` (``which="P"``), ``P_hinf`` or ``P_h2`` with ``u = K y``, w/z labels kept.

        ``K`` is a StateSpace/TransferFunction or a static gain (array_like), ``nmeas`` inputs
        and ``ncon`` outputs. :meth:`control.StateSpace.lft` drops signal names; they are put
        back (inputs ``self.w``, outputs the z rows of the chosen plant).
        """
        if which not in ("P", "P_hinf", "P_h2"):
            raise ValueError(f"which = {which!r} is not allowed: expected 'P', 'P_hinf' or 'P_h2'")
        plant = getattr(self, which)
        if not isinstance(K, (ct.StateSpace, ct.TransferFunction)):
            K = ct.ss([], [], [], np.atleast_2d(np.asarray(K, dtype=float)))
        cl = plant.lft(ct.ss(K))
        z = list(plant.output_labels[:-self.nmeas])
        return ct.ss(cl.A, cl.B, np.asarray(cl.C)[:len(z)], np.asarray(cl.D)[:len(z)],
                     inputs=list(self.w), outputs=z, name=f"{which}_cl")

    @property
    def channel_columns(self) -> tuple[tuple[int, ...] | None, tuple[int, ...] | None]:
        """(w_inf, w2): columns of w driving the H-inf and the H2 channel; (None, None) = all.

        For ``channel_inputs="separate"`` (eq. 19-21): the H2 channel is driven by n, the
        H-inf channel by every other input (w_in, d_out); noise added by
        :func:`regularized` drives both.
        """
        if self.reading.channel_inputs == "shared":
            return None, None
        w = self.w
        w2 = tuple(i for i, s in enumerate(w) if s != "w_in" and s != "d_out")
        w_inf = tuple(i for i, s in enumerate(w) if s != "n")
        return w_inf, w2

    def channel_plant(self, which: str) -> ct.StateSpace:
        """``P_hinf`` or ``P_h2`` restricted to its channel's inputs (then u).

        With shared inputs this is the plant itself; with separate inputs the single-objective
        designs (eq. 25, 26) see only their channel's w (eq. 19-21).
        """
        if which not in ("P_hinf", "P_h2"):
            raise ValueError(f"which = {which!r} is not allowed: expected 'P_hinf' or 'P_h2'")
        plant = getattr(self, which)
        cols = self.channel_columns[0 if which == "P_hinf" else 1]
        if cols is None:
            return plant
        keep = list(cols) + list(range(self.nw, self.nw + self.ncon))
        return plant[list(range(plant.noutputs)), keep]

    @property
    def h2_feedthrough(self) -> bool:
        """True iff ``D11_2 + D12_2 Dk D21 != 0`` for every ``Dk`` (see Reading.h2_feedthrough),
        on the H2 channel's input columns."""
        blk = self.partition()
        rows = slice(self.nz_inf, self.nz_inf + self.nz2)
        cols = self.channel_columns[1]
        cols = slice(None) if cols is None else list(cols)
        D11, D12, D21 = blk["D11"][rows][:, cols], blk["D12"][rows], blk["D21"][:, cols]
        reach = D12 @ np.linalg.pinv(D12) @ D11 @ np.linalg.pinv(D21) @ D21
        scale = max(1.0, float(np.max(np.abs(D11))))
        return bool(np.max(np.abs(D11 - reach)) > 1e-12 * scale)

    @property
    def h2_strictly_proper(self) -> bool:
        """The reading's choice, None resolved from this plant's :attr:`h2_feedthrough`."""
        if self.reading.h2_strictly_proper is None:
            return self.h2_feedthrough
        return self.reading.h2_strictly_proper


def _build(reading: Reading, beam: ct.StateSpace, reg_noise: float = 0.0,
           shift: float = 0.0, weights: dict[str, Any] | None = None) -> GeneralizedPlant:
    """Interconnect the blocks; ``reg_noise > 0`` adds noise inputs where a measurement has none."""
    c = reading.h2_input_scale
    measured = reading.z_s_error == "measured"
    inputs = list(reading.inputs)
    added: list[str] = []
    if reg_noise > 0.0 and "n" not in inputs:
        added.append("n_reg")
    if reg_noise > 0.0 and reading.measure == "tip_and_base":
        added.append("n_base_reg")
    w_all = inputs + added
    blocks: list[ct.StateSpace] = [beam]
    # exogenous inputs enter through static scalings: c for the paper's w, reg_noise for the
    # regularisation noise (names "<w>_c" inside the interconnection)
    for name in w_all:
        gain = reg_noise if name in added else (c * reading.sigma_n if name == "n" else c)
        blocks.append(ct.ss([], [], [], [[gain]], inputs=name, outputs=f"{name}_c",
                            name=f"scale_{name}"))
    W = _weights(reading, "e" if measured else "e_true", weights)
    if "w_in" in inputs:
        blocks.append(W["W_r"])
    blocks += [W["W_s"], W["W_u"], W["W_T"]]
    # true output p = p_tip (+ d_out), measured tip position p_meas = p (+ n)
    p_true = ["p_tip"] + (["d_out_c"] if "d_out" in inputs else [])
    blocks.append(ct.summing_junction(inputs=p_true, output="p_true", name="sum_p_true"))
    tip_noise = [f"{x}_c" for x in ("n", "n_reg") if x in w_all]
    blocks.append(ct.summing_junction(inputs=["p_true"] + tip_noise, output="p_meas",
                                      name="sum_p_meas"))
    ref = ["r"] if "w_in" in inputs else []
    blocks.append(ct.summing_junction(inputs=ref + ["-p_meas"], output="e", name="sum_e"))
    if not measured:
        blocks.append(ct.summing_junction(inputs=ref + ["-p_true"], output="e_true",
                                          name="sum_e_true"))
    if reading.measure == "tip":
        y_sig, y_lab = ["e"], ["y"]
    else:
        base_noise = ["n_base_reg_c"] if "n_base_reg" in added else []
        blocks.append(ct.summing_junction(inputs=["y_base"] + base_noise, output="y_b",
                                          name="sum_y_b"))
        y_sig, y_lab = ["e", "y_b"], ["y_e", "y_b"]
    inplist = w_all + ["u"]

    def make(z_sig: list[str], z_lab: list[str], name: str) -> ct.StateSpace:
        return ct.interconnect(blocks, inplist=inplist, inputs=inplist,
                               outlist=z_sig + y_sig, outputs=z_lab + y_lab,
                               name=name, check_unused=False)

    P = make(["z_s", "z_u", "z_T", "z_s", "z_u"], list(Z_INF + Z_2), "P")
    P_hinf = make(["z_s", "z_u", "z_T"], list(Z_INF), "P_hinf")
    P_h2 = make(["z_s", "z_u"], ["z_s", "z_u"], "P_h2")
    return GeneralizedPlant(P=P, P_hinf=P_hinf, P_h2=P_h2, beam=beam, reading=reading,
                            weights=W, shift=shift, added_noise=tuple(added))


def generalized_plant(reading: Reading | None = None,
                      weights: dict[str, Any] | None = None) -> GeneralizedPlant:
    """The generalized plant of Figs. 2-3 / eq. (22)-(23) for ``reading`` (default Reading()).

    States: the beam's (named ``beam_y, beam_q1, ...``) then the weights' (``W_r_xb0``, ...).
    For the default reading: 6 beam + 3 W_r + 2 W_s + 2 W_T = 13 states.

    ``weights`` optionally replaces ``W_s``, ``W_u`` and/or ``W_T`` (keys
    :data:`OVERRIDABLE_WEIGHTS`; stable, proper SISO systems,
    :func:`paperlib.weights.check_weight`) for design variants, e.g. a ``W_T`` refitted to a
    payload range, a high-pass ``W_u`` (notebook 09) or a ``W_s`` with its pole moved
    (notebook 06).

    Raises
    ------
    TypeError
        If ``reading`` is not a Reading.
    ValueError
        If a ``weights`` key is not in :data:`OVERRIDABLE_WEIGHTS` or a weight is not stable, proper and SISO.
    """
    reading = Reading() if reading is None else reading
    if not isinstance(reading, Reading):
        raise TypeError(f"reading must be a Reading, got {type(reading).__name__}")
    return _build(reading, design_beam(reading), weights=weights)


def _shifted(sys: ct.StateSpace, shift: float, prefix: str | None = None) -> ct.StateSpace:
    """``A -> A - shift I`` on all states (prefix None) or on states named ``prefix*``."""
    labels = list(sys.state_labels)
    mask = np.array([prefix is None or s.startswith(prefix) for s in labels], dtype=float)
    return ct.ss(np.asarray(sys.A) - shift * np.diag(mask), sys.B, sys.C, sys.D,
                 inputs=sys.input_labels, outputs=sys.output_labels, states=labels,
                 name=sys.name)


def regularized(gp_or_P: GeneralizedPlant | ct.StateSpace, shift: float = 1e-4,
                noise: float = 1e-3, nmeas: int = 1, ncon: int = 1):
    """Regular version of a generalized plant, for python-control's Riccati ``hinfsyn``/``h2syn``.

    Those need (i) no poles of ``A`` on the imaginary axis reachable/observable through the
    problem (the rigid-body double integrator of the beam violates it) and (ii) ``D21`` of
    full row rank. This helper

    - shifts the beam states by ``A -> A - shift I`` (the double integrator goes to
      ``-shift``, the flexible poles move left by ``shift``); only states named by the beam
      (``beam_*``) are touched, names are kept;
    - adds a small sensor-noise input ``noise * n_reg`` where a measurement has no noise:
      on the tip measurement if w lacks ``n`` (it enters where n would, in ``p_meas``), and
      ``noise * n_base_reg`` on the base measurement for ``measure="tip_and_base"``.

    Parameters
    ----------
    gp_or_P : GeneralizedPlant or control.StateSpace
        A GeneralizedPlant is rebuilt (returned as a GeneralizedPlant with ``shift`` and
        ``added_noise`` recorded). A bare StateSpace (inputs [w; u], outputs [z; y]) gets the
        shift on its ``beam_*`` states and, if ``D21`` is row-rank deficient, noise inputs
        ``n_reg[i]`` (before u) adding ``noise`` to every measurement ``y_i``.
    shift, noise : float
        > 0 and >= 0.
    nmeas, ncon : int
        Only for a bare StateSpace: number of measurements and controls.
    """
    shift = float(shift)
    noise = float(noise)
    if not (math.isfinite(shift) and shift > 0.0):
        raise ValueError(f"shift = {shift!r} is not allowed: expected a finite real number > 0")
    if not (math.isfinite(noise) and noise >= 0.0):
        raise ValueError(f"noise = {noise!r} is not allowed: expected a finite real number >= 0")
    if isinstance(gp_or_P, GeneralizedPlant):
        gp = gp_or_P
        return _build(gp.reading, _shifted(gp.beam, shift), reg_noise=noise, shift=shift)
    if not isinstance(gp_or_P, ct.StateSpace):
        raise TypeError(f"expected a GeneralizedPlant or StateSpace, got {type(gp_or_P).__name__}")
    P = _shifted(gp_or_P, shift, prefix="beam_")
    nw = P.ninputs - ncon
    D21 = np.asarray(P.D)[-nmeas:, :nw]
    if noise == 0.0 or np.linalg.matrix_rank(D21) == nmeas:
        return P
    y_lab = list(P.output_labels[-nmeas:])
    z_lab = list(P.output_labels[:-nmeas])
    inner = ct.ss(P.A, P.B, P.C, P.D, inputs=P.input_labels,
                  outputs=z_lab + [f"{s}_clean" for s in y_lab], states=P.state_labels,
                  name=P.name)
    nreg = [f"n_reg[{i}]" for i in range(nmeas)]
    blocks = [inner]
    for i, s in enumerate(y_lab):
        blocks.append(ct.ss([], [], [], [[noise]], inputs=nreg[i], outputs=f"{nreg[i]}_c",
                            name=f"scale_n_reg{i}"))
        blocks.append(ct.summing_junction(inputs=[f"{s}_clean", f"{nreg[i]}_c"], output=s,
                                          name=f"sum_{i}"))
    w_lab = list(P.input_labels[:nw])
    u_lab = list(P.input_labels[nw:])
    inplist = w_lab + nreg + u_lab
    out = ct.interconnect(blocks, inplist=inplist, inputs=inplist, outlist=z_lab + y_lab,
                          outputs=z_lab + y_lab, check_unused=False)
    # the inner plant is the only block with states: keep its state names unprefixed
    return ct.ss(out.A, out.B, out.C, out.D, inputs=inplist, outputs=z_lab + y_lab,
                 states=list(P.state_labels), name=f"{P.name}_reg")
