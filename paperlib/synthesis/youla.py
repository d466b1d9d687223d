"""The true mixed H2/H-inf optimum by Youla-Kucera Q-parameterization (paper ref. [2]).

The paper's mixed design (eq. 33) and its scaled variant (eq. 40-41) tie the H2 and H-inf
Lyapunov matrices together, so their index is only an upper bound of the mixed optimum
(Remark 1 calls the conservatism an open issue). Here the optimum itself is approached from
above. Around a stabilizing observer-based central controller (Riccati state feedback F and
Kalman gain L) every stabilizing controller is ``K = lft(J, Q)`` with Q stable, and the
closed loop is affine in Q (Boyd & Barratt 1991; Hindi, Hassibi & Boyd 1998)::

    T(Q) = T1 + T2 Q T3            (w -> z, T1 the central loop)

For one control input and one measurement (the paper's plant) Q is scalar, so
``T(Q)^T = T1^T + Q (T2 T3)^T``; with ``Q = theta_0 + sum_k theta_k phi_k`` on a fixed stable
basis (orthonormal Takenaka-Malmquist functions with real poles, :func:`orthonormal_basis`)
the basis filters act on the outputs of a fixed system and T(Q)^T has the fixed realization
``(A, B, C(theta), D(theta))`` with C and D affine in theta. Then

- the H-inf channel, with its own constraint, either the bounded-real lemma in
  ``(P_inf, mu, theta)`` (``hinf_method="brl"``, an LMI of size ``n_fixed + nw N``; its cost
  grows like N^3.5 and Clarabel stopped short of the optimum on the beam: 0.1178 against
  0.1169 sampled on the same 12 functions), or sampled in frequency
  (``hinf_method="sampled"``: ``sigma_max(T(j omega_i))^2 <= mu`` at log-spaced frequencies,
  an LMI of size 2 (nz + nw) each, solved by Clarabel directly), with cutting planes at the
  peaks of the loop until its exact norm (:func:`paperlib.norms.hinf_norm` of the
  parameterized realization) is within :data:`CUT_RTOL` of the sampled level; the level
  reported is that exact norm;
- the H2 channel: with A and B fixed its Gramian Wc is fixed and ``||T_2||_2^2 =
  trace(C(theta) Wc C(theta)')`` exactly: the Gramian LMI ``[[Wc^-1, C'], [C, Z]] >= 0`` with
  its own Lyapunov matrix, written as the second-order cone it reduces to (strictly proper
  part, or with theta_0 fixed so that the feedthrough vanishes);

and ``alpha1 mu + alpha2 nu`` is minimised with no common Lyapunov matrix. Each finite basis
gives a controller of order ``n + N`` (J and the N basis states), reduced to a minimal
realization and verified (:func:`paperlib.norms.verify`): its *achieved* index is an upper
bound of the true optimum that falls as the basis grows. The single objectives are the
weights (1, 0) and (0, 1). :func:`mixed_lower_bound` estimates the optimum from below over
all stabilizing controllers (frequency-domain Lagrange dual on a grid, :class:`YoulaLowerBound`:
the grid value converges from above, so it is not a bound by itself); the certified bound
built from it is :func:`paperlib.synthesis.multiplier.certified_lower_bound`.

Numerics: the closed loop is time scaled (``s = w0 s'``, w0 the geometric mean of its pole
magnitudes) and each channel's outputs are scaled so that the central loop's norm is 1, the
fixed part is balanced and truncated at relative Hankel singular value
:data:`TRUNCATION_RTOL` (only numerically non-minimal states), and the whole realization is
diagonally balanced once more so that the BRL's Lyapunov matrix is O(1).
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from functools import partial

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from ..errors import InfeasibleError, NotStabilizableError, SolverError, VerificationError
from ..norms import h2_norm, hinf_norm, is_stable, verify
from ..validate import check_int, check_positive
from .preprocess import _as_statespace, _balance_vector, _partition

__all__ = ["CentralController", "YoulaBasis", "YoulaDesign", "central_controller",
           "orthonormal_basis", "log_spaced_poles", "youla_h2hinf", "mixed_lower_bound",
           "YoulaLowerBound", "TRUNCATION_RTOL",
           "INPUT_NOISE", "SOLVER_TOL"]

#: Relative Hankel singular value below which a state of the fixed part (central loop and
#: T2 T3) is truncated before the SDP: such states change no transfer function by more than
#: 1e-10 relative (round-off of the stacked realization, which is not minimal).
TRUNCATION_RTOL = 1e-10

#: Default fictitious process noise on u for the Kalman filter, relative to the size of B1:
#: the exogenous inputs of a plant such as the beam do not excite its rigid-body modes, and a
#: filter designed for them alone leaves those poles at s = 0.
INPUT_NOISE = 1e-3

#: Clarabel tolerance (gap and feasibility) of the Youla SDP.
SOLVER_TOL = 1e-9

#: Cutting planes of the sampled H-inf constraint stop when the loop's exact norm is within
#: this relative distance of the sampled level.
CUT_RTOL = 1e-5

#: Most cutting-plane rounds before a sampled design is given up (SolverError).
MAX_CUTS = 30

#: Looser tolerance of a second attempt of the sampled problem (Clarabel stopped with
#: InsufficientProgress at SOLVER_TOL on SGC 1997's H-inf problem); the design is verified
#: either way.
RETRY_TOL = 1e-7

#: Relative slack of the verification of a Youla design against its SDP levels (the SDP is
#: solved on a truncated realization and to :data:`SOLVER_TOL`).
VERIFY_RTOL = 1e-4


@dataclass(frozen=True)
class YoulaBasis:
    """Orthonormal basis of stable scalar functions ``phi_k`` (plus the constant).

    ``phi(s) = (sI - A)^-1 B`` with ``A + A' = -B B'`` (the controllability Gramian is I, so
    the phi_k are orthonormal in H2).

    Attributes
    ----------
    poles : tuple of float
        The real poles ``-p_k`` are given as ``p_k > 0`` [rad/s], one per function.
    A, B : numpy.ndarray
        N x N and N x 1 realization.
    """

    poles: tuple[float, ...]
    A: np.ndarray
    B: np.ndarray

    @property
    def size(self) -> int:
        """N, the number of dynamic basis functions (theta has N + 1 entries)."""
        return len(self.poles)


def log_spaced_poles(n: int, low: float, high: float) -> tuple[float, ...]:
    """``n`` poles log-spaced over ``[low, high]`` rad/s (cycled as a generalized basis).

    Raises
    ------
    ValueError
        ``n`` not in [0, 10000], ``low`` or ``high`` not finite > 0, or ``low > high``.

    Examples
    --------
    >>> log_spaced_poles(3, 1e-2, 1e2)
    (0.01, 1.0, 100.0)
    """
    check_int("n", n, 0, 10_000)
    check_positive("low", low)
    check_positive("high", high)
    if low > high:
        raise ValueError(f"low = {low!r} is out of range: allowed <= high = {high!r}")
    if n == 0:
        return ()
    if n == 1:
        return (float(np.sqrt(low * high)),)
    return tuple(float(p) for p in np.geomspace(low, high, n))


def orthonormal_basis(poles) -> YoulaBasis:
    """Takenaka-Malmquist basis: ``phi_k = sqrt(2 p_k)/(s + p_k) prod_{j<k} (s - p_j)/(s + p_j)``.

    Repeated poles give the Laguerre functions; distinct poles a generalized orthonormal
    basis (GOBF) spanning ``1/(s + p_k)``. Realized as the cascade of all-pass sections
    (lower triangular ``A``), input-normal.

    Parameters
    ----------
    poles : sequence of float
        ``p_k > 0`` [rad/s].

    Raises
    ------
    ValueError
        A pole not finite and > 0.

    Examples
    --------
    >>> b = orthonormal_basis([1.0, 10.0])
    >>> bool(np.allclose(b.A + b.A.T, -b.B @ b.B.T))
    True
    """
    p = [float(x) for x in poles]
    for i, x in enumerate(p):
        check_positive(f"poles[{i}]", x)
    n = len(p)
    A, B = np.zeros((n, n)), np.zeros((n, 1))
    for k in range(n):
        A[k, k] = -p[k]
        B[k, 0] = np.sqrt(2 * p[k])
        for j in range(k):
            A[k, j] = -2.0 * np.sqrt(p[k] * p[j])
    return YoulaBasis(tuple(p), A, B)


@dataclass(frozen=True)
class CentralController:
    """Observer-based central controller and its Youla parameterization.

    ``J`` has inputs ``[y; v]`` and outputs ``[u; r]``: ``xh' = (A + B2 F + L C2) xh - L y +
    B2 v``, ``u = F xh + v``, ``r = y - C2 xh``; ``K = lft(J, Q)`` (``v = Q r``) stabilizes
    the plant for every stable Q, and ``Q = 0`` is the central controller.

    Attributes
    ----------
    F, L : numpy.ndarray
        State feedback (``A + B2 F`` stable) and observer gain (``A + L C2`` stable).
    J : control.StateSpace
    input_noise : float
        Fictitious noise on u used for L (relative to ||B1||).
    """

    F: np.ndarray
    L: np.ndarray
    J: ct.StateSpace
    input_noise: float


def central_controller(P, nmeas: int, ncon: int, input_noise: float = INPUT_NOISE,
                       control_weight: float = 1e-6) -> CentralController:
    """Riccati state feedback and Kalman filter for the plant, with noise on u for the filter.

    F is the LQR gain for ``||C1 x + D12 u||^2`` with ``R = D12'D12 + (control_weight
    ||D12||)^2 I``; L is the Kalman gain for the process noise ``B1 w + input_noise ||B1||
    B2/||B2|| w_u`` and the measurement noise ``D21 w`` (the same relative regularisation of
    its covariance). Neither needs to be good: Q corrects the loop; they only have to
    stabilize it.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs [w; u], outputs [z; y].
    nmeas, ncon : int
        Sizes of y (last outputs) and u (last inputs).
    input_noise : float, default :data:`INPUT_NOISE`
        Relative size of the fictitious input noise (>= 0).
    control_weight : float, default 1e-6
        Relative regularisation of R and of the measurement noise covariance (>= 0).

    Returns
    -------
    CentralController

    Raises
    ------
    ValueError
        Bad ``nmeas``, ``ncon``, ``input_noise`` or ``control_weight``; D22 != 0.
    NotStabilizableError
        A Riccati equation has no stabilizing solution, or the loop is not stable.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1], [1, 0]])
    >>> c = central_controller(P, 1, 1)
    >>> bool((1 + c.F[0, 0]) < 0 and (1 + c.L[0, 0]) < 0)
    True
    """
    check_positive("input_noise", input_noise, allow_zero=True)
    check_positive("control_weight", control_weight, allow_zero=True)
    P = _as_statespace(P)
    d = _partition(P, nmeas, ncon)
    A, B1, B2, C1, C2 = d["A"], d["B1"], d["B2"], d["C1"], d["C2"]
    D12, D21 = d["D12"], d["D21"]
    n = A.shape[0]
    F = _lqr(A, B2, C1, D12, control_weight)
    nb = np.linalg.norm(B1) or 1.0
    Bn = np.hstack([B1, input_noise * nb * B2 / (np.linalg.norm(B2) or 1.0)])
    Dn = np.hstack([D21, np.zeros((C2.shape[0], B2.shape[1]))])
    L = _lqr(A.T, C2.T, Bn.T, Dn.T, control_weight).T
    for name, M in (("A + B2 F", A + B2 @ F), ("A + L C2", A + L @ C2)):
        if not is_stable(ct.ss(M, np.zeros((n, 1)), np.zeros((1, n)), 0)):
            raise NotStabilizableError(f"central controller: {name} is not stable")
    Aj = A + B2 @ F + L @ C2
    ny, nu = C2.shape[0], B2.shape[1]
    J = ct.ss(Aj, np.hstack([-L, B2]), np.vstack([F, -C2]),
              np.block([[np.zeros((nu, ny)), np.eye(nu)], [np.eye(ny), np.zeros((ny, nu))]]))
    return CentralController(F, L, J, float(input_noise))


def _lqr(A, B, C, D, rel) -> np.ndarray:
    """Gain F (u = F x) of ``min ||C x + D u||^2 + r^2 ||u||^2`` by the stabilizing ARE."""
    nd = np.linalg.norm(D)
    r = (rel * (nd if nd > 0 else 1.0)) ** 2
    R = D.T @ D + r * np.eye(B.shape[1])
    if np.linalg.matrix_rank(R) < B.shape[1]:
        R = R + (np.finfo(float).eps * max(np.linalg.norm(C) ** 2, 1.0)) * np.eye(B.shape[1])
    try:
        X = sla.solve_continuous_are(A, B, C.T @ C, R, s=C.T @ D)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise NotStabilizableError(f"central controller: Riccati equation failed ({exc})") \
            from None
    return -np.linalg.solve(R, B.T @ X + D.T @ C)


@dataclass(frozen=True)
class _Channel:
    """Fixed realization of one channel's transposed closed loop, affine in theta.

    ``T(theta)^T = C(theta) (sI - A)^-1 B + D(theta)`` with ``C(theta) = C0 + sum_k theta_k
    Ck`` (k = 0..N, ``Ck`` stacked in ``Cs``), likewise D; in scaled coordinates (time
    ``w0``, output scale ``scale``).
    """

    A: np.ndarray
    B: np.ndarray
    C0: np.ndarray
    Cs: np.ndarray     # (N + 1, nw, nstates)
    D0: np.ndarray
    Ds: np.ndarray     # (N + 1, nw, nz)
    scale: float
    truncated: int


def _loop_blocks(parts: dict, cc: CentralController):
    """(A_G, B_w, B_v, C_z, C_r): the central loop with v (Q's output) and r (its input)."""
    A, B1, B2, C1, C2 = parts["A"], parts["B1"], parts["B2"], parts["C1"], parts["C2"]
    D12, D21 = parts["D12"], parts["D21"]
    F, L = cc.F, cc.L
    AG = np.block([[A, B2 @ F], [-L @ C2, A + B2 @ F + L @ C2]])
    Bw = np.vstack([B1, -L @ D21])
    Bv = np.vstack([B2, B2])
    Cz = np.hstack([C1, D12 @ F])
    Cr = np.hstack([C2, -C2])
    return AG, Bw, Bv, Cz, Cr


def _fixed_part(parts: dict, cc: CentralController, rows: slice) -> ct.StateSpace:
    """``[T1, T2 T3]`` of the z rows (inputs [w_a; w_b], output z), balanced and truncated."""
    AG, Bw, Bv, Cz, Cr = _loop_blocks(parts, cc)
    Cz, D11, D12, D21 = Cz[rows], parts["D11"][rows], parts["D12"][rows], parts["D21"]
    m = AG.shape[0]
    Z = np.zeros((m, m))
    # x1: T1 (w_a); x3: T3 (w_b -> r); x2: T2 (r -> z)
    A = np.block([[AG, Z, Z], [Z, AG, Z], [Z, Bv @ Cr, AG]])
    nw = Bw.shape[1]
    B = np.block([[Bw, np.zeros((m, nw))], [np.zeros((m, nw)), Bw],
                  [np.zeros((m, nw)), Bv @ D21]])
    C = np.hstack([Cz, D12 @ Cr, Cz])
    D = np.hstack([D11, D12 @ D21])
    return ct.ss(A, B, C, D)


def _truncate(S: ct.StateSpace) -> tuple[ct.StateSpace, int]:
    """Balanced truncation at relative Hankel singular value :data:`TRUNCATION_RTOL`."""
    hsv = ct.hsvd(S)
    keep = int(np.sum(hsv > TRUNCATION_RTOL * hsv[0])) if hsv.size and hsv[0] > 0 else 0
    if keep == 0:
        return ct.ss(np.zeros((0, 0)), np.zeros((0, S.ninputs)), np.zeros((S.noutputs, 0)),
                     S.D), S.nstates
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # slycot lowers the order to the minimal one itself
        R = ct.balred(S, keep, method="truncate")
    return R, S.nstates - R.nstates


def _channel(parts: dict, cc: CentralController, rows: slice, basis: YoulaBasis,
             w0: float, norm: str) -> _Channel:
    """The transposed closed loop of the z rows, affine in theta, time and output scaled."""
    S, dropped = _truncate(_fixed_part(parts, cc, rows))
    nw = parts["B1"].shape[1]
    As, Bs, Cst, Dst = S.A.T, S.C.T, S.B.T, S.D.T     # transpose: input zeta, output 2 nw
    Ct1, Cm, Dt1, Dm = Cst[:nw], Cst[nw:], Dst[:nw], Dst[nw:]
    N, r = basis.size, As.shape[0]
    Iq = np.eye(nw)
    KB = np.kron(Iq, basis.B)
    A = np.block([[As, np.zeros((r, nw * N))], [KB @ Cm, np.kron(Iq, basis.A)]])
    B = np.vstack([Bs, KB @ Dm])
    ns = r + nw * N
    C0 = np.hstack([Ct1, np.zeros((nw, nw * N))])
    Cs = np.zeros((N + 1, nw, ns))
    Cs[0, :, :r] = Cm
    for k in range(N):
        e = np.zeros((1, N))
        e[0, k] = 1.0
        Cs[k + 1, :, r:] = np.kron(Iq, e)
    Ds = np.zeros((N + 1,) + Dt1.shape)
    Ds[0] = Dm
    # time scaling s = w0 s' (H-inf unchanged, H2^2 divided by w0) and output scaling
    q = 1.0 / np.sqrt(w0)
    A, B, C0, Cs = A / w0, B * q, C0 * q, Cs * q
    t = _balance_vector(A, B, np.vstack([C0, *Cs]))
    A, B, C0, Cs = A * t[None, :] / t[:, None], B / t[:, None], C0 * t[None, :], Cs * t
    T1 = ct.ss(A, B, C0, Dt1)
    level = hinf_norm(T1) if norm == "inf" else h2_norm(T1, strictly_proper=True)
    scale = 1.0 / level if np.isfinite(level) and level > 0 else 1.0
    return _Channel(A, B * scale, C0, Cs, Dt1 * scale, Ds * scale, scale, dropped)



@dataclass(frozen=True)
class YoulaDesign:
    """A verified Youla design: controller, achieved norms, SDP levels, basis, timings.

    Attributes
    ----------
    K : control.StateSpace
        Controller ``u = K y`` (minimal balanced realization of ``lft(J, Q)``).
    closed_loop : control.StateSpace
        ``P.lft(K)``.
    weights : tuple of float
        (alpha1, alpha2) of the index ``alpha1 gamma1^2 + alpha2 gamma2^2``.
    gamma1, gamma2 : float or None
        Achieved H-inf norm of z_inf and H2 norm of z_2 (None for a channel not designed).
    gamma1_bound, gamma2_bound : float or None
        Levels of the Youla SDP (``sqrt(mu)``, ``sqrt(nu)``).
    index, index_bound : float
        Achieved index (an upper bound of the true optimum) and the SDP's.
    theta : numpy.ndarray
        Q's coefficients (constant first).
    basis : YoulaBasis
    controller_order : int
        States of K after the minimal realization (at most n + N).
    truncated_states : int
        States of the fixed part dropped before the SDP (non-minimal ones).
    status : str
        Solver status.
    iterations : int
    solve_time, wall_time : float
        Clarabel time and the whole call's time [s].
    dual : float
        Clarabel's dual objective of the (last) SDP in index units, NaN where cvxpy does not
        expose it: a claim about *this basis* (and, sampled, these frequencies) only, never a
        bound of the true optimum (that is :func:`mixed_lower_bound`).
    verification : str
        :meth:`paperlib.norms.Verification.summary`.
    """

    K: ct.StateSpace
    closed_loop: ct.StateSpace
    weights: tuple[float, float]
    gamma1: float | None
    gamma2: float | None
    gamma1_bound: float | None
    gamma2_bound: float | None
    index: float
    index_bound: float
    theta: np.ndarray
    basis: YoulaBasis
    controller_order: int
    truncated_states: int
    status: str
    iterations: int
    solve_time: float
    wall_time: float
    dual: float
    verification: str


def _hinf_constraint(ch: _Channel, theta, mu, margin: float):
    """Bounded-real lemma of the transposed channel: ``||T||_inf^2 <= mu`` (squared form)."""
    n, p, m = ch.A.shape[0], ch.C0.shape[0], ch.B.shape[1]
    X = cp.Variable((n, n), symmetric=True)
    C = ch.C0 + sum(theta[k] * ch.Cs[k] for k in range(ch.Cs.shape[0]))
    D = ch.D0 + sum(theta[k] * ch.Ds[k] for k in range(ch.Ds.shape[0]))
    M = cp.bmat([[ch.A.T @ X + X @ ch.A, X @ ch.B, C.T],
                 [ch.B.T @ X, -np.eye(m), D.T],
                 [C, D, -mu * np.eye(p)]])
    M = 0.5 * (M + M.T)
    return [M << -margin * np.eye(n + m + p)]


def _feedthrough_free_theta0(ch: _Channel, size: int) -> float:
    """The theta_0 (Q(inf)) that makes the H2 channel's feedthrough D0 + theta_0 D_0 vanish.

    Raises
    ------
    InfeasibleError
        No such theta_0: the H2 norm is infinite for every controller.
    """
    Dm, D0 = ch.Ds[0].reshape(-1), ch.D0.reshape(-1)
    if not np.any(Dm):
        t0 = 0.0
    else:
        t0 = float(-(Dm @ D0) / (Dm @ Dm))
    if np.linalg.norm(D0 + t0 * Dm) > 1e-12 * max(np.linalg.norm(D0), np.linalg.norm(Dm), 1.0):
        raise InfeasibleError("the H2 channel has a feedthrough that no controller cancels "
                              "(pass h2_strictly_proper=True to bound its strictly proper part)",
                              status="infeasible")
    return t0


def _gramian_factor(ch: _Channel) -> np.ndarray:
    """R with R R' = Wc, the controllability Gramian of the fixed (A, B)."""
    Wc = sla.solve_continuous_lyapunov(ch.A, -ch.B @ ch.B.T)
    w, V = np.linalg.eigh(0.5 * (Wc + Wc.T))
    return V * np.sqrt(np.clip(w, 0.0, None))[None, :]


def _h2_expression(ch: _Channel, theta):
    """``||T||_2^2`` of the strictly proper part: trace(C Wc C'), fixed Gramian Wc = R R'."""
    R = _gramian_factor(ch)
    C = ch.C0 + sum(theta[k] * ch.Cs[k] for k in range(ch.Cs.shape[0]))
    return cp.sum_squares(C @ R)


def _check_weights(weights) -> tuple[float, float]:
    ok = isinstance(weights, (tuple, list)) and len(weights) == 2
    if ok:
        try:
            a1, a2 = float(weights[0]), float(weights[1])
        except (TypeError, ValueError):
            ok = False
    if not ok or not (np.isfinite(a1) and np.isfinite(a2) and a1 >= 0 and a2 >= 0
                      and a1 + a2 > 0):
        raise ValueError(f"weights = {weights!r} is out of range: allowed (alpha1, alpha2) "
                         "with alpha1, alpha2 >= 0 and alpha1 + alpha2 > 0")
    return a1, a2


def _checked_problem(P, nmeas: int, ncon: int, nz2: int, weights: tuple[float, float],
                     h2_strictly_proper: bool) -> tuple[ct.StateSpace, int, int]:
    """(P as a StateSpace, nz, nz_inf) after the checks shared by the design and the bound.

    Raises
    ------
    ValueError
        ``h2_strictly_proper`` not a bool, ``nmeas`` or ``ncon`` not 1, ``nz2`` not in
        [0, nz], or a weighted channel without rows.
    """
    if not isinstance(h2_strictly_proper, bool):
        raise ValueError(f"h2_strictly_proper = {h2_strictly_proper!r} is out of range: "
                         "allowed True or False")
    P = _as_statespace(P)
    check_int("nmeas", nmeas, 1, 1)
    check_int("ncon", ncon, 1, 1)
    nz = P.noutputs - nmeas
    check_int("nz2", nz2, 0, nz)
    nzi = nz - nz2
    if (weights[0] > 0 and nzi == 0) or (weights[1] > 0 and nz2 == 0):
        raise ValueError(f"nz2 = {nz2} leaves a weighted channel empty (weights {weights!r}, "
                         f"nz = {nz})")
    return P, nz, nzi


def _time_scale(AG: np.ndarray, basis: YoulaBasis) -> float:
    mags = np.abs(np.concatenate([np.linalg.eigvals(AG), -np.asarray(basis.poles)]))
    mags = mags[mags > 1e-12 * mags.max()] if mags.size and mags.max() > 0 else mags
    return float(np.sqrt(mags.min() * mags.max())) if mags.size else 1.0


def youla_h2hinf(P, nmeas: int, ncon: int, nz2: int, basis: YoulaBasis,
                 weights: tuple[float, float] = (0.6, 0.4), h2_strictly_proper: bool = False,
                 input_noise: float = INPUT_NOISE,
                 central: CentralController | None = None, hinf_method: str = "brl",
                 samples_per_decade: int = 20, hinf_max: float | None = None) -> YoulaDesign:
    """Minimise ``alpha1 ||T_inf||_inf^2 + alpha2 ||T_2||_2^2`` over Q in the basis span.

    Separate Lyapunov matrices for the two channels (the mixed problem of paper eq. 28-29
    without the common-Lyapunov restriction of eq. 33). ``weights = (1, 0)`` is the H-inf
    problem (eq. 26), ``(0, 1)`` the H2 problem (eq. 27).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs [w; u], outputs [z_inf; z_2; y], one u and one y.
    nmeas, ncon : int
        1 and 1 (Q is scalar; other sizes raise).
    nz2 : int
        Rows of the H2 channel (last rows of z), 0..nz; the H-inf channel is the rest.
    basis : YoulaBasis
        Q = theta_0 + sum_k theta_k phi_k (:func:`orthonormal_basis`).
    weights : (float, float)
        (alpha1, alpha2) >= 0, not both 0.
    h2_strictly_proper : bool
        Bound the H2 norm of the strictly proper part of the H2 channel (the engine's
        convention); otherwise its feedthrough must vanish.
    input_noise : float
        Fictitious input noise of the central controller's filter
        (:func:`central_controller`).
    central : CentralController, optional
        A central controller to re-use (else computed).
    hinf_method : {"brl", "sampled"}
        H-inf constraint: bounded-real lemma or frequency samples with cutting planes (see
        the module docstring).
    samples_per_decade : int
        Initial frequency samples per decade of the sampled constraint (2..1000).
    hinf_max : float, optional
        The constrained form (paper eq. 28): minimise gamma2 subject to gamma1 <= hinf_max;
        ``weights`` are then ignored (the result's are (0, 1)).

    Returns
    -------
    YoulaDesign
        Verified (with ``hinf_max``, also gamma1 <= hinf_max within the verification slack).

    Raises
    ------
    ValueError
        A bad argument (named), nmeas or ncon not 1, or a designed channel that is empty.
    NotStabilizableError
        No stabilizing central controller.
    InfeasibleError
        The solver declared the SDP infeasible (e.g. an H2 feedthrough that Q cannot cancel).
    SolverError
        The solver failed or stopped inaccurately with a controller that does not verify.
    VerificationError
        The reconstructed controller fails :func:`paperlib.norms.verify`.

    Examples
    --------
    >>> d = youla_h2hinf(P, 1, 1, 2, orthonormal_basis(log_spaced_poles(8, 1e-3, 1e3)))  # doctest: +SKIP
    >>> d.index <= d.index_bound * (1 + 1e-4)                                         # doctest: +SKIP
    True
    """
    t_start = time.perf_counter()
    a1, a2 = _check_weights(weights)
    if not isinstance(basis, YoulaBasis):
        raise TypeError(f"basis must be a YoulaBasis, got {type(basis).__name__}")
    if hinf_method not in ("brl", "sampled"):
        raise ValueError(f"hinf_method = {hinf_method!r} is out of range: allowed 'brl' or "
                         "'sampled'")
    check_int("samples_per_decade", samples_per_decade, 2, 1000)
    if hinf_max is not None:        # the constrained form (eq. 28): min gamma2 s.t. gamma1 <= c
        check_positive("hinf_max", hinf_max)
        a1, a2 = 0.0, 1.0
    want_inf = a1 > 0 or hinf_max is not None
    P, nz, nzi = _checked_problem(P, nmeas, ncon, nz2, (float(want_inf), a2),
                                  h2_strictly_proper)
    parts = _partition(P, nmeas, ncon)
    cc = central_controller(P, nmeas, ncon, input_noise) if central is None else central
    w0 = _time_scale(_loop_blocks(parts, cc)[0], basis)
    theta = cp.Variable(basis.size + 1)
    cons, obj, chans, dropped = [], 0, {}, 0
    margin = 10 * SOLVER_TOL
    sampled = None
    if want_inf:
        ch = _channel(parts, cc, slice(0, nzi), basis, w0, "inf")
        mu = cp.Variable(nonneg=True)
        if hinf_method == "brl":
            cons += _hinf_constraint(ch, theta, mu, margin)
            if hinf_max is not None:
                cons.append(mu <= (hinf_max * ch.scale) ** 2)
        else:
            sampled = _Sampling.build(parts, cc, slice(0, nzi), basis, samples_per_decade)
        obj = obj + a1 * mu / ch.scale ** 2
        chans["inf"], dropped = (ch, mu), dropped + ch.truncated
    if a2 > 0:
        ch = _channel(parts, cc, slice(nzi, nz), basis, w0, "2")
        nu_expr = _h2_expression(ch, theta)
        if not h2_strictly_proper:
            theta0 = _feedthrough_free_theta0(ch, basis.size)
            cons.append(theta[0] == theta0)
        obj = obj + a2 * nu_expr * (w0 / ch.scale ** 2)
        chans["2"], dropped = (ch, nu_expr), dropped + ch.truncated
    iterations = solve_time = 0.0
    cuts = 0
    dual = float("nan")
    if sampled is None:
        prob = cp.Problem(cp.Minimize(obj), cons)
        status = _solve(prob, basis.size)
        iterations, solve_time = prob.solver_stats.num_iters or 0, prob.solver_stats.solve_time
        th = np.asarray(theta.value, dtype=float).copy()
        mu_val = float(chans["inf"][1].value) if "inf" in chans else None
        nu_val = float(chans["2"][1].value) if "2" in chans else None
        dual = _dual_objective(prob)
    else:
        ch1 = chans["inf"][0]
        h2 = None
        if "2" in chans:
            ch2 = chans["2"][0]
            R = _gramian_factor(ch2)
            c0 = (ch2.C0 @ R).reshape(-1)
            Cmat = np.stack([(C @ R).reshape(-1) for C in ch2.Cs], axis=1)
            h2 = (a2 * w0 / ch2.scale ** 2, c0, Cmat)
        t0 = theta0 if ("2" in chans and not h2_strictly_proper) else None
        while True:
            mu_max = None if hinf_max is None else (hinf_max * ch1.scale) ** 2
            res = _solve_direct(sampled, ch1.scale, a1 / ch1.scale ** 2, h2, t0, basis.size,
                                mu_max)
            iterations += res.iterations
            solve_time += res.solve_time
            level = float(np.sqrt(res.mu))
            exact = _channel_hinf(ch1, res.theta)
            if exact <= level * (1 + CUT_RTOL):
                break
            cuts += 1
            if not sampled.cut(res.theta, level / ch1.scale):
                break          # no peak left to cut: the level is the loop's exact norm
            if cuts > MAX_CUTS:
                raise SolverError(f"Youla SDP (basis {basis.size}): sampled H-inf level "
                                  f"{level / ch1.scale:.6g} below the loop's norm "
                                  f"{exact / ch1.scale:.6g} after {cuts} cutting-plane "
                                  "rounds", status="cutting planes did not converge")
        th, status, dual = res.theta.copy(), res.status, res.dual
        mu_val = max(res.mu, exact ** 2)        # the level of the parameterized loop itself
        nu_val = float(np.sum((h2[1] + h2[2] @ th) ** 2)) if h2 is not None else None
    g1b = g2b = None
    if "inf" in chans:
        g1b = float(np.sqrt(max(mu_val, 0.0)) / chans["inf"][0].scale)
    if "2" in chans:
        g2b = float(np.sqrt(max(nu_val, 0.0) * w0) / chans["2"][0].scale)
    if hinf_max is not None and g1b > hinf_max * (1 + VERIFY_RTOL):
        raise VerificationError(f"Youla design (basis {basis.size}): H-inf level {g1b:.6g} "
                                f"above hinf_max = {hinf_max:.6g}", status="hinf_max exceeded")
    if "2" in chans and not h2_strictly_proper:
        th[0] = theta0       # exactly: a 1e-10 residue would make the H2 norm infinite
    for K in _controllers(cc, basis, th):
        v = verify(P, K, nz_inf=nzi if nzi else None, nz2=nz2 if nz2 else None,
                   gamma1_bound=g1b, gamma2_bound=g2b, rtol=VERIFY_RTOL,
                   h2_strictly_proper=h2_strictly_proper)
        if v.ok:
            break
    if not v.ok:
        err = SolverError if status != cp.OPTIMAL else VerificationError
        raise err(f"Youla design (basis {basis.size}) failed verification: "
                  + "; ".join(v.failures), status=v.failures[0] if status == cp.OPTIMAL
                  else status)
    g1 = v.gamma1 if "inf" in chans else None
    g2 = v.gamma2 if "2" in chans else None
    index = a1 * (g1 or 0.0) ** 2 + a2 * (g2 or 0.0) ** 2
    index_bound = a1 * (g1b or 0.0) ** 2 + a2 * (g2b or 0.0) ** 2
    return YoulaDesign(K=K, closed_loop=v.closed_loop, weights=(a1, a2), gamma1=g1, gamma2=g2,
                       gamma1_bound=g1b, gamma2_bound=g2b, index=float(index),
                       index_bound=float(index_bound), theta=th, basis=basis,
                       controller_order=K.nstates, truncated_states=dropped, status=status,
                       iterations=int(iterations), solve_time=float(solve_time),
                       wall_time=time.perf_counter() - t_start, dual=dual,
                       verification=v.summary())


def _solve(prob: cp.Problem, size: int) -> str:
    """Clarabel at :data:`SOLVER_TOL`; typed errors for failures."""
    try:
        prob.solve(solver=cp.CLARABEL, tol_gap_abs=SOLVER_TOL, tol_gap_rel=SOLVER_TOL,
                   tol_feas=SOLVER_TOL, max_iter=300)
    except cp.error.SolverError as exc:
        raise SolverError(f"Youla SDP (basis {size}): {exc}", status="solver_error") from None
    status = prob.status
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise InfeasibleError(f"Youla SDP (basis {size}) infeasible", status=status)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise SolverError(f"Youla SDP (basis {size}) not solved", status=status)
    return status


def _channel_hinf(ch: _Channel, theta: np.ndarray) -> float:
    """H-inf norm of the parameterized channel (scaled units) at theta."""
    C = ch.C0 + np.tensordot(theta, ch.Cs, axes=1)
    D = ch.D0 + np.tensordot(theta, ch.Ds, axes=1)
    return hinf_norm(ct.ss(ch.A, ch.B, C, D))


def _dual_objective(prob: cp.Problem) -> float:
    """Clarabel's dual objective (its ``obj_val_dual``), NaN where cvxpy does not expose it."""
    extra = getattr(prob.solver_stats, "extra_stats", None)
    val = getattr(extra, "obj_val_dual", None) if extra is not None else None
    return float(val) if val is not None else float("nan")


def _controllers(cc: CentralController, basis: YoulaBasis, theta: np.ndarray):
    """``lft(J, Q)``: first its minimal, diagonally balanced realization, then (if that one
    fails verification: minreal's tolerance removed a state that mattered, seen with basis
    poles at 1e-5 rad/s) the full one of order n + N, diagonally balanced."""
    N = basis.size
    if N:
        Q = ct.ss(basis.A, basis.B, theta[1:].reshape(1, N), [[theta[0]]])
    else:
        Q = ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[theta[0]]])
    K = cc.J.lft(Q)
    K = ct.ss(K.A, K.B, K.C, K.D)
    scale = float(np.linalg.norm(np.block([[K.A, K.B], [K.C, K.D]])))
    Km = ct.minreal(K, tol=1e-12 * scale, verbose=False) if K.nstates else K
    for R in (Km, K) if Km.nstates < K.nstates else (K,):
        if R.nstates:
            t = _balance_vector(R.A, R.B, R.C)
            R = ct.ss(R.A * t[None, :] / t[:, None], R.B / t[:, None], R.C * t[None, :], R.D)
        yield R


# ---------------------------------------------------------------------------------------
# lower bound: the frequency-domain Lagrange dual of the mixed problem
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _FrequencyData:
    """T1, T2 T3 of both channels on the grid ``s_j = j a cot(phi_j / 2)`` of the unit circle."""

    omega: np.ndarray
    jacobian: np.ndarray         # |s + a|^2 / (2 a): d omega / d phi
    jacobian_factor: np.ndarray  # (s + a) / sqrt(2 a), outer, |.|^2 = jacobian
    F1: np.ndarray               # (M, nzi, nw)  H-inf channel, Q = 0
    G: np.ndarray                # (M, nzi, nw)  T2 T3 of the H-inf channel
    S1: np.ndarray               # (M, nz2, nw)  H2 channel (strictly proper part at Q = 0)
    H: np.ndarray                # (M, nz2, nw)
    S1inf: np.ndarray            # (nz2, nw) its feedthrough
    Hinf: np.ndarray             # (nz2, nw) D12 D21 of the H2 channel (times Q(inf))


@dataclass(frozen=True)
class YoulaLowerBound:
    """A lower bound of ``min alpha1 gamma1^2 + alpha2 gamma2^2`` over all stabilizing K.

    The frequency-domain Lagrange dual: for every density ``lambda >= 0`` with unit mass on
    the unit circle and unit vectors ``v(omega)``, ``||T_inf||_inf^2 >= int lambda ||T_inf v||^2``,
    so the index is at least the optimum of a weighted H2 problem in Q, whose infimum over
    all stable Q is computed exactly (Wiener-Hopf: spectral factor of the weight by the
    cepstrum, causal projection) on a uniform grid of the unit circle (bilinear map
    ``s = a (1 + z)/(1 - z)``). lambda is improved by exponentiated-gradient ascent (the dual
    function is concave in it); every iterate gives a valid bound, the largest is returned.

    The value on a finite grid is *not* a bound by itself (it converges from above);
    :attr:`guarded` subtracts twice the measured grid error and is what callers should use.

    Attributes
    ----------
    value : float
        The dual function on the grid (an overestimate of the continuous one).
    coarse_value : float
        The same dual variables evaluated on a grid of half the points (the discretisation
        check: ``grid_change`` is their relative difference).
    grid_change : float
    grid_points : int
    center : float
        ``a`` of the bilinear map [rad/s].
    iterations : int
    weights : tuple of float
    wall_time : float
    """

    value: float
    coarse_value: float
    grid_change: float
    grid_points: int
    center: float
    iterations: int
    weights: tuple[float, float]
    wall_time: float

    @property
    def extrapolated(self) -> float:
        """First-order Richardson limit ``2 value - coarse_value`` of the gridded dual.

        The gridded value converges from *above* like 1/M (the log singularities of the
        weight at the zeros of T2 T3 on the axis): measured on the beam at alpha1 = 0.6,
        2^15..2^17 points gave 0.0167537, 0.0167457, 0.0167412 with half-grid differences
        1.5e-5, 7.5e-6, 3.7e-6, and this limit 0.0167387, 0.0167382, 0.0167375. An
        estimate, not a bound.
        """
        return 2.0 * self.value - self.coarse_value

    @property
    def guarded(self) -> float:
        """``value - 2 |coarse_value - value|``: the gridded dual less twice its measured grid
        error (the observed error is about once that difference), the number to use as
        the lower bound. Still not a rigorous certificate: it rests on the measured
        1/M convergence."""
        return self.value - 2.0 * abs(self.coarse_value - self.value)


def _frequency_data(parts: dict, cc: CentralController, nzi: int, nz2: int, M: int,
                    a: float) -> _FrequencyData:
    AG, Bw, Bv, Cz, Cr = _loop_blocks(parts, cc)
    D11, D12, D21 = parts["D11"], parts["D12"], parts["D21"]
    nw, nz = Bw.shape[1], Cz.shape[0]
    loop = ct.ss(AG, np.hstack([Bw, Bv]), np.vstack([Cz, Cr]),
                 np.block([[D11, D12], [D21, np.zeros((1, 1))]]))
    phi = 2 * np.pi * (np.arange(M // 2) + 0.5) / M
    omega = a / np.tan(phi / 2)          # s = a (1 + z) / (1 - z), z = exp(j phi)
    R = np.moveaxis(np.asarray(loop(1j * omega)), -1, 0)        # (M/2, nz + 1, nw + 1)
    R = np.concatenate([R, np.conj(R[::-1])])                   # omega_{M-1-j} = -omega_j
    omega = np.concatenate([omega, -omega[::-1]])
    T1, T2, T3 = R[:, :nz, :nw], R[:, :nz, nw:], R[:, nz:, :nw]
    GG = T2 @ T3
    zi, z2 = slice(0, nzi), slice(nzi, nzi + nz2)
    S1inf, Hinf = D11[z2], D12[z2] @ D21
    return _FrequencyData(omega, (omega ** 2 + a ** 2) / (2 * a),
                          (1j * omega + a) / np.sqrt(2 * a), T1[:, zi], GG[:, zi],
                          T1[:, z2] - S1inf, GG[:, z2], S1inf, Hinf)


def _causal_part(h: np.ndarray) -> np.ndarray:
    """Projection on the nonnegative Fourier modes (grid values in, grid values out)."""
    M = h.shape[0]
    X = np.fft.fft(h) / M
    X[M // 2:] = 0.0
    return np.fft.ifft(X) * M


def _outer_factor(w: np.ndarray) -> np.ndarray:
    """Outer Omega with |Omega|^2 = w on the circle (cepstrum)."""
    M = w.shape[0]
    X = np.fft.fft(np.log(w)) / M
    Y = np.zeros_like(X)
    Y[0] = X[0] / 2
    Y[1:M // 2] = X[1:M // 2]
    return np.exp(np.fft.ifft(Y) * M)


def _h2_terms(fd: _FrequencyData, a2: float, d: float):
    """The H2 channel's share (A, B, C) of the pointwise quadratic ``A |R|^2 + 2 Re(conj(R) B)
    + C`` in ``Q = d + R``: its strictly proper part ``S1 + d (H - H(inf)) + R H``, which
    decays for every d (written with Q itself, each term would diverge like omega^2)."""
    S0 = fd.S1 + d * (fd.H - fd.Hinf[None])
    w = a2 * fd.jacobian
    return (w * np.sum(np.abs(fd.H) ** 2, axis=(1, 2)),
            w * np.sum(S0 * np.conj(fd.H), axis=(1, 2)),
            w * np.sum(np.abs(S0) ** 2, axis=(1, 2)))


def _wiener_hopf(fd: _FrequencyData, A: np.ndarray, B: np.ndarray, C: np.ndarray, d: float):
    """min over stable R of the grid mean of ``A |R|^2 + 2 Re(conj(R) B) + C`` (spectral
    factor and causal projection); returns (value, Q = d + R on the grid)."""
    # A = jacobian x (bounded weight): the jacobian's outer factor (s + a)/sqrt(2a) has a pole
    # at z = 1 (omega = inf) and is known exactly; the cepstrum is taken of the rest only
    Om = fd.jacobian_factor * _outer_factor(np.maximum(A / fd.jacobian, 1e-300))
    h = B / np.conj(Om)
    hp = _causal_part(h)
    value = float(np.mean(C) - np.mean(np.abs(hp) ** 2))
    return value, d - hp / Om


def _weighted_h2_min(fd: _FrequencyData, lam: np.ndarray, V: np.ndarray, a1: float,
                     a2: float, d: float):
    """min over stable Q of ``a1 sum_j lam_j ||F_j V_j||^2 + a2 ||S - S(inf)||_2^2`` with
    Q(inf) replaced by the free number d. Returns (value, Q on the grid)."""
    M = lam.shape[0]
    A = np.zeros(M)
    B = np.zeros(M, dtype=complex)
    C = np.zeros(M)
    if a1 > 0:
        fv = np.einsum("mij,mj->mi", fd.F1 + d * fd.G, V)
        gv = np.einsum("mij,mj->mi", fd.G, V)
        w = a1 * lam * M
        A += w * np.sum(np.abs(gv) ** 2, axis=1)
        B += w * np.sum(fv * np.conj(gv), axis=1)
        C += w * np.sum(np.abs(fv) ** 2, axis=1)
    if a2 > 0:
        A2, B2, C2 = _h2_terms(fd, a2, d)
        A, B, C = A + A2, B + B2, C + C2
    return _wiener_hopf(fd, A, B, C, d)


def _over_feedthrough(fd: _FrequencyData, evaluate, a2: float, strictly_proper: bool):
    """``evaluate(d)`` (value, Q) minimised over Q(inf) = d where it is free, at the d that
    cancels the H2 channel's feedthrough otherwise ((inf, None) if none does)."""
    if a2 == 0 or not np.any(fd.Hinf):
        return evaluate(0.0)
    if strictly_proper:
        # the value is a convex quadratic in d and the minimiser Q affine in d: three
        # evaluations give both at the best d
        (f0, q0), (f1, q1), (f2, q2) = (evaluate(x) for x in (-1.0, 0.0, 1.0))
        curv = f0 + f2 - 2 * f1
        d = -(f2 - f0) / (2 * curv) if curv > 0 else 0.0
        value = f1 + d * (f2 - f0) / 2 + d * d * curv / 2
        Q = q1 + d * (q2 - q0) / 2 + d * d * (q0 + q2 - 2 * q1) / 2
        return float(value), Q
    # the H2 channel's feedthrough S1inf + Q(inf) Hinf must vanish
    d = float(np.linalg.lstsq(fd.Hinf.reshape(-1, 1), -fd.S1inf.reshape(-1), rcond=None)[0][0])
    if np.linalg.norm(fd.S1inf + d * fd.Hinf) > 1e-12 * max(np.linalg.norm(fd.S1inf), 1.0):
        return float("inf"), None
    return evaluate(d)


def _dual_value(fd: _FrequencyData, lam, V, a1, a2, strictly_proper: bool):
    """The dual function at (lam, V), minimised over Q (and over Q(inf) where it is free)."""
    return _over_feedthrough(fd, partial(_weighted_h2_min, fd, lam, V, a1, a2), a2,
                             strictly_proper)


def _grid_center(AG: np.ndarray) -> float:
    """Bilinear-map center a that resolves every loop pole best: max over a of
    min_p 2 a |Re p| / (|Im p|^2 + a^2) (the pole's distance from the circle, in angle)."""
    p = np.linalg.eigvals(AG)
    cands = np.geomspace(max(np.abs(p).min(), 1e-8), max(np.abs(p).max(), 1e-8), 400)
    score = [np.min(2 * c * np.abs(p.real) / (p.imag ** 2 + p.real ** 2 + c ** 2))
             for c in cands]
    return float(cands[int(np.argmax(score))])


def _top_directions(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest singular value squared and right singular vector of each F_j."""
    w, U = np.linalg.eigh(np.conj(np.swapaxes(F, 1, 2)) @ F)
    return w[:, -1], U[:, :, -1]


def mixed_lower_bound(P, nmeas: int, ncon: int, nz2: int,
                      weights: tuple[float, float] = (0.6, 0.4),
                      h2_strictly_proper: bool = False, design: YoulaDesign | None = None,
                      grid_exponent: int = 16, iterations: int = 10, step: float = 4.0,
                      center: float | None = None, input_noise: float = INPUT_NOISE,
                      central: CentralController | None = None) -> YoulaLowerBound:
    """Lower bound of the mixed index over *all* stabilizing controllers (Lagrange dual).

    See :class:`YoulaLowerBound`. The dual variables start from ``design``'s loop (lambda
    where its H-inf channel is near its peak, v its top singular directions) if given; pass
    a good design whenever the H-inf channel is weighted: started from the central loop, ten
    steps gave 0.386 on SGC 1997's H-inf problem (optimum 9.508), from an 8-function Youla
    design 9.498.

    Parameters
    ----------
    P, nmeas, ncon, nz2, weights, h2_strictly_proper
        As for :func:`youla_h2hinf`.
    design : YoulaDesign, optional
        Starting point of the dual variables.
    grid_exponent : int, default 16
        The grid of the unit circle has ``2**grid_exponent`` points (10..22).
    iterations : int, default 10
        Exponentiated-gradient steps on lambda (0..100000).
    step : float, default 4.0
        Step of the ascent (relative to the gradient's maximum), > 0.
    center : float, optional
        ``a`` of the bilinear map [rad/s]; default: the value that resolves the loop's
        poles best (:func:`_grid_center`).
    input_noise, central
        As for :func:`youla_h2hinf`.

    Returns
    -------
    YoulaLowerBound

    Raises
    ------
    ValueError
        A bad argument, named.
    NotStabilizableError
        No stabilizing central controller.

    Examples
    --------
    >>> lb = mixed_lower_bound(P, 1, 1, 2, (0.6, 0.4))       # doctest: +SKIP
    >>> lb.value <= youla_design.index                         # doctest: +SKIP
    True
    """
    t_start = time.perf_counter()
    a1, a2 = _check_weights(weights)
    check_int("grid_exponent", grid_exponent, 10, 22)
    check_int("iterations", iterations, 0, 100_000)
    check_positive("step", step)
    if center is not None:
        check_positive("center", center)
    P, nz, nzi = _checked_problem(P, nmeas, ncon, nz2, (a1, a2), h2_strictly_proper)
    parts = _partition(P, nmeas, ncon)
    cc = central_controller(P, nmeas, ncon, input_noise) if central is None else central
    a = _grid_center(_loop_blocks(parts, cc)[0]) if center is None else float(center)
    M = 2 ** grid_exponent
    fd = _frequency_data(parts, cc, nzi, nz2, M, a)
    lam, V = _initial_dual(fd, design, cc, a1, M)
    best, (lam_b, V_b, _), it = _dual_ascent(fd, lam, V, a1, a2, h2_strictly_proper,
                                             iterations, step)
    best_vars = (lam_b, V_b)
    coarse = _coarse_value(P, nmeas, ncon, nzi, nz2, parts, cc, a, M, best_vars, a1, a2,
                           h2_strictly_proper)
    return YoulaLowerBound(value=float(best), coarse_value=float(coarse),
                           grid_change=float(abs(best - coarse) / abs(best)) if best else 0.0,
                           grid_points=M, center=a, iterations=it, weights=(a1, a2),
                           wall_time=time.perf_counter() - t_start)


def _dual_ascent(fd: _FrequencyData, lam: np.ndarray, V: np.ndarray, a1: float, a2: float,
                 strictly_proper: bool, iterations: int, step: float):
    """Exponentiated-gradient ascent of the gridded dual in lambda (V: the top right singular
    directions at each step's Q). Returns (best value, (lam, V, Q) there, steps taken); the
    value is -inf and Q None when no Q(inf) makes the H2 norm finite."""
    best, best_vars, it = -np.inf, (lam, V, None), 0
    for it in range(iterations + 1):
        val, Q = _dual_value(fd, lam, V, a1, a2, strictly_proper)
        if Q is None:
            break
        if val > best:
            best, best_vars = val, (lam, V, Q)
        if a1 == 0 or it == iterations:
            break
        F = fd.F1 + Q[:, None, None] * fd.G
        g = np.sum(np.abs(np.einsum("mij,mj->mi", F, V)) ** 2, axis=1)
        lam = lam * np.exp(step * (g - g.max()) / g.max())
        lam = np.maximum(lam / lam.sum(), 1e-300)
        lam = lam / lam.sum()
        V = _top_directions(F)[1]
    return best, best_vars, it


def _initial_dual(fd: _FrequencyData, design: YoulaDesign | None, cc: CentralController,
                  a1: float, M: int):
    if a1 == 0 or fd.F1.shape[1] == 0:
        return np.full(M, 1.0 / M), np.zeros((M, fd.F1.shape[2]), dtype=complex)
    if design is not None:
        b = design.basis
        s = 1j * fd.omega
        phi = np.linalg.solve(s[:, None, None] * np.eye(b.size)[None] - b.A[None],
                              np.broadcast_to(b.B.astype(complex), (M, b.size, 1)))[:, :, 0] \
            if b.size else np.zeros((M, 0))
        Q = design.theta[0] + phi @ design.theta[1:]
    else:
        Q = np.zeros(M)
    sig2, V = _top_directions(fd.F1 + Q[:, None, None] * fd.G)
    lam = np.exp(50.0 * (sig2 / sig2.max() - 1.0))
    return lam / lam.sum(), V


def _coarse_value(P, nmeas, ncon, nzi, nz2, parts, cc, a, M, dual_vars, a1, a2, sp) -> float:
    """The dual function at the same dual variables on every second grid point."""
    fd2 = _frequency_data(parts, cc, nzi, nz2, M // 2, a)
    lam, V = dual_vars
    # the coarse grid's points are the fine grid's j = 2i + 1/2 ... interpolate by pairs
    lam2 = lam.reshape(-1, 2).sum(axis=1)
    V2 = V.reshape(M // 2, 2, -1)[:, 0, :]
    return _dual_value(fd2, lam2 / lam2.sum(), V2, a1, a2, sp)[0]


# ---------------------------------------------------------------------------------------
# frequency-sampled H-inf constraint with cutting planes
# ---------------------------------------------------------------------------------------
def basis_response(basis: YoulaBasis, omega: np.ndarray) -> np.ndarray:
    """``phi_k(j omega)`` for every frequency (rows) and basis function (columns), in closed
    form (the product of all-pass sections of :func:`orthonormal_basis`).

    Examples
    --------
    >>> b = orthonormal_basis([2.0])
    >>> complex(basis_response(b, np.array([0.0]))[0, 0]) == (2.0 / 2.0) ** 0.5 + 0j
    True
    """
    s = 1j * np.asarray(omega, dtype=float)[:, None]
    p = np.asarray(basis.poles, dtype=float)[None, :]
    if p.size == 0:
        return np.zeros((s.shape[0], 0), dtype=complex)
    allpass = (s - p) / (s + p)
    prior = np.concatenate([np.ones((s.shape[0], 1)), np.cumprod(allpass, axis=1)[:, :-1]],
                           axis=1)
    return np.sqrt(2 * p) / (s + p) * prior


def _loop_response(parts: dict, cc: CentralController, rows: slice, omega: np.ndarray):
    """(T1, T2 T3) of the z rows at j omega, shapes (len, nz_rows, nw)."""
    AG, Bw, Bv, Cz, Cr = _loop_blocks(parts, cc)
    D11, D12, D21 = parts["D11"], parts["D12"], parts["D21"]
    nw, nz = Bw.shape[1], Cz.shape[0]
    loop = ct.ss(AG, np.hstack([Bw, Bv]), np.vstack([Cz, Cr]),
                 np.block([[D11, D12], [D21, np.zeros((1, 1))]]))
    R = np.moveaxis(np.asarray(loop(1j * np.asarray(omega, dtype=float))).reshape(
        nz + 1, nw + 1, -1), -1, 0)
    T1, T2, T3 = R[:, :nz, :nw], R[:, :nz, nw:], R[:, nz:, :nw]
    return T1[:, rows], (T2 @ T3)[:, rows]


def _peak_frequencies(parts, cc, rows, basis, theta, omega_dense, F1d, Gd, level,
                      count: int = 6) -> list[float]:
    """Frequencies of the local maxima of sigma_max(T(j omega)) above ``level`` (refined)."""
    Phi = basis_response(basis, omega_dense)
    Q = theta[0] + Phi @ theta[1:]
    sig = np.linalg.norm(F1d + Q[:, None, None] * Gd, ord=2, axis=(1, 2))
    idx = [i for i in range(1, len(sig) - 1) if sig[i] >= sig[i - 1] and sig[i] >= sig[i + 1]]
    idx = sorted(idx, key=lambda i: -sig[i])[:count]
    out = []
    for i in idx:
        lo, hi = np.log(omega_dense[i - 1]), np.log(omega_dense[i + 1])

        def neg(lw):
            w = np.array([np.exp(lw)])
            f1, g = _loop_response(parts, cc, rows, w)
            q = theta[0] + basis_response(basis, w) @ theta[1:]
            return -np.linalg.norm(f1[0] + q[0] * g[0], 2)
        r = minimize_scalar(neg, bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-10})
        if -r.fun > level:
            out.append(float(np.exp(r.x)))
    return out


@dataclass
class _Sampling:
    """Frequencies of the sampled H-inf constraint and the loop's response there."""

    parts: dict
    cc: CentralController
    rows: slice
    basis: YoulaBasis
    omega: np.ndarray
    F1: np.ndarray
    G: np.ndarray
    dense: np.ndarray
    F1d: np.ndarray
    Gd: np.ndarray

    @classmethod
    def build(cls, parts, cc, rows, basis, per_decade: int) -> "_Sampling":
        AG = _loop_blocks(parts, cc)[0]
        mags = np.abs(np.concatenate([np.linalg.eigvals(AG), np.asarray(basis.poles)]))
        mags = mags[mags > 0]
        lo, hi = mags.min() / 100, mags.max() * 100
        decades = np.log10(hi / lo)
        omega = np.geomspace(lo, hi, int(per_decade * decades) + 1)
        dense = np.geomspace(lo, hi, int(40 * per_decade * decades) + 1)
        F1, G = _loop_response(parts, cc, rows, omega)
        F1d, Gd = _loop_response(parts, cc, rows, dense)
        return cls(parts, cc, rows, basis, omega, F1, G, dense, F1d, Gd)

    def cut(self, theta, level: float) -> list[float]:
        """Add the loop's peaks above ``level`` (user units); return them."""
        new = _peak_frequencies(self.parts, self.cc, self.rows, self.basis,
                                np.asarray(theta, dtype=float), self.dense, self.F1d,
                                self.Gd, level)
        if new:
            w = np.array(new)
            f1, g = _loop_response(self.parts, self.cc, self.rows, w)
            self.omega = np.concatenate([self.omega, w])
            self.F1, self.G = np.concatenate([self.F1, f1]), np.concatenate([self.G, g])
        return new


def _svec(M: np.ndarray) -> np.ndarray:
    """Clarabel's scaled triangle vector of symmetric matrices (last two axes): the upper
    triangle column by column, off-diagonal entries times sqrt(2)."""
    n = M.shape[-1]
    iu, ju = [], []
    for j in range(n):
        for i in range(j + 1):
            iu.append(i)
            ju.append(j)
    iu, ju = np.array(iu), np.array(ju)
    w = np.where(iu == ju, 1.0, np.sqrt(2.0))
    return M[..., iu, ju] * w


def _embed(Re, Im, m, c) -> np.ndarray:
    """Real embedding of the Hermitian ``[[m I, T^H], [T, c I]]``, T = Re + j Im (batched)."""
    nz, nw = Re.shape[-2:]
    batch = Re.shape[:-2]
    Iw = np.broadcast_to(np.eye(nw), batch + (nw, nw)) * np.asarray(m)[..., None, None]
    Iz = np.broadcast_to(np.eye(nz), batch + (nz, nz)) * np.asarray(c)[..., None, None]
    ReT, ImT = np.swapaxes(Re, -1, -2), np.swapaxes(Im, -1, -2)
    X = np.concatenate([np.concatenate([Iw, ReT], -1), np.concatenate([Re, Iz], -1)], -2)
    Zw, Zz = np.zeros(batch + (nw, nw)), np.zeros(batch + (nz, nz))
    Y = np.concatenate([np.concatenate([Zw, -ImT], -1), np.concatenate([Im, Zz], -1)], -2)
    return np.concatenate([np.concatenate([X, -Y], -1), np.concatenate([Y, X], -1)], -2)


@dataclass(frozen=True)
class _DirectResult:
    theta: np.ndarray
    mu: float
    status: str
    iterations: int
    solve_time: float
    dual: float


def _solve_direct(sampling: "_Sampling", scale1: float, c1: float, h2: tuple | None,
                  theta0: float | None, size: int, mu_max: float | None = None) -> _DirectResult:
    """The sampled problem straight to Clarabel: x = [theta (N + 1), mu].

    Minimise ``c1 mu + c2 ||c0 + Cmat theta||^2`` (``h2 = (c2, c0, Cmat)``) subject to the
    sampled LMIs (PSD cones), mu >= 0, mu <= ``mu_max`` and theta_0 = ``theta0`` (if given).
    """
    import clarabel
    import scipy.sparse as sp
    N1 = size + 1
    nv = N1 + 2            # theta, mu, nu (the H2 epigraph variable)
    F1, G, Phi = sampling.F1, sampling.G, basis_response(sampling.basis, sampling.omega)
    nf = F1.shape[0]
    s = scale1
    zero = np.zeros(nf)
    const = _embed(s * F1.real, s * F1.imag, zero, np.ones(nf))
    coefs = np.zeros((nf, nv) + const.shape[1:])
    coefs[:, 0] = _embed(s * G.real, s * G.imag, zero, zero)
    for k in range(size):
        pr, pi = Phi[:, k].real[:, None, None], Phi[:, k].imag[:, None, None]
        coefs[:, k + 1] = _embed(s * (pr * G.real - pi * G.imag),
                                 s * (pr * G.imag + pi * G.real), zero, zero)
    coefs[:, N1] = _embed(np.zeros_like(F1.real), np.zeros_like(F1.real), np.ones(nf), zero)
    bv = _svec(const).reshape(-1)
    Av = -np.moveaxis(_svec(coefs), 1, 2).reshape(-1, nv)
    dim = const.shape[-1]
    rows_A, rows_b, cones = [], [], []
    if theta0 is not None:
        e = np.zeros((1, nv))
        e[0, 0] = 1.0
        rows_A.append(e)
        rows_b.append([theta0])
        cones.append(clarabel.ZeroConeT(1))
    e = np.zeros((1, nv))
    e[0, N1] = -1.0
    rows_A.append(e)
    rows_b.append([0.0])
    cones.append(clarabel.NonnegativeConeT(1))
    if mu_max is not None:             # mu <= mu_max (the constrained form)
        rows_A.append(-e)
        rows_b.append([mu_max])
        cones.append(clarabel.NonnegativeConeT(1))
    q = np.zeros(nv)
    q[N1] = c1
    if h2 is not None:     # ||(nu - 1, 2 (c0 + Cmat theta))|| <= nu + 1: nu >= ||c0 + Cmat theta||^2
        c2, c0, Cmat = h2
        q[N1 + 1] = c2
        soc = np.zeros((2 + c0.size, nv))
        soc[0, N1 + 1] = soc[1, N1 + 1] = -1.0
        soc[2:, :N1] = -2.0 * Cmat
        rows_A.append(soc)
        rows_b.append(np.concatenate([[1.0, -1.0], 2.0 * c0]))
        cones.append(clarabel.SecondOrderConeT(2 + c0.size))
    rows_A.append(Av)
    rows_b.append(bv)
    cones += [clarabel.PSDTriangleConeT(dim)] * nf
    A = sp.csc_matrix(np.vstack(rows_A))
    b = np.concatenate([np.asarray(r, dtype=float) for r in rows_b])
    Pm = np.zeros((nv, nv))
    const_obj = 0.0
    qn = float(np.max(np.abs(q)))          # objective of order 1
    for tol in (SOLVER_TOL, RETRY_TOL):
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
        settings.max_iter = 300
        settings.max_threads = 1
        # the embedded blocks are sparse; chordal decomposition of them stalled Clarabel
        settings.chordal_decomposition_enable = False
        solver = clarabel.DefaultSolver(sp.csc_matrix(np.triu(Pm)), q / qn, A, b, cones,
                                        settings)
        sol = solver.solve()
        status = str(sol.status)
        if "Infeasible" in status:
            raise InfeasibleError(f"Youla SDP (basis {size}) infeasible", status=status)
        if status in ("Solved", "AlmostSolved"):
            break
    else:
        raise SolverError(f"Youla SDP (basis {size}) not solved at tolerance {RETRY_TOL:g}",
                          status=status)
    x = np.asarray(sol.x, dtype=float)
    return _DirectResult(x[:N1], float(max(x[N1], 0.0)),
                         "optimal" if status == "Solved" else "optimal_inaccurate",
                         int(sol.iterations), float(sol.solve_time),
                         float(sol.obj_val_dual) * qn + const_obj)
