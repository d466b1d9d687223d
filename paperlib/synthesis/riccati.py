"""Exact H-inf optimum of a regular problem by the two-Riccati gamma-iteration (a certificate),
and the central controller (the H2 counterpart is :mod:`.h2exact`).

For a plant with D12 of full column rank, D21 of full row rank and D22 = 0, a stabilising LTI
controller with ||T_zw||inf < gamma exists if and only if (Glover & Doyle 1988, in the general
form with D11 != 0 of Zhou, Doyle & Glover 1996, Theorem 17.1; data normalised to
D12 = [0; I], D21 = [0, I]):

(i)   gamma > max(sigma_max[D1111, D1112], sigma_max[D1111^T, D1121^T]) (the feedthrough floor);
(ii)  the control Riccati equation has a stabilising solution X >= 0;
(iii) the filter Riccati equation has a stabilising solution Y >= 0;
(iv)  rho(X Y) < gamma^2.

The full-order LMI problem of the engine (H-inf alone) has the same infimum (Gahinet &
Apkarian 1994), so a bracketing search on (i)-(iv) gives the LMI optimum independently of where an
interior-point solver stops. That matters where the infimum is not attained: on the beam the
Lyapunov variables grow without bound towards it (modes that w cannot reach make the filter
solution Y singular, and the LMI's X is its inverse), and Clarabel stopped 0.27 % above it in
gamma^2 while its own dual claimed a gap of 4e-7.

The data are normalised first: time scaled (s = w0 s'), w and z scaled to unit size, then
orthogonal transformations of z and w (which leave every H-inf norm unchanged) and invertible
ones of u and y (which change the controller only) give D12 = [0; I], D21 = [0, I]. So the
bracket does not depend on units (tested for w, z, states and time scaled by 1e-6 .. 1e6, to
1e-8). It does depend on how well conditioned the state coordinates are: round-off in the
Riccati solutions grows like cond(T)^2 under x = T x' (measured: 1e-10 in the plants' own
coordinates, up to 5e-7 after a random T with cond(T) = 1e4), which is why the engine calls
it on its normalised plant before the probe's Lyapunov balancing.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import slycot

from .lmis import _plant_values
from .options import (RICCATI_CONFIRM_STEP, RICCATI_PSD_RTOL, RICCATI_RANK_RTOL,
                      RICCATI_RESIDUAL_RTOL, RICCATI_RTOL, RICCATI_STABLE_RTOL,
                      SynthesisOptions)
from .preprocess import _auto_time_scale, _Plant, _Spec

__all__ = ["hinf_optimum"]


@dataclass(frozen=True)
class _Normalised:
    """Plant data with D12 = [0; I] and D21 = [0, I] (last rows of z, last columns of w)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray


def _full_column_rank(M: np.ndarray) -> bool:
    """M has full column rank, its smallest singular value above RICCATI_RANK_RTOL times its
    largest (the regularity test of D12 and, transposed, D21)."""
    rows, k = M.shape
    if k == 0 or rows < k:              # no column rank to speak of
        return False
    sv = np.linalg.svd(M, compute_uv=False)
    return bool(sv[-1] > RICCATI_RANK_RTOL * sv[0])


def _range_last(M: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Orthogonal Q with Q^T M = [0; R] (R square, invertible), or None if M lacks column rank."""
    if not _full_column_rank(M):
        return None
    k = M.shape[1]
    Q, _ = np.linalg.qr(M, mode="complete")
    Q = np.roll(Q, -k, axis=1)          # the range of M in the last k columns
    return Q, Q[:, -k:].T @ M


def _normalised(A, B1, B2, C1, D11, D12, C2, D21) -> _Normalised | None:
    """The problem with D12 = [0; I], D21 = [0, I]; None if D12 or D21 is rank deficient."""
    z = _range_last(D12)
    w = _range_last(D21.T)
    if z is None or w is None:
        return None
    Qz, R12 = z
    Qw, R21t = w
    # z' = Qz^T z, u' = R12 u, w' = Qw^T w, y' = R21^-1 y with D21 Qw = [0, R21]
    return _Normalised(A=A, B1=B1 @ Qw, B2=np.linalg.solve(R12.T, B2.T).T, C1=Qz.T @ C1,
                       C2=np.linalg.solve(R21t.T, C2), D11=Qz.T @ D11 @ Qw)


def _feedthrough_floor(nd: _Normalised, nu: int, ny: int) -> float:
    """Condition (i): no controller reaches a level below this (the D1111/D1112/D1121 blocks)."""
    D = nd.D11
    rows, cols = D.shape[0] - nu, D.shape[1] - ny
    blocks = (D[:rows, :], D[:, :cols].T)
    return max((float(np.linalg.norm(b, 2)) for b in blocks if b.size), default=0.0)


def _stabilising(A, B, Q, R, S) -> tuple[np.ndarray | None, str]:
    """Stabilising solution X >= 0 of A'X + XA + Q - (XB + S) R^-1 (B'X + S') = 0.

    scipy's solver is used for the pencil; what it does not check is checked here: a
    symmetric solution with a small residual, a closed loop A - B R^-1 (B'X + S') with every
    pole at Re < -RICCATI_STABLE_RTOL max|pole|, and X positive semidefinite (relative to its
    norm). Returns (X, "ok"), or (None, "no solution") or (None, "indefinite").
    """
    try:
        X = sla.solve_continuous_are(A, B, Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError):
        return None, "no solution"
    size = max(float(np.linalg.norm(X, 2)), np.finfo(float).tiny) if np.all(np.isfinite(X)) \
        else np.inf
    if not np.isfinite(size) or np.linalg.norm(X - X.T, 2) > RICCATI_PSD_RTOL * size:
        return None, "no solution"
    X = (X + X.T) / 2
    gain = np.linalg.solve(R, B.T @ X + S.T)
    terms = (A.T @ X, X @ B @ gain, Q)
    residual = A.T @ X + X @ A + Q - (X @ B + S) @ gain
    if np.linalg.norm(residual, 2) > RICCATI_RESIDUAL_RTOL * max(
            max(float(np.linalg.norm(t, 2)) for t in terms), np.finfo(float).tiny):
        return None, "no solution"
    poles = np.linalg.eigvals(A - B @ gain)
    if poles.real.max() >= -RICCATI_STABLE_RTOL * np.abs(poles).max():
        return None, "no solution"
    if np.linalg.eigvalsh(X)[0] < -RICCATI_PSD_RTOL * size:
        return None, "indefinite"
    return X, "ok"


def _achievable(nd: _Normalised, gamma: float, nu: int, ny: int) -> tuple[str, float | None]:
    """Conditions (ii)-(iv) at level ``gamma`` (the caller checks (i)).

    Returns ("achievable", c), or the first condition that fails: ("no solution", None) or
    ("indefinite", None) (a Riccati equation, (ii) or (iii)), ("coupling", c) ((iv)); c is
    rho(X Y) / gamma^2 - 1 where both solutions exist (negative where achievable).
    """
    outcome, c, _ = _solutions(nd, gamma, nu, ny)
    return outcome, c


def _solutions(nd: _Normalised, gamma: float, nu: int, ny: int
               ) -> tuple[str, float | None, tuple[np.ndarray, np.ndarray] | None]:
    """:func:`_achievable` with the two Riccati solutions (X, Y) where both exist."""
    A, B1, B2, C1, C2, D11 = nd.A, nd.B1, nd.B2, nd.C1, nd.C2, nd.D11
    nz, nw = D11.shape
    D1 = np.hstack([D11, np.vstack([np.zeros((nz - nu, nu)), np.eye(nu)])])       # [D11 D12]
    Dd1 = np.vstack([D11, np.hstack([np.zeros((ny, nw - ny)), np.eye(ny)])])        # [D11; D21]
    g2 = gamma * gamma
    R = D1.T @ D1 - np.diag([g2] * nw + [0.0] * nu)
    X, why = _stabilising(A, np.hstack([B1, B2]), C1.T @ C1, R, C1.T @ D1)
    if X is None:
        return why, None, None
    Rt = Dd1 @ Dd1.T - np.diag([g2] * nz + [0.0] * ny)
    Y, why = _stabilising(A.T, np.vstack([C1, C2]).T, B1 @ B1.T, Rt, B1 @ Dd1.T)
    if Y is None:
        return why, None, None
    c = float(np.abs(np.linalg.eigvals(X @ Y)).max()) / g2 - 1.0
    return ("achievable" if c < 0 else "coupling"), c, (X, Y)


def hinf_optimum(A, B1, B2, C1, D11, D12, C2, D21, upper: float
                 ) -> tuple[float, float] | None:
    """Bracket (lower, upper) of the H-inf optimum over all stabilising LTI controllers.

    A bracketing search on the two-Riccati conditions (module docstring; regula falsi with
    bisection, :func:`_bracket`) to a relative width of
    :data:`~paperlib.synthesis.options.RICCATI_RTOL`: at ``upper`` the conditions hold (a
    controller reaches any level above it), at ``lower`` they fail (no controller reaches it).

    Parameters
    ----------
    A, B1, B2, C1, D11, D12, C2, D21 : ndarray
        Generalized plant (D22 = 0), paper eq. (22) in python-control's naming.
    upper : float
        A level known to be achievable (e.g. a verified design's, or the LMI solver's); the
        search starts there. Required: on a plant that is not regular (e.g. the beam
        without its decay-rate shift, a double integrator that w cannot reach) the
        conditions fail at every level up to 317, far above what controllers achieve, so a
        bracket searched from above would claim a false lower bound; a start that is known
        achievable and fails the test returns None instead.

    Returns
    -------
    tuple of float or None
        (lower, upper) levels gamma; None if the problem is not regular (D12 or D21 rank
        deficient relative to its norm, by :data:`~paperlib.synthesis.options.RICCATI_RANK_RTOL`)
        or the conditions do not hold at ``upper`` (then no exact answer is claimed, e.g. for
        a plant with invariant zeros on the imaginary axis).

    Raises
    ------
    ValueError
        ``upper`` is not a finite level > 0.

    Examples
    --------
    >>> import numpy as np
    >>> one = np.ones((1, 1))
    >>> lo, hi = hinf_optimum(-one, one, one, np.vstack([one, 0 * one]), np.zeros((2, 1)),
    ...                       np.vstack([0 * one, one]), one, one, upper=1.0)
    >>> bool(hi - lo <= 1e-9 * hi)
    True
    """
    if not (isinstance(upper, (int, float, np.floating)) and np.isfinite(upper) and upper > 0):
        raise ValueError(f"upper = {upper!r} is out of range: allowed a finite level > 0")
    scaled = _scaled_normalised(A, B1, B2, C1, D11, D12, C2, D21)
    if scaled is None:
        return None
    nd, k = scaled
    bracket = _bracket(nd, np.shape(B2)[1], np.shape(C2)[0], float(upper) * k)
    if bracket is None:
        return None
    return bracket[0] / k, bracket[1] / k


def _scaled_normalised(A, B1, B2, C1, D11, D12, C2, D21) -> tuple[_Normalised, float] | None:
    """(:func:`_normalised` data, k) after time, w and z scaling; a level gamma of the plant is
    ``k gamma`` of the data; None if D12 or D21 is rank deficient.

    Time scaled (s = w0 s', the H-inf norm unchanged), w and z scaled to unit size (the
    levels scale by k = sw sz): the Riccati solutions stay O(1). Unscaled, w scaled by 1e-6
    made the filter solution 5e-13 (at round-off), and time scaled by 1e3 made scipy's pencil
    reordering fail at levels above the optimum.
    """
    A, B1, B2, C1, D11, D12, C2, D21 = (np.atleast_2d(np.asarray(M, dtype=float))
                                        for M in (A, B1, B2, C1, D11, D12, C2, D21))
    w0 = _auto_time_scale(A)
    A, B1, B2 = A / w0, B1 / w0, B2 / w0
    sw = 1.0 / max(float(np.linalg.norm(np.vstack([B1, D21]), 2)), np.finfo(float).tiny)
    sz = 1.0 / max(float(np.linalg.norm(np.hstack([C1, D12]), 2)), np.finfo(float).tiny)
    nd = _normalised(A, sw * B1, B2, sz * C1, sw * sz * D11, sz * D12, C2, sw * D21)
    return None if nd is None else (nd, sw * sz)


def _bracket(nd: _Normalised, nu: int, ny: int, upper: float) -> tuple[float, float] | None:
    """:func:`hinf_optimum` on normalised data.

    The bracket [lo, hi] (hi achievable, lo not) shrinks by the Illinois variant of regula
    falsi on the coupling measure c = rho(X Y) / gamma^2 - 1 where it is known at both ends
    (the optimum is where it crosses 0 when the coupling condition is the one that binds), and
    by bisection otherwise: about 10 tests instead of 35 on the beam and SGC.

    The conditions are monotone in gamma, so a failure at a level above an achievable one is
    round-off: every failure is confirmed at the level
    :data:`~paperlib.synthesis.options.RICCATI_CONFIRM_STEP` below it, and taken as achievable
    there if that passes (on the beam perturbed by 1e-10, seed 9 of
    ``tests/benchmark_perturbation.py``, one test at 0.0040579842 failed with "no solution"
    between levels 1e-10 above and below it that passed with coupling -0.011, and the bracket
    closed on it 1.2e-3 above the optimum).

    A bracket whose lower end fails by an indefinite Riccati solution is not returned: the
    stabilising solution stays positive semidefinite as the level falls until it ceases to
    exist (it escapes to infinity), so a small negative eigenvalue at a finite solution is
    round-off, not the optimum (seen in ill-conditioned state coordinates, where it stopped
    the bisection 0.2 % above the optimum).
    """
    lo, hi = _feedthrough_floor(nd, nu, ny), upper
    outcome, c_hi = _achievable(nd, hi, nu, ny) if hi > lo else ("floor", None)
    if outcome != "achievable":
        return None
    why, c_lo, side = "floor", None, 0
    while hi - lo > RICCATI_RTOL * hi:
        mid = 0.5 * (lo + hi)
        if c_lo is not None:                 # regula falsi, kept inside the bracket
            guess = hi - c_hi * (hi - lo) / (c_hi - c_lo)
            margin = 0.01 * (hi - lo)
            mid = min(max(guess, lo + margin), hi - margin)
        outcome, c = _achievable(nd, mid, nu, ny)
        if outcome != "achievable" and mid * (1 - RICCATI_CONFIRM_STEP) > lo:
            # a failure is confirmed just below: achievable there means achievable here
            below, c_below = _achievable(nd, mid * (1 - RICCATI_CONFIRM_STEP), nu, ny)
            if below == "achievable":
                outcome, c, mid = below, c_below, mid * (1 - RICCATI_CONFIRM_STEP)
        if outcome == "achievable":
            hi, c_hi = mid, c
            if side == 1 and c_lo is not None:
                c_lo *= 0.5                  # Illinois: the end kept twice in a row is halved
            side = 1
        else:
            lo, c_lo, why = mid, c, outcome
            if side == -1 and c_lo is not None:
                c_hi *= 0.5
            side = -1
    return None if why == "indefinite" else (lo, hi)


@dataclass(frozen=True)
class _RiccatiController:
    """A controller computed from Riccati solutions (H-inf central, H2 optimal).

    ``Ak, Bk, Ck, Dk`` in the units of the engine's normalised plant (undone by
    :func:`~paperlib.synthesis.reconstruct._unscale_controller`); ``cond_coupling`` is, for
    the H-inf central controller, cond(I - X Y / gamma^2) of the two Riccati solutions (the
    matrix its formulas invert, the counterpart of the LMI reconstruction's I - XY), None
    for the H2 optimal controller (its formulas invert nothing of the kind).
    """

    Ak: np.ndarray
    Bk: np.ndarray
    Ck: np.ndarray
    Dk: np.ndarray
    cond_coupling: float | None


def _central_controller(pl: _Plant, spec: _Spec, level: float) -> _RiccatiController | None:
    """The central H-inf controller at the objective ``level`` (gamma1^2, user units), or None.

    SLICOT's SB10FD (Glover and Doyle 1988 in the general form with D11 != 0; Zhou, Doyle and
    Glover 1996, Theorem 17.1) on the engine's normalised plant ``pl`` (time, input and
    output scaled; before the probe's Lyapunov balancing, as :func:`_exact_level`). Among all
    controllers reaching the level it is one defined by the data alone, a smooth function of
    them where the Riccati conditions hold with margin. Measured on the beam at 1.001 times the exact
    optimum, 10 seeds of 1e-10 relative perturbations (``tests/benchmark_perturbation.py``):
    the achieved level moves by 3.7e-10 instead of 1.7e-5 (the LMI conditioning stage's
    controller) and the fastest controller pole stays at 1521 rad/s (800-1200 before). None
    if SB10FD refuses the data or the Riccati solutions are not found at the level.
    """
    v = _plant_values(pl, spec)
    cols = list(spec.columns("inf", v["B1"].shape[1]))
    B1, D11, D21 = v["B1"][:, cols], v["D11_inf"][:, cols], v["D21"][:, cols]
    C1, D12, B2, C2 = v["C1_inf"], v["D12_inf"], v["B2"], v["C2"]
    (nz, nw), nu, ny = D11.shape, B2.shape[1], C2.shape[0]
    gamma = float(np.sqrt(level * pl.level_factor("inf")))
    scaled = _scaled_normalised(v["A"], B1, B2, C1, D11, D12, C2, D21)
    if scaled is None:
        return None
    nd, k = scaled
    outcome, _, sols = _solutions(nd, gamma * k, nu, ny)
    if outcome != "achievable":
        return None
    X, Y = sols
    coupling = np.eye(X.shape[0]) - X @ Y / (gamma * k) ** 2
    D = np.block([[D11, D12], [D21, np.zeros((ny, nu))]])
    try:
        with warnings.catch_warnings():   # a SLICOT warning (inaccurate result) refuses it
            warnings.simplefilter("error", slycot.exceptions.SlycotWarning)
            Ak, Bk, Ck, Dk, _ = slycot.sb10fd(v["A"].shape[0], nw + nu, nz + ny, nu, ny,
                                              gamma, v["A"], np.hstack([B1, B2]),
                                              np.vstack([C1, C2]), D)
    except (slycot.exceptions.SlycotError, slycot.exceptions.SlycotWarning, ValueError,
            ArithmeticError):
        return None
    if not all(np.all(np.isfinite(M)) for M in (Ak, Bk, Ck, Dk)):
        return None
    return _RiccatiController(Ak, Bk, Ck, Dk, float(np.linalg.cond(coupling)))


def _exact_level(pl: _Plant, spec: _Spec, opts: SynthesisOptions, objective: float
                 ) -> tuple[float, float] | None:
    """Bracket of the H-inf optimum's objective gamma1^2 (user units), or None.

    ``pl`` is the engine's normalised plant (:class:`~paperlib.synthesis.preprocess._Plant`),
    ``objective`` the optimisation stage's primal gamma1^2 (user units); the search starts
    at its level times ``1 + verify_rtol``. Only for the problems whose LMI optimum is the
    two-Riccati optimum: H-inf alone, full order, D_K free, no variable radius.
    """
    if (spec.nz2 or not spec.nz_inf or spec.mu_max is not None or opts.strictly_proper
            or opts.variable_radius is not None or not objective > 0):
        return None
    v = _plant_values(pl, spec)
    cols = list(spec.columns("inf", v["B1"].shape[1]))
    f = pl.level_factor("inf")          # normalised level mu = f gamma1^2
    bracket = hinf_optimum(v["A"], v["B1"][:, cols], v["B2"], v["C1_inf"],
                           v["D11_inf"][:, cols], v["D12_inf"], v["C2"], v["D21"][:, cols],
                           upper=np.sqrt(objective * f) * (1 + opts.verify_rtol))
    return None if bracket is None else (bracket[0] ** 2 / f, bracket[1] ** 2 / f)
