"""Public synthesis functions (paper sections 4-5): H-inf, H2, mixed and scaled-Lyapunov."""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..validate import check_columns as _check_columns
from ..validate import check_int as _check_int
from ..validate import check_positive as _check_positive
from .engine import Synthesizer
from ..errors import SynthesisError
from .options import MIN_WEIGHT, SynthesisOptions
from .preprocess import _as_statespace, _Spec
from .records import Design

__all__ = ["hinfsyn_lmi", "h2syn_lmi", "h2hinfsyn_lmi"]


def _options(options: SynthesisOptions | None, overrides: dict) -> SynthesisOptions:
    """``options`` (default SynthesisOptions()) with the keyword ``overrides`` applied.

    Raises
    ------
    TypeError
        ``options`` is not a SynthesisOptions, or an override is not one of its fields.
    """
    if options is None:
        options = SynthesisOptions()
    if not isinstance(options, SynthesisOptions):
        raise TypeError(f"options must be a SynthesisOptions, got {type(options).__name__}")
    names = {f.name for f in dataclasses.fields(SynthesisOptions)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise TypeError(f"unknown synthesis option(s) {unknown}; allowed: {sorted(names)}")
    return dataclasses.replace(options, **overrides) if overrides else options


def _owner(synthesizer: Synthesizer | None) -> Synthesizer:
    if synthesizer is None:
        return Synthesizer()
    if not isinstance(synthesizer, Synthesizer):
        raise TypeError(f"synthesizer must be a Synthesizer, got {type(synthesizer).__name__}")
    return synthesizer


def hinfsyn_lmi(P: Any, nmeas: int, ncon: int, *, options: SynthesisOptions | None = None,
                synthesizer: Synthesizer | None = None, **overrides: Any) -> Design:
    """Minimise the H-inf norm from w to z (paper eq. 26, LMI of Lemma 2, eq. 32).

    Parameters
    ----------
    P : control.StateSpace or control.TransferFunction
        Generalized plant, inputs [w; u], outputs [z; y].
    nmeas, ncon : int
        Number of measurements y (last outputs) and controls u (last inputs).
    options : SynthesisOptions, optional
        Numerical options (default ``SynthesisOptions()``).
    synthesizer : Synthesizer, optional
        Keeps compiled problems and probes for re-use over a series of designs; a fresh
        one by default.
    **overrides
        Fields of :class:`SynthesisOptions` that replace those of ``options``.

    Returns
    -------
    Design
        Verified controller; ``gamma1_bound`` certified, ``gamma1`` achieved,
        ``info.certificate`` the optimum's primal and dual objective.

    Raises
    ------
    ValueError, TypeError
        Bad plant, dimensions or options (before any solve).
    SynthesisError
        Subclasses of :class:`paperlib.errors.SynthesisError` with the failed stage's status.

    Examples
    --------
    >>> d = hinfsyn_lmi(P, nmeas=1, ncon=1)                            # doctest: +SKIP
    >>> d.gamma1 <= d.gamma1_bound * (1 + 1e-3)                        # doctest: +SKIP
    True
    """
    opts = _options(options, overrides)
    nz = _as_statespace(P).noutputs - nmeas
    return _owner(synthesizer).design(P, nmeas, ncon, _Spec(nz_inf=nz, nz2=0, c_mu=1.0,
                                                            c_nu=0.0), opts)


def h2syn_lmi(P: Any, nmeas: int, ncon: int, h2_strictly_proper: bool = False, *,
              options: SynthesisOptions | None = None, synthesizer: Synthesizer | None = None,
              **overrides: Any) -> Design:
    """Minimise the H2 norm from w to z (paper eq. 25, LMI of Lemma 1, eq. 31).

    Parameters
    ----------
    P, nmeas, ncon, options, synthesizer, **overrides
        As in :func:`hinfsyn_lmi`.
    h2_strictly_proper : bool
        Drop Lemma 1's condition D_2c = 0: the LMI then bounds the H2 norm of the strictly
        proper part of the closed loop (the true H2 norm is infinite when D_2c != 0).

    Returns
    -------
    Design
        ``gamma2_bound`` certified, ``gamma2`` achieved.

    Raises
    ------
    ValueError, TypeError, SynthesisError
        As in :func:`hinfsyn_lmi`; InfeasibleError (status "h2_infinite") when a
        feedthrough makes every H2 norm infinite.

    Examples
    --------
    >>> d = h2syn_lmi(P, nmeas=1, ncon=1)                              # doctest: +SKIP
    """
    opts = _options(options, overrides)
    nz = _as_statespace(P).noutputs - nmeas
    spec = _Spec(nz_inf=0, nz2=nz, c_mu=0.0, c_nu=1.0, h2_strictly_proper=h2_strictly_proper)
    return _owner(synthesizer).design(P, nmeas, ncon, spec, opts)


def h2hinfsyn_lmi(P: Any, nmeas: int, ncon: int, nz2: int,
                  weights: tuple[float, float] = (0.5, 0.5), lyapunov_scale: float = 1.0,
                  hinf_max: float | None = None, h2_strictly_proper: bool = False, *,
                  w_inf: Any = None, w2: Any = None,
                  options: SynthesisOptions | None = None,
                  synthesizer: Synthesizer | None = None, **overrides: Any) -> Design:
    """Mixed H2/H-inf synthesis (paper eq. 29/34 with eq. 33, or eq. 40-41).

    P has inputs [w; u] and outputs [z_inf; z_2; y] (MATLAB ``h2hinfsyn`` layout): the last
    ``nz2`` rows of z are the H2 channel, the others the H-inf channel, both driven by the same
    w (eq. 22) unless ``w_inf`` / ``w2`` select separate input columns per channel (eq. 19-21:
    H-inf from w_in, H2 from n). Objective ``alpha1 gamma1^2 + alpha2 gamma2^2`` with ``weights = (alpha1,
    alpha2)``, alpha1, alpha2 >= 0, alpha1 + alpha2 = 1 (eq. 34), over one Lyapunov matrix
    (``lyapunov_scale = 1``, eq. 33) or ``P2 = lyapunov_scale * P_inf`` (eq. 40-41). With
    ``hinf_max`` the constrained form of eq. (28): minimise gamma2 subject to
    gamma1 <= hinf_max (``weights`` is then ignored; gamma1^2 keeps a weight of
    :data:`~paperlib.synthesis.options.MIN_WEIGHT` so that, when the cap does not bind, its
    level does not drift up to the cap inside the solver).

    Parameters
    ----------
    P, nmeas, ncon, options, synthesizer, **overrides
        As in :func:`hinfsyn_lmi`.
    nz2 : int
        Rows of z in the H2 channel (1 .. nz - 1).
    weights : (float, float)
        (alpha1, alpha2) of eq. (34).
    lyapunov_scale : float
        alpha of eq. (40) (> 0).
    hinf_max : float or None
        H-inf cap of the constrained form (> 0).
    h2_strictly_proper : bool
        As in :func:`h2syn_lmi`.
    w_inf, w2 : sequence of int, optional
        Columns of w (0-based, among the ``nw`` exogenous inputs) that drive the H-inf and
        the H2 channel; None: all of w (the shared-w layout of eq. 22, the default). Each
        channel's LMI then uses only those columns of B1, D11 and D21 (SGC 1997 handles
        different inputs directly; the H2 Lyapunov LMI is implied by the H-inf one only when
        the H2 columns are among the H-inf columns and alpha >= 1), and the verification
        computes each achieved norm over the same columns.

    Returns
    -------
    Design
        Verified controller with both bounds and both achieved norms.

    Raises
    ------
    ValueError, TypeError, SynthesisError
        As in :func:`hinfsyn_lmi`; InfeasibleError (status "hinf_max_below_optimum") for a
        cap below the H-inf optimum.

    Examples
    --------
    >>> d = h2hinfsyn_lmi(P, 1, 1, nz2=2, weights=(0.6, 0.4))          # doctest: +SKIP
    """
    opts = _options(options, overrides)
    Pss = _as_statespace(P)
    _check_int("nmeas", nmeas, 1, Pss.noutputs - 1)
    nz = Pss.noutputs - nmeas
    _check_int("nz2", nz2, 1, nz - 1)
    a1, a2 = _check_weights(weights)
    _check_positive("lyapunov_scale", lyapunov_scale)
    nw = Pss.ninputs - ncon
    cols = dict(w_inf=_check_columns("w_inf", w_inf, nw), w2=_check_columns("w2", w2, nw))
    owner = _owner(synthesizer)
    if hinf_max is not None:
        _check_positive("hinf_max", hinf_max)
        return _capped(owner, P, nmeas, ncon, nz, nz2, float(hinf_max), float(lyapunov_scale),
                       h2_strictly_proper, opts, cols)
    # a zero weight leaves its level variable free to drift to infinity inside the IPM:
    # keep a 1e-6 weight on it (changes the objective by a relative 1e-6 at most)
    spec = _Spec(nz_inf=nz - nz2, nz2=nz2, c_mu=max(a1, MIN_WEIGHT), c_nu=max(a2, MIN_WEIGHT),
                 alpha=float(lyapunov_scale), h2_strictly_proper=h2_strictly_proper, **cols)
    return owner.design(P, nmeas, ncon, spec, opts)


def _capped(owner: Synthesizer, P, nmeas: int, ncon: int, nz: int, nz2: int, hinf_max: float,
            alpha: float, strict: bool, opts: SynthesisOptions, cols: dict) -> Design:
    """Eq. (28): min gamma2 s.t. gamma1 <= hinf_max.

    The design without the cap (gamma1^2 weighted by MIN_WEIGHT) is tried first; if its
    certified gamma1 bound is within the cap, the cap does not bind and that design solves
    the constrained problem. Only otherwise is the cap imposed as ``mu <= hinf_max^2``:
    with a cap far above the optimum (hinf_max = 1e6 on the beam) that constraint's huge
    constant spoiled the solver's scaling (gap 0.1, gamma2 bound 0.216 instead of 0.136).
    """
    free = _Spec(nz_inf=nz - nz2, nz2=nz2, c_mu=MIN_WEIGHT, c_nu=1.0, alpha=alpha,
                 h2_strictly_proper=strict, **cols)
    try:
        d = owner.design(P, nmeas, ncon, free, opts)
        if d.gamma1_bound <= hinf_max:
            return d
    except SynthesisError:
        pass   # the capped problem below reports its own outcome
    spec = dataclasses.replace(free, c_mu=0.0, mu_max=hinf_max ** 2)
    return owner.design(P, nmeas, ncon, spec, opts)


def _check_weights(weights: Any) -> tuple[float, float]:
    try:
        a1, a2 = (float(w) for w in weights)
    except (TypeError, ValueError):
        raise ValueError(f"weights = {weights!r}: expected a pair (alpha1, alpha2)") from None
    if not (np.isfinite(a1) and np.isfinite(a2)) or a1 < 0 or a2 < 0 or abs(a1 + a2 - 1) > 1e-9:
        raise ValueError(f"weights = {weights!r} is out of range: allowed alpha1, alpha2 >= 0 "
                         "with alpha1 + alpha2 = 1")
    return a1, a2
