"""Verified LMI synthesis: H-inf, H2, mixed H2/H-inf and scaled-Lyapunov output feedback.

Paper sections 4-5 (eq. 25-41). Full-order dynamic output feedback through the change of
variables of Scherer, Gahinet & Chilali (1997), the paper's eq. (35)-(39) (there: R, S, K, L, M,
N; here: Y, X, Kh, Lh, Mh, Nh). Plant (paper eq. 22, python-control naming)::

    xdot = A x + B1 w + B2 u
    z    = C1 x + D11 w + D12 u          z = [z_inf; z_2] for the mixed problem
    y    = C2 x + D21 w                  (D22 = 0 is required)

and controller ``u = K y`` (``P.lft(K)`` is the closed loop w -> z).

Numerics: the plant is reduced to a minimal
realization, time scaled (s = w0 s') and input/output scaled; a loose probe solve of the same
problem then gives the levels and the Lyapunov variables X, Y, from which z is rescaled (levels
O(1)) and the states are transformed so that X and Y become equal and diagonal (a balancing
of the LMI's own Lyapunov variables: without it, X ~ 1e6 against Y ~ 1e-4 let the solver's
relative tolerance break [[Y, I], [I, X]] > 0 and the controllers failed verification). Every
strict LMI carries a margin tied to the solver tolerance; after the optimum a conditioning
stage relaxes the objective by ``relax`` and maximises the smallest eigenvalue of
[[Y, I], [I, X]] with the traces of the Lyapunov variables bounded by rho. With an H2
channel it first keeps X (and Nh) at the optimum and moves Y, Mh, Lh and the levels
(:class:`_FixedXProblem`: the margin then needs an n x n cone instead of a 2n x 2n one);
if that gives no verified design, X and Y move together, with rho and relax increased
adaptively when a candidate fails. The controller is reconstructed from a balanced
factorization of I - XY with linear solves and mapped back to the original coordinates.
Wherever Kh enters one LMI only (H-inf alone, H2 alone, and the mixed problem with
lyapunov_scale >= 1, where the H2 Lyapunov LMI is implied), it is eliminated by the
projection lemma: that LMI splits into two of size n + nw + nz instead of one of
2n + nw + nz, and Kh is recovered in closed form afterwards
(measured on the beam: 12-17 ms per interior-point iteration instead of 21-28 ms). Every
returned controller is verified on the *original* plant (:func:`paperlib.norms.verify`):
closed loop stable and achieved norms not above the LMI bounds.

The compiled cvxpy problems take the plant data as Parameters (DPP), so designs on plants of
the same dimensions (sweeps over weights, Lyapunov scale or readings of the paper) re-use
one compiled problem.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from .errors import (InfeasibleError, NotStabilizableError, SolverError, SynthesisError,
                     VerificationError)
from .norms import certainly_stable_eigenvalues, verify
from .validate import check_int as _check_int
from .validate import check_positive as _check_positive

__all__ = ["Design", "SynthesisOptions", "hinfsyn_lmi", "h2syn_lmi", "h2hinfsyn_lmi",
           "lmilab_options", "SynthesisError", "SolverError", "InfeasibleError",
           "NotStabilizableError", "VerificationError"]


MIN_WEIGHT = 1e-6   # smallest objective weight used for a level variable (see h2hinfsyn_lmi)

# --------------------------------------------------------------------------------------------
# options and result
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SynthesisOptions:
    """Numerical options of the LMI engine (all keyword options of the synthesis functions).

    Attributes
    ----------
    solver_tol : float
        Clarabel's ``tol_feas`` and, unless ``gap_tol`` is given, ``tol_gap_abs``/``tol_gap_rel``.
    gap_tol : float or None
        Duality-gap tolerance alone (the LMI Toolbox's "relative accuracy"); None = solver_tol.
    margin : float or None
        Margin of every strict LMI (``F < 0`` is imposed as ``F <= -margin I``).
        None means ``10 * solver_tol``, so a solver-tolerance violation cannot break strictness.
    relax : float
        Conditioning stage: the objective may exceed the optimum by this fraction
        (0.002 = 0.2 %; the H-inf level then rises by at most about 0.1 %).
    condition : bool
        Run the conditioning stage (bounded X, Y, maximal margin of [[Y, I], [I, X]]); with an
        H2 channel its fixed-X form first (``condition_fixed_x``).
    condition_tol : float
        Solver tolerance of the conditioning stage (it only needs a well-centred feasible
        point; at 1e-8 it crept for 140-200 iterations on the beam, at 1e-6 it took ~25).
    condition_gap_tol : float
        Duality-gap tolerance (absolute and relative, Clarabel stops at the first met) of
        the conditioning stage, whose objective is the margin t, while feasibility is still
        solved to ``condition_tol``. Measured on the beam (9 designs): 17-26 iterations
        instead of 25-51, bounds changed by less than the 0.2 % relaxation, every design
        verified. The stage is a centring step, not an exact maximisation: on the beam t is
        about 0.03 while Clarabel's feasibility test allows residuals of about
        ``condition_tol`` times trace(X) ~ 1e-2, and other solver settings (chordal
        decomposition without merging) returned points with t up to 0.13 in the same
        relaxed set. The returned t (``conditioning_margin``) was measured 4-9 % below the
        smallest eigenvalue of [[Y, I], [I, X]] at the returned point.
    condition_fixed_x : bool
        With an H2 channel, try the conditioning stage with X (and Nh) fixed at the optimum
        first (:class:`_FixedXProblem`: Y, Mh, Lh and the levels move, an n x n margin cone,
        trace(Y) <= the first rho factor times its value at the optimum); if it gives no
        verified design, the stage over X and Y together follows. Kh-eliminated structures
        only (H2 alone, mixed with lyapunov_scale >= 1). Without an H2 channel the margin
        already shares the cone of [[Y, I], [I, X]] > 0, so there is no cone to save; on the
        beam's H-inf design the fixed-X margin was 0.0023 against 0.011.
    rho_factors : tuple of float
        Conditioning stage bounds ``trace(X), trace(Y) <= rho`` with rho = factor times the
        larger trace of X and Y at the optimum (so the optimum itself satisfies the first
        bound), tried smallest first. X and Y are positive definite there, so the bound also
        gives ``X, Y <= rho I``. Two linear constraints instead of two n x n semidefinite
        cones: measured on the beam's mixed design (0.6, 0.4), together with the scaled
        relaxed row of :func:`_relaxed_row`, 21 conditioning iterations at 24.5 ms instead
        of 22 at 28.3 ms, cond(I - XY) 4.4e7 instead of 7.7e7.
    minreal, balance, io_scale : bool
        Plant preprocessing: minimal realization, diagonal (Osborne) state balancing,
        input/output scaling of u and y. Balancing is off by default: on the beam plant built
        from balanced weight realizations (:mod:`paperlib.plant`) it made every solve stop
        "optimal_inaccurate" (measured, see ``tests/benchmark_synthesis.py``); the
        realization the plant is built in matters more than a diagonal rescaling of it.
    time_scale : float or None
        Frequency w0 of the time scaling s = w0 s'; None picks the geometric mean of the
        slowest and fastest nonzero plant poles; 1.0 disables it.
    variable_radius : float or None
        Bound on the Euclidean norm of the decision vector (the LMI Toolbox's feasibility
        radius; None for no bound).
    max_iter : int
        Clarabel iteration limit.
    static_regularization : float
        Clarabel's ``static_regularization_constant`` (Clarabel's default, 1e-8). A failed
        solve is retried with 1e-6 (:data:`RETRY_REGULARIZATION`). Measured on the beam's
        mixed problem: with 1e-6 throughout, the dual residual stalled near 1e-8 and the
        objective crept down for 70-100 iterations, stopping 4-19 % above the optimum that
        1e-8 reaches in about 30 iterations.
    probe_lyapunov_scale : float or None
        Mixed problems only: take the scaling probe (z scaling and Lyapunov balancing) at this
        Lyapunov scale instead of the design's own ``lyapunov_scale``. A sweep over the scale
        then pays one probe per process instead of one per point (probes are cached per
        plant and problem), deterministically. Measured on the beam, weights (0.6, 0.4),
        12 scales in [0.1, 10], ``condition=False``: 12.3 s instead of 21.8 s; the optimum
        changed by -0.1 % to +1.7 % (largest at alpha = 0.3; an own probe is not better
        everywhere: at alpha = 0.1 it gave a 0.1 % higher optimum). None = own probe.
    verify_rtol : float
        Allowed relative excess of an achieved norm over its LMI bound (0.001 = 0.1 %).
    accept_inaccurate : bool
        Accept Clarabel's reduced-accuracy ("optimal_inaccurate") answers. Off by default;
        the design is verified either way.
    """

    solver_tol: float = 1e-8
    gap_tol: float | None = None
    margin: float | None = None
    relax: float = 2e-3
    condition: bool = True
    condition_tol: float = 1e-6
    condition_gap_tol: float = 1e-2
    condition_fixed_x: bool = True
    rho_factors: tuple[float, ...] = (2.0, 1e2, 1e4)
    minreal: bool = True
    balance: bool = False
    io_scale: bool = True
    time_scale: float | None = None
    variable_radius: float | None = None
    max_iter: int = 200
    static_regularization: float = 1e-8
    probe_lyapunov_scale: float | None = None
    verify_rtol: float = 1e-3
    accept_inaccurate: bool = False

    def __post_init__(self) -> None:
        _check_positive("solver_tol", self.solver_tol, upper=1.0)
        if self.gap_tol is not None:
            _check_positive("gap_tol", self.gap_tol, upper=1.0)
        if self.margin is not None:
            _check_positive("margin", self.margin, allow_zero=True)
        _check_positive("relax", self.relax, allow_zero=True, upper=1.0)
        _check_positive("condition_gap_tol", self.condition_gap_tol, upper=1.0)
        if not self.rho_factors or any(not np.isfinite(r) or r < 1 for r in self.rho_factors):
            raise ValueError(f"rho_factors = {self.rho_factors!r} is out of range: allowed a "
                             "non-empty tuple of finite values >= 1")
        _check_positive("static_regularization", self.static_regularization, upper=1e-2)
        _check_positive("verify_rtol", self.verify_rtol, allow_zero=True)
        if self.time_scale is not None:
            _check_positive("time_scale", self.time_scale)
        if self.variable_radius is not None:
            _check_positive("variable_radius", self.variable_radius)
        if self.probe_lyapunov_scale is not None:
            _check_positive("probe_lyapunov_scale", self.probe_lyapunov_scale)
        if not isinstance(self.max_iter, (int, np.integer)) or self.max_iter < 1:
            raise ValueError(f"max_iter = {self.max_iter!r} is out of range: allowed integer >= 1")

    @property
    def lmi_margin(self) -> float:
        """The margin actually used for strict LMIs."""
        return 10.0 * self.solver_tol if self.margin is None else self.margin


def lmilab_options(**overrides: Any) -> SynthesisOptions:
    """Options that emulate the 2005 MATLAB LMI Control Toolbox process (paper ref. [8]).

    The toolbox (``hinfmix``/``mincx``) worked on the raw realization, bounded the decision
    vector by a feasibility radius of 1e8 and stopped at a relative accuracy of 1e-2; it
    returned the LMI bounds, without a conditioning stage.
    """
    base = dict(solver_tol=1e-8, gap_tol=1e-2, condition=False, minreal=False, balance=False,
                io_scale=False, time_scale=1.0, variable_radius=1e8, accept_inaccurate=True)
    base.update(overrides)
    return SynthesisOptions(**base)


@dataclass(frozen=True)
class Design:
    """A verified controller and what the LMI certified about it.

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y`` (so ``P.lft(K)`` is the closed loop).
    closed_loop : control.StateSpace
        Closed loop w -> z of the original plant.
    gamma1_bound, gamma2_bound : float or None
        H-inf and H2 levels certified by the LMI (None where not applicable).
    gamma1, gamma2 : float or None
        Achieved H-inf norm of the z_inf rows and H2 norm of the z_2 rows, computed from the
        closed loop independently of the LMI (paper Remark 2).
    status : str
        Solver status of the stage that produced the controller.
    iterations : int
        Interior-point iterations, all stages.
    solve_time : float
        Solver time [s], all stages.
    wall_time : float
        Time of the whole call [s].
    diagnostics : dict
        Scaling used, cond(I - XY), fastest controller pole, conditioning stage used
        ("fixed X", "X and Y" or None for the optimum itself) and its margin, optimum before
        conditioning, verification summary.
    """

    K: ct.StateSpace
    closed_loop: ct.StateSpace
    gamma1_bound: float | None
    gamma2_bound: float | None
    gamma1: float | None
    gamma2: float | None
    status: str
    iterations: int
    solve_time: float
    wall_time: float
    diagnostics: dict = field(default_factory=dict)

    def summary(self) -> str:
        """One line with bounds and achieved values side by side."""
        parts = []
        for label, b, a in (("gamma1", self.gamma1_bound, self.gamma1),
                            ("gamma2", self.gamma2_bound, self.gamma2)):
            if a is not None or b is not None:
                parts.append(f"{label}: bound {_fmt(b)} achieved {_fmt(a)}")
        return "; ".join(parts) + f" ({self.status}, {self.iterations} it, {self.wall_time:.2f} s)"


def mixed_index(alpha1: float, alpha2: float, gamma1: float, gamma2: float) -> float:
    """The paper's index alpha1 gamma1^2 + alpha2 gamma2^2 (eq. 29/34)."""
    return float(alpha1 * gamma1 ** 2 + alpha2 * gamma2 ** 2)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"


def _options(options: dict) -> SynthesisOptions:
    names = {f.name for f in dataclasses.fields(SynthesisOptions)}
    unknown = sorted(set(options) - names)
    if unknown:
        raise TypeError(f"unknown synthesis option(s) {unknown}; allowed: {sorted(names)}")
    return SynthesisOptions(**options)


# --------------------------------------------------------------------------------------------
# plant validation and preprocessing
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Plant:
    """Partitioned and scaled plant; x = T x', s = w0 s', u = su u', y = sy y'."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    C2: np.ndarray
    D21: np.ndarray
    w0: float
    su: np.ndarray
    sy: np.ndarray
    info: dict
    zs: float = 1.0      # uniform scale of every z row (levels mu, nu scale by zs^2)

    @property
    def dims(self) -> tuple[int, int, int, int, int]:
        """(n, nw, nu, nz, ny)."""
        return (self.A.shape[0], self.B1.shape[1], self.B2.shape[1], self.C1.shape[0],
                self.C2.shape[0])


def _as_statespace(P: Any) -> ct.StateSpace:
    if isinstance(P, ct.TransferFunction):
        P = ct.ss(P)
    if not isinstance(P, ct.StateSpace):
        raise ValueError(f"P must be a control.StateSpace, got {type(P).__name__}")
    if not ct.isctime(P, strict=False):
        raise ValueError("P must be a continuous-time system (dt = 0)")
    for name in "ABCD":
        if not np.all(np.isfinite(getattr(P, name))):
            raise ValueError(f"P.{name} has non-finite entries")
    return P


def _partition(P: ct.StateSpace, nmeas: int, ncon: int) -> dict[str, np.ndarray]:
    _check_int("nmeas", nmeas, 1, P.noutputs - 1)
    _check_int("ncon", ncon, 1, P.ninputs - 1)
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    A, B, C, D = (np.asarray(getattr(P, k), dtype=float) for k in "ABCD")
    if np.any(D[nz:, nw:] != 0):
        raise ValueError("D22 (feedthrough from u to y) must be zero")
    return dict(A=A, B1=B[:, :nw], B2=B[:, nw:], C1=C[:nz], D11=D[:nz, :nw],
                D12=D[:nz, nw:], C2=C[nz:], D21=D[nz:, :nw])


def _check_stabilizable(A: np.ndarray, B2: np.ndarray, C2: np.ndarray) -> None:
    """PBH tests on the closed right half plane: (A, B2) stabilizable, (C2, A) detectable.

    Only eigenvalues that are not certainly stable are tested
    (:func:`paperlib.norms.certainly_stable_eigenvalues`: a round-off bound of each
    eigenvalue, invariant to the units of state and time). The rank test runs on the
    diagonally balanced data with a threshold relative to the blocks' own norms.
    """
    n = A.shape[0]
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    Ab, B2b, C2b = A * scale[None, :] / scale[:, None], B2 / scale[:, None], C2 * scale[None, :]
    lams, stable = certainly_stable_eigenvalues(A)
    for lam in lams[~stable]:
        M = Ab - lam * np.eye(n)
        for label, block in (("stabilizable through u", np.hstack([M, B2b])),
                             ("detectable through y", np.vstack([M, C2b]))):
            ref = max(np.linalg.norm(block, 2), np.finfo(float).tiny)
            if np.linalg.svd(block, compute_uv=False)[-1] <= PBH_RTOL * ref:
                raise NotStabilizableError(
                    f"the plant is not {label}: mode at s = {lam:.4g} fails the PBH test")


#: Relative smallest singular value of [A - lam I, B2] (or [A - lam I; C2]) below which a mode
#: is uncontrollable (unobservable); relative to the block's norm on the balanced data.
PBH_RTOL = 1e-10


def _balance_vector(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Diagonal state scaling t (x = diag(t) x') from Osborne balancing of [[A, B], [C, 0]]."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    N = n + max(m, p)
    Z = np.zeros((N, N))
    Z[:n, :n], Z[:n, n:n + m], Z[n:n + p, :n] = np.abs(A), np.abs(B), np.abs(C)
    _, (s, _) = sla.matrix_balance(Z, permute=False, separate=True)
    t = np.asarray(s[:n], dtype=float)
    return t / np.exp(np.mean(np.log(t)))


def _auto_time_scale(A: np.ndarray) -> float:
    mags = np.abs(np.linalg.eigvals(A))
    mags = mags[mags > 1e-6 * max(1.0, mags.max(initial=0.0))]
    return 1.0 if mags.size == 0 else float(np.sqrt(mags.min() * mags.max()))


def _prepare(P: ct.StateSpace, nmeas: int, ncon: int, opts: SynthesisOptions) -> _Plant:
    parts = _partition(P, nmeas, ncon)
    _check_stabilizable(parts["A"], parts["B2"], parts["C2"])
    info: dict[str, Any] = {"states": P.nstates}
    if opts.minreal and P.nstates > 0:
        Pm = ct.minreal(P, verbose=False)
        if Pm.nstates < P.nstates:
            parts = _partition(Pm, nmeas, ncon)
        info["states_minimal"] = Pm.nstates
    A, B1, B2, C1, C2 = (parts[k] for k in ("A", "B1", "B2", "C1", "C2"))
    if opts.balance:
        t = _balance_vector(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
        A, B1, B2 = A * t[None, :] / t[:, None], B1 / t[:, None], B2 / t[:, None]
        C1, C2 = C1 * t[None, :], C2 * t[None, :]
        info["balance_range"] = float(t.max() / t.min())
    w0 = _auto_time_scale(A) if opts.time_scale is None else float(opts.time_scale)
    r = 1.0 / np.sqrt(w0)
    A, B1, B2, C1, C2 = A / w0, B1 * r, B2 * r, C1 * r, C2 * r
    D12, D21 = parts["D12"], parts["D21"]
    su, sy = np.ones(B2.shape[1]), np.ones(C2.shape[0])
    if opts.io_scale:
        su = _io_scale(np.vstack([B1, parts["D11"]]), np.vstack([B2, D12]), axis=0)
        sy = 1.0 / _io_scale(np.hstack([C1, parts["D11"]]), np.hstack([C2, D21]), axis=1)
        B2, D12 = B2 * su[None, :], D12 * su[None, :]
        C2, D21 = C2 / sy[:, None], D21 / sy[:, None]
    info.update(time_scale=w0, u_scale=su.tolist(), y_scale=sy.tolist())
    return _Plant(A, B1, B2, C1, parts["D11"], D12, C2, D21, w0, su, sy, info)


def _io_scale(ref: np.ndarray, blocks: np.ndarray, axis: int) -> np.ndarray:
    """Scale factors making each column (axis 0) or row (axis 1) of blocks as large as ref."""
    target = np.linalg.norm(ref) / np.sqrt(ref.shape[1 - axis]) if ref.size else 1.0
    target = target if target > 0 else 1.0
    norms = np.linalg.norm(blocks, axis=axis)
    return np.where(norms > 0, target / np.where(norms > 0, norms, 1.0), 1.0)


# --------------------------------------------------------------------------------------------
# the LMI problem (compiled once per structure, plant data as cvxpy Parameters)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Structure:
    n: int
    nw: int
    nu: int
    ny: int
    nz_inf: int          # rows of z in the H-inf channel (first rows), 0 for none
    nz2: int             # rows of z in the H2 channel (last rows), 0 for none
    nh_zero: bool        # Nh fixed to 0 (forced by D_cl = 0 on the H2 channel)
    d2_zero: bool        # impose D11_2 + D12_2 Nh D21 = 0 as an equality
    mu_cap: bool         # H-inf level capped (hinf_max)
    conditioning: bool   # second stage
    radius: bool         # bounded decision vector
    h2_lmi: bool = True  # False when implied by the H-inf LMI (alpha >= 1, same w)

    @property
    def eliminate_kh(self) -> bool:
        """Kh eliminated (projection lemma): it then enters one LMI only, and no radius bound."""
        return not self.radius and not (self.nz_inf and self.nz2 and self.h2_lmi)


class _Problem:
    """cvxpy problem of one synthesis structure; see the module docstring for the LMIs."""

    def __init__(self, s: _Structure):
        self.s = s
        n, nw, nu, ny = s.n, s.nw, s.nu, s.ny
        par = cp.Parameter
        self.p = {"A": par((n, n)), "B1": par((n, nw)), "B2": par((n, nu)), "C2": par((ny, n)),
                  "D21": par((ny, nw)), "eps": par(nonneg=True),
                  "c_mu": par(nonneg=True),
                  "c_nu": par(nonneg=True), "alpha": par(pos=True)}
        for tag, nz in (("inf", s.nz_inf), ("2", s.nz2)):
            if nz:
                self.p.update({f"C1_{tag}": par((nz, n)), f"D11_{tag}": par((nz, nw)),
                               f"D12_{tag}": par((nz, nu))})
        if s.mu_cap:
            self.p["mu_max"] = par(nonneg=True)
        if s.conditioning:
            # the relaxed objective bound, its row scaled by w (cw_mu = w c_mu, ...)
            self.p.update(obj_max=par(nonneg=True), cw_mu=par(nonneg=True),
                          cw_nu=par(nonneg=True))
            self.p["rho"] = par(pos=True)
        if s.radius:
            self.p["radius"] = par(pos=True)
        self.v = {"X": cp.Variable((n, n), symmetric=True), "Y": cp.Variable((n, n), symmetric=True),
                  "Lh": cp.Variable((n, ny)), "Mh": cp.Variable((nu, n))}
        if not s.eliminate_kh:
            self.v["Kh"] = cp.Variable((n, n))
        # a level variable exists only with its channel: an unconstrained, zero-cost
        # variable drifts to infinity along the central path and ruins the solve
        if s.nz_inf:
            self.v["mu"] = cp.Variable(nonneg=True)
        if s.nz2:
            self.v["nu"] = cp.Variable(nonneg=True)
        if not s.nh_zero:
            self.v.update(Nh=cp.Variable((nu, ny)), NhC2=cp.Variable((nu, n)),
                          NhD21=cp.Variable((nu, nw)))
        if s.nz2:
            self.v["Qt"] = cp.Variable((s.nz2, s.nz2), symmetric=True)
        if s.conditioning:
            self.v["t"] = cp.Variable()
        # (G1, G2, W) of the LMI from which values() recovers an eliminated Kh
        self.kh_blocks: tuple | None = None
        cons = self._constraints()
        if s.conditioning:
            goal = cp.Maximize(self.v["t"])
        else:
            goal = cp.Minimize(_level_cost(self.p, self.v, "c"))
        self.problem = cp.Problem(goal, cons)

    # -- affine pieces of the change of variables ------------------------------------------
    def _rows(self) -> dict[str, Any]:
        """Row blocks of Ab + Ab^T and Bb: the Y rows (1) and the X rows (2).

        ``He21`` (the only place Kh enters) is None when Kh is eliminated.
        """
        p, v, s = self.p, self.v, self.s
        A, B1, B2, C2, D21 = p["A"], p["B1"], p["B2"], p["C2"], p["D21"]
        X, Y, Lh, Mh = v["X"], v["Y"], v["Lh"], v["Mh"]
        B2NC, B2ND = (0, 0) if s.nh_zero else (B2 @ v["NhC2"], B2 @ v["NhD21"])
        AY, XA = A @ Y + B2 @ Mh, X @ A + Lh @ C2
        # He21 = Kh + kh_offset; with Kh eliminated, values() recovers Kh from the LMI blocks
        self.kh_offset = (A + B2NC).T
        he21 = None if s.eliminate_kh else v["Kh"] + self.kh_offset
        return dict(He11=AY + AY.T, He22=XA + XA.T, He21=he21,
                    Bb1=B1 + B2ND, Bb2=X @ B1 + Lh @ D21)

    def _channel(self, tag: str):
        """(Cb1, Cb2, Db) of one z channel: Cb = [Cb1, Cb2] = [C1 Y + D12 Mh, C1 + D12 Nh C2]."""
        p, v, s = self.p, self.v, self.s
        C1, D11, D12 = p[f"C1_{tag}"], p[f"D11_{tag}"], p[f"D12_{tag}"]
        Cb1 = C1 @ v["Y"] + D12 @ v["Mh"]
        if s.nh_zero:
            return Cb1, C1, D11
        return Cb1, C1 + D12 @ v["NhC2"], D11 + D12 @ v["NhD21"]

    def _lyapunov_lmis(self, r: dict, G1, G2, W) -> list:
        """[[He, G], [G^T, W]] < 0 with G = [G1; G2] (rows of Y, X), or its Kh-free form.

        With Kh eliminated (projection lemma: Kh is a free block of He21), the LMI holds for
        some Kh iff [[He11, G1], [G1^T, W]] < 0 and [[He22, G2], [G2^T, W]] < 0, and then
        He21 = G2 W^-1 G1^T is one such Kh (:meth:`values`).
        """
        eps = self.p["eps"]
        if r["He21"] is None:
            self.kh_blocks = (G1, G2, W)
            blocks = _split_lmis(r["He11"], r["He22"], G1, G2, W)
        else:
            He = cp.bmat([[r["He11"], r["He21"].T], [r["He21"], r["He22"]]])
            blocks = [cp.bmat([[He, cp.vstack([G1, G2])], [cp.hstack([G1.T, G2.T]), W]])]
        return [_sym(F) << -eps * np.eye(F.shape[0]) for F in blocks]

    def _inf_blocks(self, r: dict):
        """(G1, G2, W) of the H-inf LMI [[He, Bb, Cb^T], [Bb^T, -I, Db^T], [Cb, Db, -mu I]]."""
        Cb1, Cb2, Db = self._channel("inf")
        W = _hinf_w(self.s.nw, Db, self.v["mu"])
        return cp.hstack([r["Bb1"], Cb1.T]), cp.hstack([r["Bb2"], Cb2.T]), W

    def _constraints(self) -> list:
        p, v, s = self.p, self.v, self.s
        n, nw = s.n, s.nw
        eps = p["eps"]
        I_n = np.eye(n)
        X, Y = v["X"], v["Y"]
        Xb = cp.bmat([[Y, I_n], [I_n, X]])
        # Xb > 0 is implied by the H2 LMI below when there is one (Xb is its leading block);
        # without one, the conditioning margin t shares the cone of Xb > 0
        t_own = s.conditioning and not s.nz2
        cons = [] if s.nz2 else [Xb - (v["t"] if t_own else 0) * np.eye(2 * n)
                                 >> eps * np.eye(2 * n)]
        if not s.nh_zero:
            cons += [v["NhC2"] == v["Nh"] @ p["C2"], v["NhD21"] == v["Nh"] @ p["D21"]]
        r = self._rows()
        if s.nz_inf:
            cons += self._lyapunov_lmis(r, *self._inf_blocks(r))
        if s.nz2:
            Cb1, Cb2, Db2 = self._channel("2")
            G2 = cp.bmat([[Xb, cp.vstack([Cb1.T, Cb2.T])], [cp.hstack([Cb1, Cb2]), v["Qt"]]])
            cons += [_sym(G2) >> eps * np.eye(2 * n + s.nz2),
                     p["alpha"] * cp.trace(v["Qt"]) <= v["nu"]]
            if s.h2_lmi:
                cons += self._lyapunov_lmis(r, r["Bb1"], r["Bb2"], -p["alpha"] * np.eye(nw))
            if s.d2_zero:
                cons.append(Db2 == 0)
        if s.mu_cap:
            cons.append(v["mu"] <= p["mu_max"])
        if s.conditioning:
            # trace bounds: linear, and X, Y > 0 here, so they also bound X, Y <= rho I
            cons += [_level_cost(p, v, "cw") <= p["obj_max"], cp.trace(X) <= p["rho"],
                     cp.trace(Y) <= p["rho"]]
            if not t_own:
                cons.append(Xb >> v["t"] * np.eye(2 * n))
        if s.radius:
            vec = cp.hstack([cp.vec(x, order="F") for k, x in sorted(self.v.items()) if k != "t"])
            cons.append(cp.norm(vec, 2) <= p["radius"])
        return cons

    def solve(self, values: dict[str, Any], opts: SynthesisOptions) -> tuple[str, int, float]:
        """Set the parameter values, solve with Clarabel; (status, iterations, solve time)."""
        return _clarabel_solve(self.problem, self.p, values, opts)

    def values(self) -> dict[str, np.ndarray]:
        out = {k: np.asarray(x.value, dtype=float) for k, x in self.v.items() if x.value is not None}
        if self.s.eliminate_kh and "X" in out:
            out["Kh"] = self._central_kh()
        if self.s.nh_zero:
            out["Nh"] = np.zeros((self.s.nu, self.s.ny))
        return out

    def _central_kh(self) -> np.ndarray:
        """Kh of the eliminated LMI, from He21 = G2 W^-1 G1^T (the paper's K in eq. 35-39).

        With this He21 the Schur complement of W in [[He, G], [G^T, W]] is block diagonal,
        diag(He11 - G1 W^-1 G1^T, He22 - G2 W^-1 G2^T), negative definite exactly when the two
        eliminated LMIs hold; so the full LMI holds with this Kh.
        """
        return _central_kh(self.kh_blocks, np.asarray(self.kh_offset.value, dtype=float))


def _level_cost(p: dict, v: dict, prefix: str):
    """``{prefix}_mu mu + {prefix}_nu nu`` over the levels a problem has (eq. 29/34)."""
    return sum(p[f"{prefix}_{k}"] * v[k] for k in ("mu", "nu") if k in v)


def _hinf_w(nw: int, Db, mu):
    """W = [[-I, Db^T], [Db, -mu I]], the level block of the H-inf LMI (eq. 32)."""
    return cp.bmat([[-np.eye(nw), Db.T], [Db, -mu * np.eye(Db.shape[0])]])


def _split_lmis(He11, He22, G1, G2, W) -> list:
    """The two Kh-free LMIs [[He11, G1], [G1^T, W]] and [[He22, G2], [G2^T, W]] (left sides)."""
    return [cp.bmat([[He11, G1], [G1.T, W]]), cp.bmat([[He22, G2], [G2.T, W]])]


def _central_kh(blocks, offset: np.ndarray) -> np.ndarray:
    """Kh = G2 W^-1 G1^T - offset from the values of the LMI blocks (G1, G2, W)."""
    G1, G2, W = (np.asarray(e.value, dtype=float) for e in blocks)
    return G2 @ np.linalg.solve(_sym(W), G1.T) - offset


class _FixedXProblem:
    """Conditioning stage with X and Nh fixed at the optimum (Kh-eliminated structures).

    With X = Xf fixed, the variables are Y, Mh, Lh and the levels; every LMI stays linear:

    - the two eliminated Lyapunov LMIs (:meth:`_Problem._lyapunov_lmis`) with X-side blocks
      He22 = Xf A + A^T Xf + Lh C2 + C2^T Lh^T, Bb2 = Xf B1 + Lh D21 (constants "XA", "XB1").
      The X-side LMI keeps the margin it had at the optimum ("eps_x"): only Lh and the level
      move in it, and the stage's own margin (10 x ``condition_tol`` = 1e-5 against 1e-7)
      left no point within the relaxation on the beam (Clarabel failed);
    - the H2 LMI [[Y, I, Cb1^T], [I, Xf, Cb2^T], [Cb1, Cb2, Qt]] > 0 through its Schur
      complement on the constant Xf block (Xi = Xf^-1, Cb2 constant with Nh fixed):
      [[Y - Xi, R^T], [R, Qt - Cb2 Xi Cb2^T]] > 0, R = C1 Y + D12 Mh - Cb2 Xi;
    - the margin: [[Y, I], [I, Xf]] >= t I holds iff Y - t I >= (Xf - t I)^-1 (t below the
      smallest eigenvalue of Xf), and on 0 <= t <= t0 the convex function t -> (Xf - t I)^-1
      lies below its chord, so Y - Xi - t (I + K) >= 0 with K = ((Xf - t0 I)^-1 - Xi) / t0
      certifies it (exact at t = 0 and t = t0; an n x n cone instead of 2n x 2n);
    - D_cl = 0 on the H2 channel depends on Nh only, fixed here, so it holds as at the optimum.

    Measured on the beam's mixed designs (weights (0.6, 0.4), (0.3, 0.7), (0.9, 0.1),
    (0.5, 0.5)) against the stage over X and Y together (which stays the fallback): 16-24
    interior-point iterations at 6.5-6.9 ms instead of 18-22 at 23.7-24.3 ms, cond(I - XY)
    1.3e7-8.7e7 instead of 2.4e7-6.1e7, fastest controller pole 707-1160 rad/s instead of
    948-2386 rad/s, margin t 0.016-0.022 instead of 0.029-0.065. On H2 alone: 18 iterations
    at 4.3 ms instead of 14 at 21.9 ms, margin 0.015 instead of 0.0096, cond(I - XY) 8.6e7
    instead of 1.1e8.
    """

    def __init__(self, s: _Structure):
        self.s = s
        n, nw, nu, ny = s.n, s.nw, s.nu, s.ny
        par = cp.Parameter
        self.p = {"A": par((n, n)), "B2": par((n, nu)), "C2": par((ny, n)), "D21": par((ny, nw)),
                  "Bb1": par((n, nw)), "XA": par((n, n)), "XB1": par((n, nw)),
                  "Xi": par((n, n), symmetric=True), "Kc": par((n, n), symmetric=True),
                  "t0": par(pos=True), "eps": par(nonneg=True), "eps_x": par(nonneg=True),
                  "alpha": par(pos=True),
                  "obj_max": par(nonneg=True), "cw_mu": par(nonneg=True),
                  "cw_nu": par(nonneg=True), "rho": par(pos=True)}
        if s.nz_inf:
            self.p.update({"C1_inf": par((s.nz_inf, n)), "D12_inf": par((s.nz_inf, nu)),
                           "Db_inf": par((s.nz_inf, nw)), "Cb2_inf": par((s.nz_inf, n))})
        if s.nz2:
            self.p.update({"C1_2": par((s.nz2, n)), "D12_2": par((s.nz2, nu)),
                           "Cb2Xi": par((s.nz2, n)), "S2": par((s.nz2, s.nz2), symmetric=True)})
        if s.mu_cap:
            self.p["mu_max"] = par(nonneg=True)
        self.v = {"Y": cp.Variable((n, n), symmetric=True), "Lh": cp.Variable((n, ny)),
                  "Mh": cp.Variable((nu, n)), "t": cp.Variable()}
        if s.nz_inf:
            self.v["mu"] = cp.Variable(nonneg=True)
        if s.nz2:
            self.v.update(nu=cp.Variable(nonneg=True),
                          Qt=cp.Variable((s.nz2, s.nz2), symmetric=True))
        self.problem = cp.Problem(cp.Maximize(self.v["t"]), self._constraints())

    def _lmi_blocks(self):
        """(G1, G2, W) of each eliminated Lyapunov LMI, as in :meth:`_Problem._constraints`."""
        p, v, s = self.p, self.v, self.s
        out = []
        Bb2 = p["XB1"] + v["Lh"] @ p["D21"]
        if s.nz_inf:
            W = _hinf_w(s.nw, p["Db_inf"], v["mu"])
            Cb1 = p["C1_inf"] @ v["Y"] + p["D12_inf"] @ v["Mh"]
            out.append((cp.hstack([p["Bb1"], Cb1.T]), cp.hstack([Bb2, p["Cb2_inf"].T]), W))
        if s.nz2 and s.h2_lmi:
            out.append((p["Bb1"], Bb2, -p["alpha"] * np.eye(s.nw)))
        return out

    def _constraints(self) -> list:
        p, v, s = self.p, self.v, self.s
        n, eps = s.n, p["eps"]
        Y = v["Y"]
        AY = p["A"] @ Y + p["B2"] @ v["Mh"]
        XA = p["XA"] + v["Lh"] @ p["C2"]
        cons = []
        for G1, G2, W in self._lmi_blocks():
            for F, margin in zip(_split_lmis(AY + AY.T, XA + XA.T, G1, G2, W),
                                 (eps, p["eps_x"])):
                cons.append(_sym(F) << -margin * np.eye(F.shape[0]))
        if s.nz2:
            R = p["C1_2"] @ Y + p["D12_2"] @ v["Mh"] - p["Cb2Xi"]
            H2 = cp.bmat([[Y - p["Xi"], R.T], [R, v["Qt"] - p["S2"]]])
            cons += [_sym(H2) >> eps * np.eye(n + s.nz2),
                     p["alpha"] * cp.trace(v["Qt"]) <= v["nu"]]
        if s.mu_cap:
            cons.append(v["mu"] <= p["mu_max"])
        cons += [_level_cost(p, v, "cw") <= p["obj_max"], cp.trace(Y) <= p["rho"],
                 v["t"] <= p["t0"], _sym(Y - p["Xi"] - v["t"] * p["Kc"]) >> 0]
        return cons

    def solve(self, values: dict[str, Any], opts: SynthesisOptions) -> tuple[str, int, float]:
        """Set the parameter values, solve with Clarabel; (status, iterations, solve time)."""
        return _clarabel_solve(self.problem, self.p, values, opts)

    def values(self, base: dict[str, np.ndarray], fixed: dict[str, np.ndarray]
               ) -> dict[str, np.ndarray]:
        """The solution with X, Nh from the optimum and Kh = G2 W^-1 G1^T - (A + B2 Nh C2)^T."""
        out = dict(base, X=fixed["X"], Nh=fixed["Nh"])
        out.update({k: np.asarray(x.value, dtype=float) for k, x in self.v.items()})
        out["Kh"] = _central_kh(self._lmi_blocks()[0], fixed["kh_offset"])
        return out


FIXED_X_T0 = 0.2   # chord end t0 of the fixed-X margin, as a fraction of the smallest eig of X


def _fixed_x_values(values: dict, sol: dict[str, np.ndarray]) -> tuple[dict, dict]:
    """Constant parameters of :class:`_FixedXProblem` at the optimum ``sol`` (or None)."""
    A, B1, B2, C2, D21 = (values[k] for k in ("A", "B1", "B2", "C2", "D21"))
    Xf, Nh = (sol["X"] + sol["X"].T) / 2, sol["Nh"]
    ex = np.linalg.eigvalsh(Xf)
    if ex[0] <= 0:
        return None, None
    n = Xf.shape[0]
    Xi = np.linalg.inv(Xf)
    t0 = FIXED_X_T0 * ex[0]
    K = (np.linalg.inv(Xf - t0 * np.eye(n)) - Xi) / t0
    out = dict(Bb1=B1 + B2 @ Nh @ D21, XA=Xf @ A, XB1=Xf @ B1, Xi=_sym(Xi),
               Kc=_sym(np.eye(n) + K), t0=t0)
    for tag in ("inf", "2"):   # _plant_values gives both channels (empty rows if absent)
        C1, D11, D12 = (values[f"{k}_{tag}"] for k in ("C1", "D11", "D12"))
        out[f"Db_{tag}"] = D11 + D12 @ Nh @ D21
        out[f"Cb2_{tag}"] = C1 + D12 @ Nh @ C2
    out["Cb2Xi"] = out["Cb2_2"] @ Xi
    out["S2"] = _sym(out["Cb2Xi"] @ out["Cb2_2"].T)
    return out, dict(X=Xf, Nh=Nh, kh_offset=(A + B2 @ Nh @ C2).T)


def _sym(F):
    return (F + F.T) / 2


def _clarabel_solve(problem: cp.Problem, params: dict, values: dict[str, Any],
                    opts: SynthesisOptions) -> tuple[str, int, float]:
    """Set the parameter values of a compiled problem, solve it with Clarabel.

    Returns (status, iterations, solve time); cvxpy's SolverError becomes :class:`SolverError`.
    """
    for k, val in values.items():
        if k in params:
            params[k].value = val
    gap = opts.solver_tol if opts.gap_tol is None else max(opts.gap_tol, opts.solver_tol)
    settings = dict(tol_gap_abs=gap, tol_gap_rel=gap,
                    tol_feas=opts.solver_tol, max_iter=int(opts.max_iter), max_threads=1,
                    static_regularization_constant=opts.static_regularization)
    try:
        # warm_start=False: cvxpy's default re-uses the previous Clarabel solver object
        # (``update``) when the problem has no chordal decomposition, and the result then
        # depended on which problem was solved before (measured on random plants)
        problem.solve(solver=cp.CLARABEL, warm_start=False, **settings)
    except cp.error.SolverError as exc:
        raise SolverError(f"Clarabel failed: {exc}", status="solver_error") from exc
    stats = problem.solver_stats
    iters = int(stats.num_iters or 0) if stats is not None else 0
    t_solve = float(stats.solve_time or 0.0) if stats is not None else 0.0
    return str(problem.status), iters, t_solve


@lru_cache(maxsize=64)
def _compiled(s: _Structure) -> _Problem:
    return _Problem(s)


@lru_cache(maxsize=16)
def _compiled_fixed_x(s: _Structure) -> _FixedXProblem:
    return _FixedXProblem(s)


# --------------------------------------------------------------------------------------------
# reconstruction (SGC 1997; paper eq. 39) and mapping back
# --------------------------------------------------------------------------------------------
def _reconstruct(pl: _Plant, sol: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """Controller of the scaled plant from (X, Y, Kh, Lh, Mh, Nh).

    With I - X Y = U V^T (balanced SVD split U = Q S^1/2, V = R S^1/2)::

        Dk = Nh,  Ck = (Mh - Nh C2 Y) V^-T,  Bk = U^-1 (Lh - X B2 Nh),
        Ak = U^-1 (Kh - X (A - B2 Nh C2) Y - Lh C2 Y - X B2 Mh) V^-T
    """
    A, B2, C2 = pl.A, pl.B2, pl.C2
    X, Y, Kh, Lh, Mh, Nh = (sol[k] for k in ("X", "Y", "Kh", "Lh", "Mh", "Nh"))
    X, Y = (X + X.T) / 2, (Y + Y.T) / 2
    n = A.shape[0]
    Q, sv, Rt = np.linalg.svd(np.eye(n) - X @ Y)
    if sv[-1] <= 0 or not np.all(np.isfinite(sv)):
        raise SolverError("I - XY is singular: controller cannot be reconstructed",
                          status="singular_I_minus_XY")
    U, V = Q * np.sqrt(sv), Rt.T * np.sqrt(sv)
    Dk = Nh
    Ck = np.linalg.solve(V, (Mh - Nh @ C2 @ Y).T).T
    Bk = np.linalg.solve(U, Lh - X @ B2 @ Nh)
    R = Kh - X @ (A - B2 @ Nh @ C2) @ Y - Lh @ C2 @ Y - X @ B2 @ Mh
    Ak = np.linalg.solve(U, np.linalg.solve(V, R.T).T)
    return Ak, Bk, Ck, Dk, float(sv[0] / sv[-1])


def _unscale_controller(pl: _Plant, Ak, Bk, Ck, Dk) -> tuple[np.ndarray, ...]:
    """Undo the time scaling (K(s) = K'(s / w0)) and the u/y scaling (K = Su K' Sy^-1)."""
    w0 = pl.w0
    r = np.sqrt(w0)
    Ak, Bk, Ck = Ak * w0, Bk * r, Ck * r
    Bk = Bk / pl.sy[None, :]
    Ck = Ck * pl.su[:, None]
    Dk = pl.su[:, None] * Dk / pl.sy[None, :]
    return Ak, Bk, Ck, Dk


# --------------------------------------------------------------------------------------------
# the driver shared by every synthesis function
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Spec:
    """What to optimise: channels (rows of z), objective weights, Lyapunov scale, caps."""

    nz_inf: int
    nz2: int
    c_mu: float
    c_nu: float
    alpha: float = 1.0
    mu_max: float | None = None
    h2_strictly_proper: bool = False


def _plant_values(pl: _Plant, spec: _Spec) -> dict[str, np.ndarray]:
    nz = pl.C1.shape[0]
    vals = {"A": pl.A, "B1": pl.B1, "B2": pl.B2, "C2": pl.C2, "D21": pl.D21}
    rows = {"inf": slice(0, spec.nz_inf), "2": slice(nz - spec.nz2, nz)}
    for tag, sl in rows.items():
        vals.update({f"C1_{tag}": pl.zs * pl.C1[sl], f"D11_{tag}": pl.zs * pl.D11[sl],
                     f"D12_{tag}": pl.zs * pl.D12[sl]})
    return vals


def _nh_zero(pl: _Plant, spec: _Spec) -> tuple[bool, bool]:
    """Decide how D_cl = 0 on the H2 channel is imposed: (Nh fixed to 0, equality needed)."""
    if not spec.nz2 or spec.h2_strictly_proper:
        return False, False
    nz = pl.C1.shape[0]
    D11, D12 = pl.D11[nz - spec.nz2:], pl.D12[nz - spec.nz2:]
    full_col = np.linalg.matrix_rank(D12) == D12.shape[1] if D12.size else False
    full_row = np.linalg.matrix_rank(pl.D21) == pl.D21.shape[0] if pl.D21.size else False
    if full_col and full_row:
        if np.any(np.abs(D11) > 0):
            raise InfeasibleError("the H2 channel has a feedthrough D11 that no controller can "
                                  "cancel with Nh = 0: its H2 norm is infinite "
                                  "(use h2_strictly_proper=True for Lemma 1 without D_2c = 0)",
                                  status="h2_infinite")
        return True, False
    return False, True


def _status_check(status: str, opts: SynthesisOptions, stage: str) -> None:
    if status == cp.OPTIMAL or (status == cp.OPTIMAL_INACCURATE and opts.accept_inaccurate):
        return
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise InfeasibleError(f"the LMIs of the {stage} stage are infeasible", status=status)
    raise SolverError(f"the {stage} stage did not reach an accurate optimum", status=status)


def _values(pl: _Plant, spec: _Spec, opts: SynthesisOptions) -> dict[str, Any]:
    """Parameter values of the LMI problem for one plant scaling.

    The objective is kept in original units: mu = zs^2 gamma1^2 and nu = zs^2 gamma2^2 / w0 in
    the scaled problem, so the coefficients carry 1/zs^2 and w0/zs^2.
    """
    values = _plant_values(pl, spec)
    z2 = pl.zs ** 2
    values.update(eps=opts.lmi_margin, c_mu=spec.c_mu / z2, c_nu=spec.c_nu * pl.w0 / z2,
                  alpha=spec.alpha, radius=opts.variable_radius,
                  mu_max=None if spec.mu_max is None else spec.mu_max * z2)
    return values


LEVEL_RANGE = (1e-2, 1e2)   # scaled levels mu, nu outside this range trigger a z rescaling


def _level_rescaled(pl: _Plant, sol: dict[str, np.ndarray]) -> _Plant | None:
    """Plant with z scaled so that the larger scaled level is 1, or None if it is O(1).

    With levels of 1e4 (gamma ~ 100) the Lyapunov variables reach 1e6 and the solver's
    relative feasibility tolerance lets [[Y, I], [I, X]] lose definiteness (measured on random
    plants: every candidate then failed verification); scaling all of z by one factor keeps
    the ratio of the two objectives and the optimal controller.
    """
    level = max(float(sol.get("mu", 0.0)), float(sol.get("nu", 0.0)))
    if level <= 0 or LEVEL_RANGE[0] <= level <= LEVEL_RANGE[1]:
        return None
    return dataclasses.replace(pl, zs=float(pl.zs / np.sqrt(level)))


XB_COND_MAX = 1e6   # cond([[Y, I], [I, X]]) above this triggers a Lyapunov balancing


def _lyapunov_transform(sol: dict[str, np.ndarray]) -> np.ndarray | None:
    """State transformation x = T x' balancing X and Y, or None if they are well conditioned.

    Under x = T x' the variables become X' = T^T X T and Y' = T^-1 Y T^-T. With Y = R R^T and
    R^T X R = U S^2 U^T, T = R U S^-1/2 gives X' = Y' = S (the balancing of Gramians, applied
    to the LMI's Lyapunov variables). On unstable random plants the optimum had X up to 1e6
    with Y down to 1e-4; the solver's relative tolerance then lost [[Y, I], [I, X]] > 0 and
    every reconstructed controller failed verification (28 of 60 random designs); balanced,
    58 of 60 verified.
    """
    X, Y = (sol["X"] + sol["X"].T) / 2, (sol["Y"] + sol["Y"].T) / 2
    n = X.shape[0]
    ev = np.linalg.eigvalsh(np.block([[Y, np.eye(n)], [np.eye(n), X]]))
    if ev[0] > 0 and ev[-1] / ev[0] < XB_COND_MAX:
        return None
    ey, Vy = np.linalg.eigh(Y)
    if ey[0] <= 0:
        return None
    R = Vy * np.sqrt(ey)
    ex, U = np.linalg.eigh(R.T @ X @ R)
    if ex[0] <= 0:
        return None
    return R @ U * ex ** -0.25


RETRY_TOLERANCES = (1e-6, 1e-5)   # looser Clarabel tolerances tried after a failed solve
RETRY_REGULARIZATION = (1e-6,)    # larger static regularization tried after a failed solve
PROBE_TOL = 1e-5                  # tolerance of the scaling probe (only X, Y, levels are used)
_PROBE_CACHE: dict[bytes, tuple[float, np.ndarray | None]] = {}


PROBE_OPTIONS = ("solver_tol", "margin", "static_regularization", "max_iter",
                 "variable_radius")   # the options a probe solve depends on (its cache key)


def _probe_key(pl: _Plant, spec: _Spec, opts: SynthesisOptions) -> bytes:
    parts = [np.ascontiguousarray(getattr(pl, k)).tobytes()
             for k in ("A", "B1", "B2", "C1", "D11", "D12", "C2", "D21")]
    used = tuple(getattr(opts, k) for k in PROBE_OPTIONS)
    return b"|".join([repr((spec, used, pl.A.shape)).encode()] + parts)


def _with_scaling(pl: _Plant, zs: float, T: np.ndarray | None) -> _Plant:
    pl = dataclasses.replace(pl, zs=zs, info=dict(pl.info, z_scale=zs,
                                                  lyapunov_balanced=T is not None))
    if T is None:
        return pl
    Ti = np.linalg.inv(T)
    pl.info["lyapunov_balance_cond"] = float(np.linalg.cond(T))
    return dataclasses.replace(pl, A=Ti @ pl.A @ T, B1=Ti @ pl.B1, B2=Ti @ pl.B2,
                               C1=pl.C1 @ T, C2=pl.C2 @ T)


def _scaled_by_probe(pl: _Plant, spec: _Spec, base: dict, opts: SynthesisOptions
                     ) -> tuple[_Plant, int, float]:
    """Level (z) scaling and Lyapunov balancing of the plant, from a loose probe solve.

    The probe is the problem itself solved at :data:`PROBE_TOL`; only its levels and X, Y
    are used. A probe of a canonical problem (unit weights) cached for a whole sweep was
    tried first: at weights (0.95, 0.05) its balancing left the main solve creeping to the
    iteration limit and the retry returned a point 14 % worse than a known feasible one. The
    result is cached per (plant, problem, solver options), so a repeated call gives the same
    design. A sweep over the Lyapunov scale may share one probe on purpose
    (``probe_lyapunov_scale``). A failed probe leaves the plant as it is (the main solve then
    reports its own failure).
    """
    key = _probe_key(pl, spec, opts)
    if key in _PROBE_CACHE:
        return _with_scaling(pl, *_PROBE_CACHE[key]), 0, 0.0
    prob = _compiled(_Structure(conditioning=False, **base))
    popts = dataclasses.replace(opts, solver_tol=max(PROBE_TOL, opts.solver_tol), gap_tol=None)
    iters, t_solve, zs, T = 0, 0.0, pl.zs, None
    try:
        for step in ("level", "lyapunov"):
            work = _with_scaling(pl, zs, None)
            _, it, ts, _ = _solve_with_retries(prob, _values(work, spec, popts), popts, "probe")
            iters, t_solve = iters + it, t_solve + ts
            sol = prob.values()
            new = _level_rescaled(work, sol) if step == "level" else None
            if new is None:
                T = _lyapunov_transform(sol)
                break
            zs = new.zs
    except SynthesisError:
        zs, T = pl.zs, None
    _PROBE_CACHE[key] = (zs, T)
    return _with_scaling(pl, zs, T), iters, t_solve


def _solve_with_retries(prob: _Problem, values: dict, opts: SynthesisOptions,
                        stage: str) -> tuple[str, int, float, float]:
    """Solve at ``opts.solver_tol``; on a failed or inaccurate solve retry at looser tolerances.

    Near the feasibility edge Clarabel may stop with InsufficientProgress. A larger static
    regularization (:data:`RETRY_REGULARIZATION`) or a looser tolerance (with the LMI margin
    scaled along) often converges; the design is verified independently either way, so a
    looser solve can cost optimality but not correctness. The last error is raised when
    every setting fails.
    """
    tols = [opts.solver_tol] + [t for t in RETRY_TOLERANCES if t > opts.solver_tol]
    regs = [opts.static_regularization] + [r for r in RETRY_REGULARIZATION
                                           if r > opts.static_regularization]
    iters, t_solve, error = 0, 0.0, None
    for tol, reg in ((t, r) for t in tols for r in regs):
        o = dataclasses.replace(opts, solver_tol=tol, static_regularization=reg)
        values["eps"] = o.lmi_margin
        try:
            status, it, ts = prob.solve(values, o)
            iters, t_solve = iters + it, t_solve + ts
            _status_check(status, o, stage)
            return status, iters, t_solve, tol
        except InfeasibleError:
            raise
        except SolverError as exc:
            error = exc
    raise error


def _base_structure(pl: _Plant, spec: _Spec, opts: SynthesisOptions, nh_zero: bool,
                    d2_zero: bool) -> dict[str, Any]:
    """Fields of :class:`_Structure` shared by the probe, optimisation and conditioning."""
    n, nw, nu, _, ny = pl.dims
    # [[He, Bb], [Bb', -alpha I]] < 0 is a principal block of the H-inf LMI when alpha >= 1
    h2_lmi = not (spec.nz_inf and spec.nz2 and spec.alpha >= 1.0)
    return dict(n=n, nw=nw, nu=nu, ny=ny, nz_inf=spec.nz_inf, nz2=spec.nz2, nh_zero=nh_zero,
                d2_zero=d2_zero, mu_cap=spec.mu_max is not None,
                radius=opts.variable_radius is not None, h2_lmi=h2_lmi)


def _run(P: Any, nmeas: int, ncon: int, spec: _Spec, opts: SynthesisOptions) -> Design:
    t_start = time.perf_counter()
    P = _as_statespace(P)
    pl = _prepare(P, nmeas, ncon, opts)
    nh_zero, d2_zero = _nh_zero(pl, spec)
    base = _base_structure(pl, spec, opts, nh_zero, d2_zero)
    pspec = spec
    if opts.probe_lyapunov_scale is not None and spec.nz_inf and spec.nz2:
        pspec = dataclasses.replace(spec, alpha=float(opts.probe_lyapunov_scale))
    pl, it0, ts0 = _scaled_by_probe(pl, pspec, _base_structure(pl, pspec, opts, nh_zero, d2_zero),
                                    opts)
    prob = _compiled(_Structure(conditioning=False, **base))
    values = _values(pl, spec, opts)
    try:
        status, iters, t_solve, tol_used = _solve_with_retries(prob, values, opts,
                                                               "optimisation")
    except SolverError:
        if spec.mu_max is not None:
            _check_cap_feasible(P, nmeas, ncon, spec, opts)
        raise
    iters, t_solve = iters + it0, t_solve + ts0
    sol = prob.values()
    optimum = float(prob.problem.value)
    diag: dict[str, Any] = dict(pl.info, optimum=optimum, stage1_status=status,
                                solver_tol_used=tol_used, nh_fixed_zero=nh_zero)
    attempts: list[str] = []
    error: SynthesisError | None = None
    candidates = _candidates(sol, status, base, values, optimum, opts, tol_used, diag, attempts)
    for relax, sol_try, st_try, it2, ts2 in candidates:
        iters, t_solve = iters + it2, t_solve + ts2
        if sol_try is None:
            continue
        try:
            design = _finish(P, pl, spec, sol_try, st_try, opts, diag)
        except (VerificationError, SolverError) as exc:
            attempts.append(f"relax {relax:g}: {exc.status}")
            error = exc
            continue
        design.diagnostics["attempts"] = attempts
        return dataclasses.replace(design, iterations=iters, solve_time=t_solve,
                                   wall_time=time.perf_counter() - t_start)
    if error is None:
        raise SolverError("no candidate solution could be computed: " + "; ".join(attempts),
                          status="no_candidate")
    raise error


def _check_cap_feasible(P, nmeas: int, ncon: int, spec: _Spec, opts: SynthesisOptions) -> None:
    """After a failed capped solve: raise InfeasibleError if hinf_max is below the H-inf optimum.

    Near an empty feasible set Clarabel stops with InsufficientProgress instead of an
    infeasibility certificate; the H-inf optimum of the z_inf channel (same plant, no H2
    channel) decides which it is. Returns quietly if the cap is feasible (the caller then
    re-raises the solver failure).
    """
    rows = list(range(spec.nz_inf)) + list(range(P.noutputs - nmeas, P.noutputs))
    try:
        best = hinfsyn_lmi(P[rows, :], nmeas, ncon, **dataclasses.asdict(opts))
    except SynthesisError:
        return
    cap = float(np.sqrt(spec.mu_max))
    if cap < best.gamma1 * (1 - opts.verify_rtol):
        raise InfeasibleError(f"hinf_max = {cap:.6g} is below the H-inf optimum of the z_inf "
                              f"channel (achieved {best.gamma1:.6g})",
                              status="hinf_max_below_optimum")


CAP_RTOL = 1e-6   # relative excess of the gamma1 bound over hinf_max that is accepted
RELAX_LADDER = (1e-2, 3e-2, 1e-1)   # conditioning relaxations tried after a failed verification


def _candidates(sol, status, base, values, optimum, opts, tol_used, diag, attempts):
    """Points to reconstruct, best first.

    First the fixed-X conditioning stage (:func:`_fixed_x_candidate`), where it applies.
    Then the stage over X and Y (maximise t with [[Y, I], [I, X]] >= t I, trace(X),
    trace(Y) <= rho, objective <= (1 + relax) * optimum) is tried for relax = ``opts.relax``
    with rho = each factor of ``opts.rho_factors`` times the larger trace of X and Y at the
    optimum (smallest first: a loose bound lets X, Y grow to rho and the solver's relative
    tolerance then loses definiteness), then the optimum itself, then the larger
    relaxations of :data:`RELAX_LADDER` (adaptive relaxation).

    Yields (relax, solution, status, iterations, solve time) of each candidate; the solution
    is None for a conditioning solve that gave no usable point (its cost still counts).
    """
    if not opts.condition:
        yield 0.0, sol, status, 0, 0.0
        return
    cond = _compiled(_Structure(conditioning=True, **base))
    ladder = [opts.relax] + [r for r in RELAX_LADDER if r > opts.relax]
    scale = max(float(np.trace(sol[k])) for k in ("X", "Y"))
    cond_opts = dataclasses.replace(opts, solver_tol=max(tol_used, opts.condition_tol),
                                    gap_tol=opts.condition_gap_tol)
    yield from _fixed_x_candidate(cond.s, sol, values, optimum, scale, opts, tol_used,
                                  cond_opts, diag, attempts)
    for k, relax in enumerate(ladder):
        for factor in opts.rho_factors:
            rho = factor * max(scale, 1.0)
            values.update(rho=rho, **_relaxed_row(values, optimum * (1.0 + relax)
                                                  + opts.lmi_margin, scale))
            try:
                st2, it2, ts2, _ = _solve_with_retries(cond, values, cond_opts, "conditioning")
            except SynthesisError as exc:
                attempts.append(f"conditioning at relax {relax:g}, rho {rho:.3g}: {exc.status}")
                continue
            margin = float(cond.v["t"].value)
            if not margin > 0:    # no point with [[Y, I], [I, X]] > 0 inside the trace bounds
                attempts.append(f"conditioning at relax {relax:g}, rho {rho:.3g}: margin "
                                f"{margin:.3g} <= 0")
                yield relax, None, st2, it2, ts2
                continue
            diag.update(relax_used=relax, rho=float(rho), conditioning_margin=margin,
                        conditioning="X and Y")
            yield relax, cond.values(), st2, it2, ts2
        if k == 0:
            diag.update(relax_used=0.0, rho=None, conditioning_margin=None, conditioning=None)
            yield 0.0, sol, status, 0, 0.0


def _fixed_x_candidate(s, sol, values, optimum, scale, opts, tol_used, cond_opts, diag,
                       attempts):
    """The conditioning stage with X, Nh fixed (:class:`_FixedXProblem`), tried first.

    Only for Kh-eliminated structures without a variable radius; relax = ``opts.relax`` and
    rho = the first of ``opts.rho_factors``, solved once (no retries) at the tolerances of
    the conditioning stage (``cond_opts``); the X-side LMI keeps the margin of the optimum's
    solve (at ``tol_used``). ``s`` is the conditioning structure. Yields nothing if it does
    not apply and (relax, None, ...) if it gives no usable point; the stage over X and Y
    follows either way.
    """
    if not (opts.condition_fixed_x and s.eliminate_kh and s.nz2):
        return
    fixed_values, fixed = _fixed_x_values(values, sol)
    if fixed_values is None:
        return
    prob = _compiled_fixed_x(s)
    relax = opts.relax
    rho = opts.rho_factors[0] * max(float(np.trace(sol["Y"])), 1.0)
    vals = dict(values, rho=rho, **fixed_values,
                **_relaxed_row(values, optimum * (1.0 + relax) + opts.lmi_margin, scale))
    vals.update(eps=cond_opts.lmi_margin,
                eps_x=dataclasses.replace(opts, solver_tol=tol_used).lmi_margin)
    label = f"fixed-X conditioning at relax {relax:g}, rho {rho:.3g}"
    st, it, ts = "solver_error", 0, 0.0
    try:   # one solve, no retries: the stage over X and Y is the fallback
        st, it, ts = prob.solve(vals, cond_opts)
        _status_check(st, cond_opts, "fixed-X conditioning")
    except SynthesisError as exc:
        attempts.append(f"{label}: {exc.status}")
        yield relax, None, exc.status, it, ts
        return
    margin = float(prob.v["t"].value)
    if not margin > 0:
        attempts.append(f"{label}: margin {margin:.3g} <= 0")
        yield relax, None, st, it, ts
        return
    diag.update(relax_used=relax, rho=float(rho), conditioning_margin=margin,
                conditioning="fixed X")
    yield relax, prob.values(sol, fixed), st, it, ts


def _relaxed_row(values: dict, obj_max: float, scale: float) -> dict[str, float]:
    """Parameters of the conditioning stage's row ``c_mu mu + c_nu nu <= obj_max``, scaled by w.

    Clarabel's feasibility test is relative to the size of the iterate, ||x|| ~ trace(X),
    which on the beam is about 1e4 while the objective is about 1e-2. Unscaled, the row
    was violated: at the 0.2 % relaxation the beam's objective rose 0.38 % (mixed) and
    0.41 % (H-inf) above the optimum, 1.7 % with the trace bounds. Scaled so that its
    entries are as large as trace(X), it holds to the solver tolerance
    (``test_conditioning_stays_within_relaxation``).
    """
    w = max(scale, 1.0) / obj_max
    return dict(obj_max=w * obj_max, cw_mu=w * values["c_mu"], cw_nu=w * values["c_nu"])


def _finish(P, pl: _Plant, spec: _Spec, sol: dict, status: str, opts: SynthesisOptions,
            diag: dict) -> Design:
    """Reconstruct, map back and verify one candidate solution (raises if it fails)."""
    n, nw, nu, nz, ny = pl.dims
    Ak, Bk, Ck, Dk, cond_xy = _reconstruct(pl, sol)
    Ak, Bk, Ck, Dk = _unscale_controller(pl, Ak, Bk, Ck, Dk)
    K = ct.ss(Ak, Bk, Ck, Dk, inputs=P.output_labels[nz:], outputs=P.input_labels[nw:], name="K")
    g1b = _bound(sol, "mu", spec.nz_inf, 1.0 / pl.zs ** 2)
    g2b = _bound(sol, "nu", spec.nz2, pl.w0 / pl.zs ** 2)
    if spec.mu_max is not None and g1b > np.sqrt(spec.mu_max) * (1 + CAP_RTOL):
        # a loosely converged (conditioning) point may exceed the cap within the solver's
        # feasibility tolerance: it does not certify gamma1 <= hinf_max, try the next one
        raise VerificationError(f"gamma1 bound {g1b:.6g} exceeds hinf_max "
                                f"{np.sqrt(spec.mu_max):.6g}", status="hinf_max_exceeded")
    diag.update(cond_I_minus_XY=cond_xy,
                fastest_controller_pole=float(np.abs(np.linalg.eigvals(Ak)).max(initial=0.0)))
    ver = verify(P, K, nz_inf=spec.nz_inf or None, nz2=spec.nz2 or None, gamma1_bound=g1b,
                 gamma2_bound=g2b, rtol=opts.verify_rtol,
                 h2_strictly_proper=spec.h2_strictly_proper)
    diag["verification"] = ver.summary()
    ver.raise_if_failed()
    return Design(K=K, closed_loop=ver.closed_loop, gamma1_bound=g1b, gamma2_bound=g2b,
                  gamma1=ver.gamma1, gamma2=ver.gamma2, status=status, iterations=0,
                  solve_time=0.0, wall_time=0.0, diagnostics=dict(diag))


def _bound(sol: dict[str, np.ndarray], key: str, rows: int, factor: float) -> float | None:
    if not rows:
        return None
    return float(np.sqrt(max(float(sol[key]), 0.0) * factor))


# --------------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------------
def hinfsyn_lmi(P: Any, nmeas: int, ncon: int, **options: Any) -> Design:
    """Minimise the H-inf norm from w to z (paper eq. 26, LMI of Lemma 2, eq. 32).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs [w; u], outputs [z; y].
    nmeas, ncon : int
        Number of measurements y (last outputs) and controls u (last inputs).
    **options
        Fields of :class:`SynthesisOptions`.

    Returns
    -------
    Design
        Verified controller; ``gamma1_bound`` certified, ``gamma1`` achieved.
    """
    opts = _options(options)
    nz = _as_statespace(P).noutputs - nmeas
    return _run(P, nmeas, ncon, _Spec(nz_inf=nz, nz2=0, c_mu=1.0, c_nu=0.0), opts)


def h2syn_lmi(P: Any, nmeas: int, ncon: int, h2_strictly_proper: bool = False,
              **options: Any) -> Design:
    """Minimise the H2 norm from w to z (paper eq. 25, LMI of Lemma 1, eq. 31).

    Parameters
    ----------
    P, nmeas, ncon
        As in :func:`hinfsyn_lmi`.
    h2_strictly_proper : bool
        Drop Lemma 1's condition D_2c = 0: the LMI then bounds the H2 norm of the strictly
        proper part of the closed loop (the true H2 norm is infinite when D_2c != 0).
    **options
        Fields of :class:`SynthesisOptions`.
    """
    opts = _options(options)
    nz = _as_statespace(P).noutputs - nmeas
    spec = _Spec(nz_inf=0, nz2=nz, c_mu=0.0, c_nu=1.0, h2_strictly_proper=h2_strictly_proper)
    return _run(P, nmeas, ncon, spec, opts)


def h2hinfsyn_lmi(P: Any, nmeas: int, ncon: int, nz2: int,
                  weights: tuple[float, float] = (0.5, 0.5), lyapunov_scale: float = 1.0,
                  hinf_max: float | None = None, h2_strictly_proper: bool = False,
                  **options: Any) -> Design:
    """Mixed H2/H-inf synthesis (paper eq. 29/34 with eq. 33, or eq. 40-41).

    P has inputs [w; u] and outputs [z_inf; z_2; y] (MATLAB ``h2hinfsyn`` layout): the last
    ``nz2`` rows of z are the H2 channel, the others the H-inf channel, both driven by the same
    w (eq. 22). Objective ``alpha1 gamma1^2 + alpha2 gamma2^2`` with ``weights = (alpha1,
    alpha2)``, alpha1, alpha2 >= 0, alpha1 + alpha2 = 1 (eq. 34), over one Lyapunov matrix
    (``lyapunov_scale = 1``, eq. 33) or ``P2 = lyapunov_scale * P_inf`` (eq. 40-41). With
    ``hinf_max`` the constrained form of eq. (28): minimise gamma2 subject to
    gamma1 <= hinf_max (``weights`` is then ignored).

    Returns
    -------
    Design
        Verified controller with both bounds and both achieved norms.
    """
    opts = _options(options)
    Pss = _as_statespace(P)
    _check_int("nmeas", nmeas, 1, Pss.noutputs - 1)
    nz = Pss.noutputs - nmeas
    _check_int("nz2", nz2, 1, nz - 1)
    a1, a2 = _check_weights(weights)
    _check_positive("lyapunov_scale", lyapunov_scale)
    if hinf_max is not None:
        _check_positive("hinf_max", hinf_max)
        spec = _Spec(nz_inf=nz - nz2, nz2=nz2, c_mu=0.0, c_nu=1.0, alpha=float(lyapunov_scale),
                     mu_max=float(hinf_max) ** 2, h2_strictly_proper=h2_strictly_proper)
    else:
        # a zero weight leaves its level variable free to drift to infinity inside the IPM:
        # keep a 1e-6 weight on it (changes the objective by a relative 1e-6 at most)
        spec = _Spec(nz_inf=nz - nz2, nz2=nz2, c_mu=max(a1, MIN_WEIGHT), c_nu=max(a2, MIN_WEIGHT),
                     alpha=float(lyapunov_scale), h2_strictly_proper=h2_strictly_proper)
    return _run(Pss, nmeas, ncon, spec, opts)


def _check_weights(weights: Any) -> tuple[float, float]:
    try:
        a1, a2 = (float(w) for w in weights)
    except (TypeError, ValueError):
        raise ValueError(f"weights = {weights!r}: expected a pair (alpha1, alpha2)") from None
    if not (np.isfinite(a1) and np.isfinite(a2)) or a1 < 0 or a2 < 0 or abs(a1 + a2 - 1) > 1e-9:
        raise ValueError(f"weights = {weights!r} is out of range: allowed alpha1, alpha2 >= 0 "
                         "with alpha1 + alpha2 = 1")
    return a1, a2
