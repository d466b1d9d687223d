"""A certified lower bound of the mixed H2/H-inf optimum: weak duality with a rational multiplier.

:func:`paperlib.synthesis.youla.mixed_lower_bound` evaluates the frequency-domain Lagrange
dual on a grid; the grid value converges from *above*, so it is an estimate, not a bound.
Here the same duality is made exact with a rational multiplier, and the resulting problem
is solved by Riccati equations instead of a grid.

**Weak duality.** For every stable, strictly proper ``W`` (``r x nz_inf``) with
``||W||_2 <= 1`` and every stabilizing K (paper eq. 26, 29: ``T_inf`` the H-inf channel,
``T_2`` the H2 channel)::

    ||W T_inf||_2^2 = 1/(2 pi) int tr(T_inf^H W^H W T_inf) d omega
                   <= ||T_inf||_inf^2 1/(2 pi) int tr(W^H W) d omega <= gamma1^2,

so ``alpha1 gamma1^2 + alpha2 gamma2^2 >= alpha1 ||W T_inf||_2^2 + alpha2 ||T_2||_2^2`` and
the minimum of the right side over *all* stabilizing K is a lower bound of the mixed optimum.
The multiplier is on the output side so that the right side is one standard H2 problem: the
closed loop from w to ``[sqrt(alpha1) W z_inf; sqrt(alpha2) z_2]``, on the plant augmented
with W's states (an input-side multiplier would give the H-inf channel other inputs than
the H2 channel, a problem that is not one H2 problem).

**The H2 problem, exactly** (:func:`multiplier_h2_bound`). The H2 channel is measured as the
engine measures it: with ``h2_strictly_proper`` the strictly proper part of the closed loop,
D_K free; otherwise D_K must cancel the H2 channel's feedthrough. Every proper K is
``D_K + K'`` with K' strictly proper; ``u = D_K y + u'`` gives a plant whose data depend on
``d = D_K`` while both Riccati equations do not (state feedback and output injection leave
them unchanged), and the infimum over K' is the classical two-Riccati value
``J(d) = tr(B1d' X B1d) + tr(R Fd Y Fd')`` (Doyle, Glover, Khargonekar & Francis 1989), a
quadratic in d minimised in closed form. Nothing is regularised:

- the control equation needs ``D12`` of the augmented z of full column rank, i.e.
  ``alpha2 > 0`` and the H2 channel's ``D12`` of full column rank (W is strictly proper, so
  the H-inf channel contributes no feedthrough): with ``alpha2 = 0`` the problem is a
  singular (cheap-control) one and :func:`certified_lower_bound` refuses it;
- the filter equation is singular when some modes are not excited by w (the beam: none of
  its states is driven by w, and its rigid-body pair sits at s = 0). Such a mode that is
  not unstable carries no estimation error: the maximal (almost stabilizing) solution Y
  vanishes on it. The modes not reachable from the noise (``B1 (I - D21' (D21 D21')^-1
  D21)`` under ``A - B1 D21' (D21 D21')^-1 C2``) with real part <= :data:`AXIS_RTOL` times
  the largest pole are split off (an invariant subspace of the transposed filter matrix)
  and the equation is solved, with its stabilizing solution, on the rest (the reachable and
  the unstable modes). The result solves the full equation, so it is at most the maximal
  solution, and the value ``J`` grows with Y: whatever the tolerance classifies, the value
  is not above the infimum (a mode misclassified as stable only lowers it). Regularising
  instead (fictitious noise) would add nonnegative terms and raise the value: an upper, not
  a lower, number. The infimum is not attained when such a mode is on the imaginary axis.

Direction of every approximation: the Riccati solutions are refined by one Newton
(Kleinman) step each and the bound is lowered by the change that step made
(:attr:`CertifiedLowerBound.accuracy`); W's norm is computed by a Lyapunov equation and W is
divided by it. Residuals of the three equations are returned and checked
(:data:`RESIDUAL_RTOL`). The result is therefore below the mixed optimum up to the accuracy
of those Riccati and Lyapunov solutions, and no grid enters it.

**Choosing W.** Any W gives a bound; a good one is fitted to the gridded dual: the density
``lambda(omega)`` and the top left singular directions ``u(omega)`` of the H-inf channel at
the dual's Q give a target ``Lambda = lambda u u^H``; ``W(s) = Z^(1/2) (phi(s) (x) I)`` on
an orthonormal basis ``phi`` (real poles plus a Butterworth set of complex pairs at the band
edge, where the optimal density drops sharply) with ``Z >= 0``, ``tr Z = 1`` is fitted to
it by least squares and then improved by matrix exponentiated-gradient ascent of the gridded
dual function, which is concave in Z. Only the certification of the final W is exact.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import InfeasibleError, SolverError
from ..validate import check_int, check_positive
from .preprocess import _as_statespace, _partition
from .youla import (INPUT_NOISE, CentralController, YoulaDesign, _check_weights,
                    _checked_problem, _dual_ascent, _frequency_data, _FrequencyData, _grid_center,
                    _h2_terms, _initial_dual, _loop_blocks, _over_feedthrough, _wiener_hopf, central_controller)

__all__ = ["MultiplierBound", "CertifiedLowerBound", "multiplier_h2_bound",
           "certified_lower_bound", "multiplier_basis", "RESIDUAL_RTOL"]

#: Largest relative residual of a Riccati or Lyapunov solution (and of the invariance of the
#: noise-reachable subspace) accepted in a certificate; a larger one raises SolverError.
RESIDUAL_RTOL = 1e-7

#: Relative singular value below which a direction is outside the noise-reachable subspace.
REACH_RTOL = 1e-9

#: Unreachable modes with real part below this times the largest pole magnitude get no
#: filter error (the beam's rigid-body pair is at +-8e-9 rad/s in the filter matrix, whose
#: largest pole is 600 rad/s). Any choice keeps the bound valid (a smaller Y lowers it).
AXIS_RTOL = 1e-9


@dataclass(frozen=True)
class MultiplierBound:
    """``min over all stabilizing K of alpha1 ||W z_inf||_2^2 + alpha2 ||z_2||_2^2``.

    Attributes
    ----------
    value : float
        The bound, lowered by ``accuracy``.
    raw_value : float
        The two-Riccati value before that.
    accuracy : float
        Change of the value made by one Newton step on both Riccati equations.
    feedthrough : float
        The D_K of the infimum (free with ``h2_strictly_proper``, fixed otherwise).
    residual_control, residual_filter, invariance : float
        Relative residuals of the control and filter Riccati equations and of the invariant
        subspace on which the filter error is set to zero (:func:`_kept_subspace`).
    kept_states, states : int
        States on which the filter equation is solved, and states of the augmented plant.
    """

    value: float
    raw_value: float
    accuracy: float
    feedthrough: float
    residual_control: float
    residual_filter: float
    invariance: float
    kept_states: int
    states: int


@dataclass(frozen=True)
class CertifiedLowerBound:
    """A certified lower bound of ``min alpha1 gamma1^2 + alpha2 gamma2^2`` over all K.

    Attributes
    ----------
    value : float
        The certified bound (:attr:`MultiplierBound.value` of the fitted W).
    grid_estimate : float
        The gridded dual function at the same W (an estimate from above, not a bound).
    bound : MultiplierBound
        The exact H2 problem's record (residuals, feedthrough, sizes).
    multiplier_states : int
        States of W.
    multiplier_norm : float
        ``||W||_2^2`` of the fitted W before it was divided by it (about 1).
    band_edge : float
        Frequency of the Butterworth pairs of the multiplier basis [rad/s].
    iterations : int
        Ascent steps taken.
    weights : tuple of float
    wall_time : float
        [s].
    """

    value: float
    grid_estimate: float
    bound: MultiplierBound
    multiplier_states: int
    multiplier_norm: float
    band_edge: float
    iterations: int
    weights: tuple[float, float]
    wall_time: float


# ---------------------------------------------------------------------------------------
# the exact H2 problem of the multiplier (two Riccati equations)
# ---------------------------------------------------------------------------------------
def _augmented(parts: dict, nzi: int, nz2: int, a1: float, a2: float, W):
    """(A, B1, B2, C1, D12, C2) of the plant with W on z_inf: z = [sqrt(a1) W z_inf;
    sqrt(a2) z_2] (the H2 rows' D11 is left out: it never enters the strictly proper part)."""
    A, B1, B2, C1, C2 = parts["A"], parts["B1"], parts["B2"], parts["C1"], parts["C2"]
    D11, D12 = parts["D11"], parts["D12"]
    n, nu = A.shape[0], B2.shape[1]
    ri, r2 = slice(0, nzi), slice(nzi, nzi + nz2)
    rows_c, rows_d = [], []
    if W is not None and a1 > 0:
        AW, BW, CW = W
        nW = AW.shape[0]
        A = np.block([[A, np.zeros((n, nW))], [BW @ C1[ri], AW]])
        B1, B2 = np.vstack([B1, BW @ D11[ri]]), np.vstack([B2, BW @ D12[ri]])
        C2 = np.hstack([C2, np.zeros((C2.shape[0], nW))])
        rows_c.append(np.sqrt(a1) * np.hstack([np.zeros((CW.shape[0], n)), CW]))
        rows_d.append(np.zeros((CW.shape[0], nu)))
    else:
        nW = 0
    if a2 > 0:
        rows_c.append(np.sqrt(a2) * np.hstack([C1[r2], np.zeros((nz2, nW))]))
        rows_d.append(np.sqrt(a2) * D12[r2])
    return A, B1, B2, np.vstack(rows_c), np.vstack(rows_d), C2


def _reachable_basis(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the subspace reachable from B under A (Krylov, SVD rank at
    :data:`REACH_RTOL`)."""
    U, s, _ = np.linalg.svd(B, full_matrices=False)
    V = U[:, s > REACH_RTOL * s.max()] if s.size and s.max() > 0 else U[:, :0]
    while V.shape[1]:
        U, s, _ = np.linalg.svd(np.hstack([V, A @ V]), full_matrices=False)
        Vn = U[:, s > REACH_RTOL * s.max()]
        if Vn.shape[1] == V.shape[1]:
            return Vn
        V = Vn
    return V


def _care(A, B, Q, R, S, name: str) -> np.ndarray:
    try:
        return sla.solve_continuous_are(A, B, Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError(f"multiplier bound: {name} Riccati equation failed ({exc})",
                          status="riccati failed") from None


def _riccati_residual(A, B, Q, R, S, X) -> float:
    U = X @ B + S
    res = A.T @ X + X @ A + Q - U @ np.linalg.solve(R, U.T)
    return float(np.linalg.norm(res) / max(np.linalg.norm(Q), np.linalg.norm(A.T @ X), 1e-300))


def _newton(A, B, Q, R, S, X) -> np.ndarray:
    """One Kleinman step: X1 with ``(A + B F)'X1 + X1 (A + B F) + [I; F]'[[Q, S], [S', R]]
    [I; F] = 0``, ``F = -R^-1 (B'X + S')``."""
    F = -np.linalg.solve(R, B.T @ X + S.T)
    Ak = A + B @ F
    Qk = Q + S @ F + F.T @ S.T + F.T @ R @ F
    X1 = sla.solve_continuous_lyapunov(Ak.T, -0.5 * (Qk + Qk.T))
    return 0.5 * (X1 + X1.T)


def _control_riccati(A, B2, C1, D12):
    R, Q, S = D12.T @ D12, C1.T @ C1, C1.T @ D12
    X = _care(A, B2, Q, R, S, "control")
    return X, _newton(A, B2, Q, R, S, X), _riccati_residual(A, B2, Q, R, S, X), R


def _kept_subspace(At: np.ndarray, Bt: np.ndarray):
    """Orthonormal bases (K, D): D spans the modes that are not reachable from the noise and
    not in the open right half plane (up to :data:`AXIS_RTOL` times the largest pole), an
    invariant subspace of ``At'``; K its orthogonal complement. Returns also the invariance
    residual ``||K' At' D|| / ||At||``."""
    n = At.shape[0]
    V = _reachable_basis(At, Bt)
    Vp = sla.null_space(V.T) if V.shape[1] else np.eye(n)
    if Vp.shape[1] == 0:
        return np.eye(n), np.zeros((n, 0)), 0.0
    tol = AXIS_RTOL * max(np.abs(np.linalg.eigvals(At)).max(), 1e-300)
    T, U, sdim = sla.schur(Vp.T @ At.T @ Vp, output="real", sort=lambda re, im: re <= tol)
    D = Vp @ U[:, :sdim]
    K = sla.null_space(D.T) if sdim else np.eye(n)
    inv = float(np.linalg.norm(K.T @ At.T @ D) / np.linalg.norm(At)) if sdim else 0.0
    return K, D, inv


def _filter_riccati(A, B1, C2, D21):
    """A filter Riccati solution Y <= the maximal one, exact on the modes the noise reaches
    and on the unstable ones (see the module): the modes of :func:`_kept_subspace`'s D get
    none."""
    Rf = D21 @ D21.T
    At = A - B1 @ D21.T @ np.linalg.solve(Rf, C2)
    Bt = B1 - B1 @ D21.T @ np.linalg.solve(Rf, D21)
    K, D, invariance = _kept_subspace(At, Bt)
    Ak, Bk, Ck = K.T @ At @ K, K.T @ Bt, C2 @ K
    Q, S = Bk @ Bk.T, np.zeros((K.shape[1], C2.shape[0]))
    Yk = _care(Ak.T, Ck.T, Q, Rf, S, "filter")
    Y1 = _newton(Ak.T, Ck.T, Q, Rf, S, Yk)
    res = _riccati_residual(Ak.T, Ck.T, Q, Rf, S, Yk)
    return K @ Yk @ K.T, K @ Y1 @ K.T, res, invariance, K.shape[1]


def _two_riccati_value(X, Y, A, B1, B2, C1, D12, C2, D21, R, d_fixed):
    """min over d (or at d_fixed) of ``tr(B1d' X B1d) + tr(R Fd Y Fd')``."""
    F = -np.linalg.solve(R, B2.T @ X + D12.T @ C1)
    Bd = B2 @ D21
    c0 = np.trace(B1.T @ X @ B1) + np.trace(R @ F @ Y @ F.T)
    c1 = np.trace(Bd.T @ X @ B1) - np.trace(R @ C2 @ Y @ F.T)
    c2 = np.trace(Bd.T @ X @ Bd) + np.trace(R @ C2 @ Y @ C2.T)
    d = d_fixed if d_fixed is not None else (-c1 / c2 if c2 > 0 else 0.0)
    return float(c0 + 2 * d * c1 + d * d * c2), float(d)


def _fixed_feedthrough(parts: dict, nzi: int, nz2: int) -> float:
    """The D_K that cancels the H2 channel's feedthrough D11 + D12 D_K D21 (InfeasibleError
    from the Youla module's check when none does)."""
    r2 = slice(nzi, nzi + nz2)
    m = (parts["D12"][r2] @ parts["D21"]).reshape(-1)
    b = parts["D11"][r2].reshape(-1)
    d = float(-(m @ b) / (m @ m)) if np.any(m) else 0.0
    if np.linalg.norm(b + d * m) > 1e-12 * max(np.linalg.norm(b), 1.0):
        raise InfeasibleError("the H2 channel has a feedthrough that no controller cancels "
                              "(pass h2_strictly_proper=True)", status="infeasible")
    return d


def _check_regular(parts: dict, nzi: int, nz2: int, a2: float) -> None:
    r2 = slice(nzi, nzi + nz2)
    D12, D21 = parts["D12"][r2], parts["D21"]
    nu, ny = D12.shape[1], D21.shape[0]
    if not (a2 > 0 and np.linalg.matrix_rank(D12) == nu):
        raise ValueError("weights: alpha2 must be > 0 and the H2 channel's D12 of full column "
                         "rank for the multiplier bound (otherwise its control Riccati "
                         "equation is singular)")
    if np.linalg.matrix_rank(D21) < ny:
        raise ValueError("D21 must have full row rank for the multiplier bound")


def multiplier_h2_bound(P, nmeas: int, ncon: int, nz2: int, weights: tuple[float, float],
                        h2_strictly_proper: bool = False, multiplier=None) -> MultiplierBound:
    """Exact ``min over all stabilizing K of alpha1 ||W z_inf||_2^2 + alpha2 ||z_2||_2^2``.

    With ``||W||_2 <= 1`` the result is a lower bound of the mixed index (module docstring);
    without a multiplier (or ``alpha1 = 0``) it is ``alpha2`` times the squared H2 optimum
    (paper eq. 27).

    Parameters
    ----------
    P, nmeas, ncon, nz2, weights, h2_strictly_proper
        As for :func:`paperlib.synthesis.youla.youla_h2hinf`.
    multiplier : (A, B, C) of numpy.ndarray, optional
        Realization of W (inputs z_inf, strictly proper, stable). It is used as given (not
        normalised).

    Returns
    -------
    MultiplierBound

    Raises
    ------
    ValueError
        A bad argument; ``alpha2 = 0`` or a rank-deficient H2 ``D12`` or ``D21`` (singular).
    InfeasibleError
        Without ``h2_strictly_proper``: a feedthrough of the H2 channel no D_K cancels.
    SolverError
        A Riccati equation without a solution, or a residual above :data:`RESIDUAL_RTOL`.

    Examples
    --------
    >>> b = multiplier_h2_bound(P, 1, 1, 2, (0.0, 1.0), True)    # doctest: +SKIP
    >>> b.value ** 0.5                                           # the H2 optimum  # doctest: +SKIP
    """
    a1, a2 = _check_weights(weights)
    P, nz, nzi = _checked_problem(P, nmeas, ncon, nz2, (a1, a2), h2_strictly_proper)
    parts = _partition(P, nmeas, ncon)
    _check_regular(parts, nzi, nz2, a2)
    d_fixed = None if h2_strictly_proper else _fixed_feedthrough(parts, nzi, nz2)
    A, B1, B2, C1, D12, C2 = _augmented(parts, nzi, nz2, a1, a2, multiplier)
    D21 = parts["D21"]
    X, X1, res_x, R = _control_riccati(A, B2, C1, D12)
    Y, Y1, res_y, inv, nreach = _filter_riccati(A, B1, C2, D21)
    for name, r in (("control Riccati", res_x), ("filter Riccati", res_y),
                    ("reachable subspace", inv)):
        if not r <= RESIDUAL_RTOL:
            raise SolverError(f"multiplier bound: {name} residual {r:.2e} above "
                              f"{RESIDUAL_RTOL:g}", status="residual")
    J, d = _two_riccati_value(X, Y, A, B1, B2, C1, D12, C2, D21, R, d_fixed)
    J1, _ = _two_riccati_value(X1, Y1, A, B1, B2, C1, D12, C2, D21, R, d_fixed)
    acc = abs(J1 - J)
    return MultiplierBound(value=min(J, J1) - acc, raw_value=J, accuracy=acc, feedthrough=d,
                           residual_control=res_x, residual_filter=res_y, invariance=inv,
                           kept_states=nreach, states=A.shape[0])


# ---------------------------------------------------------------------------------------
# the multiplier: basis, fit and ascent on the grid
# ---------------------------------------------------------------------------------------
def multiplier_basis(real_poles, pair_poles) -> tuple[np.ndarray, np.ndarray]:
    """Input-normal ``(A, B)`` (controllability Gramian I) with the given poles.

    Parameters
    ----------
    real_poles : sequence of float
        ``p > 0``: a pole at ``-p`` [rad/s].
    pair_poles : sequence of complex
        ``p`` with ``Re p < 0 < Im p``: the pair ``p, conj(p)`` [rad/s].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        A (N x N) and B (N x 1); ``phi(s) = (sI - A)^-1 B`` spans every strictly proper
        function with these poles, and ``int phi phi^H d omega / (2 pi) = I``.

    Raises
    ------
    ValueError
        A pole not in the stated range, or no pole at all.

    Examples
    --------
    >>> A, B = multiplier_basis([1.0], [complex(-1.0, 5.0)])
    >>> bool(np.allclose(A + A.T, -B @ B.T, atol=1e-9))
    True
    """
    blocks, cols = [], []
    for i, p in enumerate(real_poles):
        check_positive(f"real_poles[{i}]", p)
        blocks.append(np.array([[-float(p)]]))
        cols.append([1.0])
    for i, p in enumerate(pair_poles):
        p = complex(p)
        if not (np.isfinite(p.real) and np.isfinite(p.imag) and p.real < 0 < p.imag):
            raise ValueError(f"pair_poles[{i}] = {p!r} is out of range: allowed Re < 0 < Im")
        blocks.append(np.array([[p.real, p.imag], [-p.imag, p.real]]))
        cols += [[1.0], [1.0]]
    if not blocks:
        raise ValueError("real_poles and pair_poles are both empty: allowed at least one pole")
    A, B = sla.block_diag(*blocks), np.array(cols)
    G = sla.solve_continuous_lyapunov(A, -B @ B.T)
    L = np.linalg.cholesky(0.5 * (G + G.T))
    return np.linalg.solve(L, A @ L), np.linalg.solve(L, B)


def _basis_grid(A: np.ndarray, B: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``phi(j omega)`` (rows: frequencies), by the eigen decomposition of A."""
    lam, V = np.linalg.eig(A)
    c = np.linalg.solve(V, B[:, 0].astype(complex))
    return (c[None, :] / (1j * omega[:, None] - lam[None, :])) @ V.T


def _density(Phi: np.ndarray, Z: np.ndarray, nz: int) -> np.ndarray:
    """``W^H W`` on the grid for ``W = Z^(1/2) (phi (x) I_nz)``: ``sum_kl conj(phi_k) phi_l
    Z_kl`` (Z in nz x nz blocks), shape (M, nz, nz)."""
    M, N = Phi.shape
    T = (np.conj(Phi) @ Z.reshape(N, -1)).reshape(M, nz, N, nz)
    return np.einsum("malb,ml->mab", T, Phi)


def _lift_sum(Phi: np.ndarray, w: np.ndarray, H: np.ndarray) -> np.ndarray:
    """``sum_j w_j Re((phi_j phi_j^H) (x) H_j)`` (the adjoint of :func:`_density`), real
    symmetric of size N nz."""
    M, N = Phi.shape
    nz = H.shape[1]
    X = ((w[:, None] * Phi)[:, :, None, None] * H[:, None, :, :]).reshape(M, -1)
    R = (X.T @ np.conj(Phi)).reshape(N, nz, nz, N).transpose(0, 1, 3, 2).real
    R = R.reshape(N * nz, N * nz)
    return 0.5 * (R + R.T)


def _multiplier_min(fd: _FrequencyData, Lam: np.ndarray, a1: float, a2: float, d: float):
    """min over stable Q of ``a1 ||W T_inf||_2^2 + a2 ||T_2 - T_2(inf)||_2^2`` on the grid."""
    Fd = fd.F1 + d * fd.G
    w = a1 * fd.jacobian
    LG, LF = Lam @ fd.G, Lam @ Fd
    A = w * np.einsum("mij,mij->m", np.conj(fd.G), LG).real
    B = w * np.einsum("mij,mij->m", np.conj(fd.G), LF)
    C = w * np.einsum("mij,mij->m", np.conj(Fd), LF).real
    if a2 > 0:
        A2, B2, C2 = _h2_terms(fd, a2, d)
        A, B, C = A + A2, B + B2, C + C2
    return _wiener_hopf(fd, A, B, C, d)


def _gradient(fd: _FrequencyData, Phi: np.ndarray, Q: np.ndarray, a1: float) -> np.ndarray:
    """Supergradient in Z of the gridded dual at its minimiser Q: ``a1 sum_j jac_j/M
    Re((phi_j phi_j^H) (x) F_j F_j^H)``, F the H-inf channel at Q."""
    F = fd.F1 + Q[:, None, None] * fd.G
    return _lift_sum(Phi, a1 * fd.jacobian / F.shape[0], F @ np.conj(np.swapaxes(F, 1, 2)))


def _fit(fd: _FrequencyData, Phi: np.ndarray, target: np.ndarray, steps: int = 60) -> np.ndarray:
    """Least-squares Z of ``density(Z) ~ target`` (jacobian weighted), by conjugate
    gradients on the normal equations, projected on the PSD cone with unit trace."""
    w = fd.jacobian / fd.jacobian.shape[0]
    nz = target.shape[1]
    b = _lift_sum(Phi, w, target)
    Z, r = np.zeros_like(b), b.copy()
    p, rr = r.copy(), float(np.sum(r * r))
    for _ in range(steps):
        Ap = _lift_sum(Phi, w, _density(Phi, p, nz))
        step = rr / float(np.sum(p * Ap))
        Z, r = Z + step * p, r - step * Ap
        rn = float(np.sum(r * r))
        if rn <= 1e-24 * float(np.sum(b * b)):
            break
        p, rr = r + (rn / rr) * p, rn
    ev, U = np.linalg.eigh(0.5 * (Z + Z.T))
    Z = (U * np.maximum(ev, 0.0)) @ U.T
    return Z / np.trace(Z)


def _normalised_exp(S: np.ndarray) -> np.ndarray:
    ev, U = np.linalg.eigh(0.5 * (S + S.T))
    Z = (U * np.exp(ev - ev.max())) @ U.T
    return Z / np.trace(Z)


def _log_psd(Z: np.ndarray, floor: float = 1e-6) -> np.ndarray:
    ev, U = np.linalg.eigh(Z)
    return (U * np.log(np.maximum(ev, 0.0) + floor)) @ U.T


def _band_edge(fd: _FrequencyData, lam: np.ndarray, quantile: float = 0.99) -> float:
    """|omega| below which ``quantile`` of the dual density's mass lies [rad/s]."""
    order = np.argsort(np.abs(fd.omega))
    mass = np.cumsum(lam[order])
    return float(np.abs(fd.omega[order][min(np.searchsorted(mass, quantile * mass[-1]),
                                              len(order) - 1)]))


def _default_basis(edge: float, pairs: int, reals: int, span: float):
    """Butterworth pairs of order ``2 pairs`` at ``edge`` and real poles log-spaced over
    ``edge/span .. edge/2``."""
    order = 2 * pairs
    pair_poles = [edge * np.exp(1j * np.pi * (2 * k + order + 1) / (2 * order))
                  for k in range(order)]
    pair_poles = [p for p in pair_poles if p.imag > 0]
    real_poles = list(np.geomspace(edge / span, edge / 2, reals)) if reals else []
    return multiplier_basis(real_poles, pair_poles)


def _realization(A: np.ndarray, B: np.ndarray, Z: np.ndarray, nz: int):
    """``W = Z^(1/2) (phi (x) I_nz)`` as (A_W, B_W, C_W), scaled to ``||W||_2 = 1``; returns
    it and its norm before scaling (the Gramian by a Lyapunov equation)."""
    AW, BW = np.kron(A, np.eye(nz)), np.kron(B, np.eye(nz))
    ev, U = np.linalg.eigh(0.5 * (Z + Z.T))
    CW = (U * np.sqrt(np.maximum(ev, 0.0))) @ U.T
    G = sla.solve_continuous_lyapunov(AW, -BW @ BW.T)
    res = np.linalg.norm(AW @ G + G @ AW.T + BW @ BW.T) / np.linalg.norm(BW @ BW.T)
    if not res <= RESIDUAL_RTOL:
        raise SolverError(f"multiplier bound: Gramian residual {res:.2e}", status="residual")
    norm2 = float(np.trace(CW @ G @ CW.T))
    return (AW, BW, CW / np.sqrt(norm2)), norm2


def certified_lower_bound(P, nmeas: int, ncon: int, nz2: int,
                          weights: tuple[float, float] = (0.6, 0.4),
                          h2_strictly_proper: bool = False, design: YoulaDesign | None = None,
                          grid_exponent: int = 12, iterations: int = 40, step: float = 1.5,
                          pairs: int = 6, reals: int = 8, span: float = 500.0,
                          band_edge: float | None = None, input_noise: float = INPUT_NOISE,
                          central: CentralController | None = None) -> CertifiedLowerBound:
    """Certified lower bound of the mixed index over all stabilizing K (rational multiplier).

    See the module docstring. The multiplier is fitted on a grid of ``2**grid_exponent``
    points (its quality only; the bound itself is computed by Riccati equations).

    Parameters
    ----------
    P, nmeas, ncon, nz2, weights, h2_strictly_proper
        As for :func:`paperlib.synthesis.youla.youla_h2hinf`; ``alpha1, alpha2 > 0``.
    design : YoulaDesign, optional
        Start of the dual (its Q); pass a good design (see
        :func:`paperlib.synthesis.youla.mixed_lower_bound`).
    grid_exponent : int, default 12
        Grid of the fit and the ascent (10..18).
    iterations : int, default 40
        Exponentiated-gradient steps on Z (0..10000).
    step : float, default 1.5
        Their step, relative to the largest eigenvalue of the supergradient (> 0).
    pairs, reals : int, default 6 and 8
        Complex pairs (Butterworth, at ``band_edge``) and real poles of the basis (0..40,
        not both 0).
    span : float, default 500
        The real poles are log-spaced over ``band_edge/span .. band_edge/2`` (> 2).
    band_edge : float, optional
        [rad/s]; default: where 99 % of the gridded dual density's mass lies below.
    input_noise, central
        As for :func:`paperlib.synthesis.youla.youla_h2hinf`.

    Returns
    -------
    CertifiedLowerBound

    Raises
    ------
    ValueError
        A bad argument, named; ``alpha1 = 0`` (use :func:`multiplier_h2_bound`) or a singular
        problem (see :func:`multiplier_h2_bound`).
    NotStabilizableError
        No stabilizing central controller.
    SolverError
        A Riccati or Lyapunov equation failed or left a residual above
        :data:`RESIDUAL_RTOL`.

    Examples
    --------
    >>> lb = certified_lower_bound(P, 1, 1, 2, (0.6, 0.4), True, design=d)   # doctest: +SKIP
    >>> lb.value <= d.index                                                 # doctest: +SKIP
    True
    """
    t_start = time.perf_counter()
    a1, a2 = _check_weights(weights)
    if a1 == 0:
        raise ValueError("weights: alpha1 = 0 needs no multiplier (use multiplier_h2_bound)")
    check_int("grid_exponent", grid_exponent, 10, 18)
    check_int("iterations", iterations, 0, 10_000)
    check_positive("step", step)
    check_int("pairs", pairs, 0, 40)
    check_int("reals", reals, 0, 40)
    if pairs + reals == 0:
        raise ValueError("pairs = reals = 0 is out of range: allowed pairs + reals >= 1")
    check_positive("span", span)
    if span <= 2:
        raise ValueError(f"span = {span!r} is out of range: allowed > 2")
    if band_edge is not None:
        check_positive("band_edge", band_edge)
    P, nz, nzi = _checked_problem(_as_statespace(P), nmeas, ncon, nz2, (a1, a2),
                                  h2_strictly_proper)
    parts = _partition(P, nmeas, ncon)
    _check_regular(parts, nzi, nz2, a2)
    cc = central_controller(P, nmeas, ncon, input_noise) if central is None else central
    M = 2 ** grid_exponent
    fd = _frequency_data(parts, cc, nzi, nz2, M, _grid_center(_loop_blocks(parts, cc)[0]))
    lam, V, Q = _start(fd, design, cc, a1, a2, M, h2_strictly_proper)
    edge = _band_edge(fd, lam) if band_edge is None else float(band_edge)
    A, B = _default_basis(edge, pairs, reals, span)
    Phi = _basis_grid(A, B, fd.omega)
    Z, grid_value, it = _ascent(fd, Phi, _target(fd, lam, Q), a1, a2, h2_strictly_proper,
                                iterations, step)
    W, norm2 = _realization(A, B, Z, nzi)
    bound = multiplier_h2_bound(P, nmeas, ncon, nz2, (a1, a2), h2_strictly_proper, W)
    return CertifiedLowerBound(value=bound.value, grid_estimate=float(grid_value), bound=bound,
                               multiplier_states=W[0].shape[0], multiplier_norm=norm2,
                               band_edge=edge, iterations=it, weights=(a1, a2),
                               wall_time=time.perf_counter() - t_start)


def _start(fd, design, cc, a1, a2, M, sp, steps: int = 10, rate: float = 4.0):
    """The gridded dual's density lambda after a few ascent steps, and its Q (as in
    :func:`paperlib.synthesis.youla.mixed_lower_bound`)."""
    lam, V = _initial_dual(fd, design, cc, a1, M)
    best, (lam, V, Q), _ = _dual_ascent(fd, lam, V, a1, a2, sp, steps, rate)
    if Q is None:
        raise InfeasibleError("the H2 channel has a feedthrough that no controller cancels "
                              "(pass h2_strictly_proper=True)", status="infeasible")
    return lam, V, Q


def _target(fd: _FrequencyData, lam: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``lambda u u^H`` per unit d omega/(2 pi): u the top left singular vectors at Q."""
    F = fd.F1 + Q[:, None, None] * fd.G
    U = np.linalg.svd(F)[0][:, :, 0]
    dens = lam.shape[0] * lam / fd.jacobian
    return dens[:, None, None] * np.einsum("ma,mb->mab", U, np.conj(U))


def _ascent(fd, Phi, target, a1, a2, sp, iterations, step):
    """Fit Z to the target, then exponentiated-gradient ascent of the gridded dual in Z;
    returns the best Z, its gridded value and the steps taken."""
    nz = target.shape[1]
    Z = _fit(fd, Phi, target)
    S = _log_psd(Z)

    def value(Zk):
        Lam = _density(Phi, Zk, nz)
        return _over_feedthrough(fd, lambda d: _multiplier_min(fd, Lam, a1, a2, d), a2, sp)
    val, Q = value(Z)
    best, bestZ, it = val, Z, 0
    for it in range(1, iterations + 1):
        G = _gradient(fd, Phi, Q, a1)
        S = S + step * G / np.linalg.eigvalsh(G)[-1]
        Zk = _normalised_exp(S)
        val, Q = value(Zk)
        if val > best:
            best, bestZ = val, Zk
    return bestZ, best, it
