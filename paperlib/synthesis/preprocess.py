"""Plant validation and the normalisation applied before the LMIs (all of it undone after).

The generalized plant (paper eq. 22) is partitioned, checked (D22 = 0, stabilizable and
detectable through u and y), reduced to a minimal realization and normalised: time scaling
``s = w0 s'``, one scale for all exogenous inputs w, one for all of z, one per control
input and per measurement. Every scale is a function of the data
that maps a rescaled plant to the same normalised plant (up to round-off), so the LMI
problem solved does not depend on the units the plant was given in (see :func:`_prepare`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from ..errors import NotStabilizableError
from ..norms import certainly_stable_eigenvalues
from ..validate import check_int as _check_int
from .options import PBH_RTOL, TF_MINREAL_RTOL, TIME_SCALE_RTOL, SynthesisOptions
from .records import Scaling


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
    w_inf: tuple[int, ...] | None = None   # input columns of the H-inf channel (None: all of w)
    w2: tuple[int, ...] | None = None      # input columns of the H2 channel (None: all of w)

    def columns(self, channel: str, nw: int) -> tuple[int, ...]:
        """Input columns of ``channel`` ("inf" or "2"), every column of w when not given."""
        cols = self.w_inf if channel == "inf" else self.w2
        return tuple(range(nw)) if cols is None else cols

    @property
    def mixed(self) -> bool:
        """Both channels (an H-inf and an H2 row block): the mixed problem of eq. 29-41."""
        return bool(self.nz_inf and self.nz2)

    @property
    def objective(self) -> str:
        """The objective in words (for :class:`~paperlib.synthesis.records.Certificate`)."""
        if self.mu_max is not None:
            return f"gamma2^2 + {self.c_mu:g} gamma1^2 subject to gamma1 <= hinf_max"
        if not self.nz2:
            return "gamma1^2"
        if not self.nz_inf:
            return "gamma2^2"
        return f"{self.c_mu:g} gamma1^2 + {self.c_nu:g} gamma2^2"


@dataclass(frozen=True)
class _Plant:
    """Partitioned, normalised plant.

    ``x = T x'``, ``s = w0 s'``, ``w = sw w'``, ``u = su u'``, ``y = sy y'`` and z scaled by
    ``zs * zc`` (``zs`` the probe's level factor). The H-inf level of the normalised problem
    is ``(zs zc sw) gamma1`` and the H2 level ``(zs zc sw) gamma2 / sqrt(w0)``.
    """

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
    sw: float
    zc: float
    scaling: Scaling
    zs: float = 1.0

    @property
    def dims(self) -> tuple[int, int, int, int, int]:
        """(n, nw, nu, nz, ny)."""
        return (self.A.shape[0], self.B1.shape[1], self.B2.shape[1], self.C1.shape[0],
                self.C2.shape[0])

    def level_factor(self, channel: str) -> float:
        """Factor f with (normalised level) = f (user level)^2: mu = f gamma1^2, nu = f gamma2^2.

        ``channel`` is "inf" or "2" (the H2 level also carries the time scale).
        """
        f = (self.zs * self.zc * self.sw) ** 2
        return f if channel == "inf" else f / self.w0


def _as_statespace(P: Any) -> ct.StateSpace:
    """P as a validated continuous-time StateSpace.

    A transfer function is realized minimally and diagonally balanced first.

    Raises
    ------
    ValueError
        Not a StateSpace/TransferFunction, discrete time, or non-finite data.
    """
    given_tf = isinstance(P, ct.TransferFunction)
    if given_tf:
        # a transfer function has no internal states of its own: realize it minimally (the
        # direct tf -> ss realization is not minimal for MIMO: 75 states for the beam's
        # 13-state H-inf plant, with a spurious uncontrollable mode at s = +0.0427; SGC's
        # 3-state plant came out with 3 states here and 6 (each pole twice) under another
        # OpenBLAS kernel, which minreal's default tolerance kept)
        S = ct.ss(P)
        scale = float(np.linalg.norm(np.block([[S.A, S.B], [S.C, S.D]]))) if S.nstates else 0.0
        P = ct.minreal(S, tol=TF_MINREAL_RTOL * scale if scale > 0 else None, verbose=False)
    if not isinstance(P, ct.StateSpace):
        raise ValueError(f"P must be a control.StateSpace or TransferFunction, got "
                         f"{type(P).__name__}")
    if not ct.isctime(P, strict=False):
        raise ValueError("P must be a continuous-time system (dt = 0)")
    for name in "ABCD":
        if not np.all(np.isfinite(getattr(P, name))):
            raise ValueError(f"P.{name} has non-finite entries")
    if given_tf and P.nstates:
        P = _diagonally_balanced(P)
    return P


def _diagonally_balanced(P: ct.StateSpace) -> ct.StateSpace:
    """P in the state coordinates of an Osborne (diagonal) balancing of [[A, B], [C, 0]]."""
    t = _balance_vector(P.A, P.B, P.C)
    return ct.ss(P.A * t[None, :] / t[:, None], P.B / t[:, None], P.C * t[None, :], P.D,
                 inputs=P.input_labels, outputs=P.output_labels)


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
    data diagonally balanced as [[A, B2], [C2, 0]] (:func:`_balance_vector`) with a threshold
    relative to the blocks' own norms (:data:`~paperlib.synthesis.options.PBH_RTOL`).
    Balancing A alone was wrong for COMPleib's TF1-TF3 (an integrator chain feeding a pole
    at -1e-5 through 0.05): its scaling reached 3.4e10, multiplied C2 by as much, and
    [A; C2] at s = 0 looked rank deficient (relative singular value below 1e-10) although
    it is 0.62 unbalanced; the three plants design within 0.5 % of their references.
    """
    n = A.shape[0]
    scale = _balance_vector(A, B2, C2)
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
    """Geometric mean of the slowest and fastest pole magnitudes (poles below
    :data:`~paperlib.synthesis.options.TIME_SCALE_RTOL` times the fastest are zero)."""
    mags = np.abs(np.linalg.eigvals(A))
    if mags.size == 0 or mags.max() == 0:
        return 1.0
    mags = mags[mags > TIME_SCALE_RTOL * mags.max()]
    return float(np.sqrt(mags.min() * mags.max()))


def _exogenous_scales(B1: np.ndarray, C1: np.ndarray, D12: np.ndarray) -> tuple[float, float]:
    """(sw, zc): one scale for all of w and one for all of z, making the plant unit-free.

    ``sw`` makes ``||B1 sw||_F = sqrt(nw)`` and ``zc`` makes ``||zc C1||_F = sqrt(nz)`` (unit
    average column and row norms). A uniform state scaling x = t x' changes these by t and
    1/t, which the u and y scalings that follow absorb (they rescale B2, D12 and C2, D21
    together), so the normalised plant is the same for a plant given in other units of w,
    z, u, y, x or t (``test_scale_invariance``). Measured on the beam, against
    alternatives: a target tied to ||A|| (||A|| / w0 = 1.4e5 there, a stiff non-normal A)
    blew B1 and C1 up by 400 and every probe solve failed; one scale per z channel (H-inf
    rows, H2 rows) left the mixed optimum 3 % higher than one scale for all of z. If C1 = 0
    (z penalises u only) z is scaled by D12 instead. Scaling w as a whole and z as a whole
    leaves every problem unchanged (the objective's coefficients carry the factors); single
    columns of w or rows of z are not rescaled (that would change the norms).
    """
    nz, nw = C1.shape[0], B1.shape[1]
    nb, nc, nd = np.linalg.norm(B1), np.linalg.norm(C1), np.linalg.norm(D12)
    sw = float(np.sqrt(nw) / nb) if nb > 0 else 1.0
    zc = float(np.sqrt(nz) / nc) if nc > 0 else (float(np.sqrt(nz) / nd) if nd > 0 else 1.0)
    return sw, zc


def _prepare(P: ct.StateSpace, nmeas: int, ncon: int, spec: _Spec,
             opts: SynthesisOptions) -> _Plant:
    """Partition, check and normalise the plant (see the module docstring).

    Raises
    ------
    ValueError
        D22 != 0 or bad ``nmeas``/``ncon``.
    NotStabilizableError
        A mode in the closed right half plane fails a PBH test (on the plant as given: an
        unstable hidden mode makes every loop internally unstable).
    """
    parts = _partition(P, nmeas, ncon)
    _check_stabilizable(parts["A"], parts["B2"], parts["C2"])
    states_min = P.nstates
    if opts.minreal and P.nstates > 0:
        Pm = ct.minreal(P, verbose=False)
        if Pm.nstates < P.nstates:
            parts = _partition(Pm, nmeas, ncon)
        states_min = Pm.nstates
    A, B1, B2, C1, C2 = (parts[k] for k in ("A", "B1", "B2", "C1", "C2"))
    D11, D12, D21 = parts["D11"], parts["D12"], parts["D21"]
    balance_range = None
    if opts.balance:
        t = _balance_vector(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
        A, B1, B2 = A * t[None, :] / t[:, None], B1 / t[:, None], B2 / t[:, None]
        C1, C2 = C1 * t[None, :], C2 * t[None, :]
        balance_range = float(t.max() / t.min())
    w0 = _auto_time_scale(A) if opts.time_scale is None else float(opts.time_scale)
    r = 1.0 / np.sqrt(w0)
    A, B1, B2, C1, C2 = A / w0, B1 * r, B2 * r, C1 * r, C2 * r
    sw, zc = 1.0, 1.0
    su, sy = np.ones(B2.shape[1]), np.ones(C2.shape[0])
    if opts.io_scale:
        sw, zc = _exogenous_scales(B1, C1, D12)
        B1, D11, D21 = B1 * sw, D11 * (sw * zc), D21 * sw
        C1, D12 = C1 * zc, D12 * zc
        su = _io_scale(np.vstack([B1, D11]), np.vstack([B2, D12]), axis=0)
        sy = 1.0 / _io_scale(np.hstack([C1, D11]), np.hstack([C2, D21]), axis=1)
        B2, D12 = B2 * su[None, :], D12 * su[None, :]
        C2, D21 = C2 / sy[:, None], D21 / sy[:, None]
    scaling = Scaling(states=P.nstates, states_minimal=states_min, time_scale=w0,
                      w_scale=sw, z_scale=zc, u_scale=tuple(su.tolist()),
                      y_scale=tuple(sy.tolist()), balance_range=balance_range)
    return _Plant(A, B1, B2, C1, D11, D12, C2, D21, w0, su, sy, sw, zc, scaling)


def _io_scale(ref: np.ndarray, blocks: np.ndarray, axis: int) -> np.ndarray:
    """Scale factors making each column (axis 0) or row (axis 1) of blocks as large as ref."""
    target = np.linalg.norm(ref) / np.sqrt(ref.shape[1 - axis]) if ref.size else 1.0
    target = target if target > 0 else 1.0
    norms = np.linalg.norm(blocks, axis=axis)
    return np.where(norms > 0, target / np.where(norms > 0, norms, 1.0), 1.0)


def _shifted(pl: _Plant, sigma: float) -> _Plant:
    """The plant with A shifted to A + sigma I (sigma in rad/s, the user's time unit).

    Designing for the shifted plant and moving the controller back (A_K - sigma I) places
    every closed-loop pole at Re p <= -sigma (option ``decay_rate``).
    """
    shift = sigma / pl.w0     # A is in the time-scaled units s' = s / w0
    return dataclasses.replace(pl, A=pl.A + shift * np.eye(pl.A.shape[0]))


def _with_probe_scaling(pl: _Plant, zs: float, T: np.ndarray | None) -> _Plant:
    """The plant with the probe's level factor ``zs`` and Lyapunov transformation ``T``."""
    sc = dataclasses.replace(pl.scaling, lyapunov_balanced=T is not None,
                             z_scale=pl.zc * zs)
    if T is None:
        return dataclasses.replace(pl, zs=zs, scaling=sc)
    sc = dataclasses.replace(sc, lyapunov_balance_cond=float(np.linalg.cond(T)))
    return _state_transformed(dataclasses.replace(pl, zs=zs, scaling=sc), T)


def _state_transformed(pl: _Plant, T: np.ndarray) -> _Plant:
    """The plant in the state coordinates x = T x' (A' = T^-1 A T, B' = T^-1 B, C' = C T)."""
    Ti = np.linalg.inv(T)
    return dataclasses.replace(pl, A=Ti @ pl.A @ T, B1=Ti @ pl.B1, B2=Ti @ pl.B2,
                               C1=pl.C1 @ T, C2=pl.C2 @ T)
