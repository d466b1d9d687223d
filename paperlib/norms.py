"""H-infinity / H2 norms and independent closed-loop verification.

Xie & Yao (IMECE2005-81313), Remark 2: the optimal LMI values gamma_1, gamma_2 are only *upper
bounds* on the closed-loop H-inf and H2 norms (the common Lyapunov matrix of eq. 33 adds
conservatism). After a controller has been reconstructed, the achieved norms must be computed
directly from the closed loop. This module does that, with the checks that python-control's
``system_norm`` leaves out:

- ``system_norm(sys, 'inf')`` is an L-inf norm: finite for unstable systems. :func:`hinf_norm`
  checks stability first and returns ``inf`` for an unstable system.
- ``system_norm(sys, 2)`` returns ``inf`` for any nonzero D, even 1e-15 of round-off.
  :func:`h2_norm` treats D below a documented round-off threshold as zero and can optionally
  compute the H2 norm of the strictly proper part only.
- Frequency grids miss the peaks of lightly damped modes (damping 0.005 or less); the H-inf
  norm is computed by SLICOT ``AB13DD`` (Bruinsma-Steinbuch / Boyd-Balakrishnan level-set
  iteration), never from a grid.

All functions work on continuous-time :class:`control.StateSpace` objects. A
:class:`control.TransferFunction` is converted with :func:`control.ss` (the realization that
conversion returns is not necessarily balanced or minimal; pass a state-space model when you
care about conditioning).
"""
from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as sla
import slycot
from scipy.optimize import minimize_scalar

from paperlib.errors import VerificationError
from paperlib.validate import check_columns as _check_columns

__all__ = [
    "frequency_response",
    "transmission_zeros",
    "ZERO_POLISH_STEPS",
    "ZERO_POLISH_MAX_STEP",
    "STABILITY_RTOL",
    "STABILITY_ROUNDOFF_FACTOR",
    "EIG_ERROR_SAFETY",
    "HINF_REFINE_COUNT",
    "HINF_REFINE_WIDTH",
    "ROBUST_STABILITY_RTOL",
    "D_ROUNDOFF_RTOL",
    "GRAMIAN_AGREEMENT_RTOL",
    "HINF_CHECK_RTOL",
    "spectral_abscissa",
    "stability_tolerance",
    "is_stable",
    "least_damping",
    "certainly_stable_eigenvalues",
    "d_roundoff_tolerance",
    "hinf_norm",
    "h2_norm",
    "Verification",
    "verify",
]

#: Damping-ratio floor of the stability test (:func:`is_stable`): a pole counts as stable only
#: when ``-Re(p) > STABILITY_RTOL * |p|`` (plus the round-off term below). Relative to the pole's
#: own magnitude, so it does not change when time is rescaled. 1e-12 is 100x below the lightest
#: damping the norms are specified for (1e-10: 1/(s^2 + 2e-10 s + 1) has a finite H-inf norm 5e9)
#: and ~5000x above the relative round-off of a well-conditioned eigenvalue (~eps).
STABILITY_RTOL = 1e-12

#: Round-off term of the stability test, in units of ``eps * ||A_b||_2`` (``A_b`` the diagonally
#: balanced A): a backward-stable eigensolver returns the eigenvalues of ``A_b + E`` with
#: ``||E||`` a modest multiple of ``eps ||A_b||`` (O(n) in LAPACK's bound, ~sqrt(n) in practice),
#: so a pole closer than that to the axis cannot be told from a pole on it. 100 covers
#: ``sqrt(n)`` for n up to 141 states times an eigenvalue condition number ~8; the threshold is
#: ``2.2e-14 ||A_b||``. It is relative to the data (time units scale it like the poles, the
#: balancing undoes diagonal state scalings), and it replaces the former absolute floor of
#: 1e-9 rad/s that called 1/(1e12 s + 1) unstable. On the 298 stable closed loops of
#: tests/test_synthesis.py the smallest ``|abscissa| / ||A_b||`` is 9.2e-9 (the W_s pole at 0.01
#: next to controller poles at 1e6), 4e5x above it; a loop with the W_s pole next to a 2e9
#: controller pole keeps a factor 200. What it rejects: a mode at 1e-6 rad/s with damping
#: 1e-3 next to a pole at 1e6 (real part 4.5 eps ||A||, a generic perturbation of relative size
#: 5 eps destabilises it).
STABILITY_ROUNDOFF_FACTOR = 100.0

#: Smallest damping ratio ``-Re(p) / |p|`` of every closed-loop pole for :func:`verify` to call the
#: loop *robustly* stable. A loop that passes :func:`is_stable` but has a pole with damping below
#: 1e-6 is destabilised by a relative change of 1e-6 in one pole -- less than the accuracy of the
#: SDP data a controller is reconstructed from -- so it is reported, not accepted. 1e-6 is 5000x
#: below the lightest damping of any verified loop pole of this project (0.005, the beam's modal
#: damping, on the 298 stable loops of tests/test_synthesis.py) and 1e6x above
#: :data:`STABILITY_RTOL`. Per pole, hence invariant to the units of time and state: a scale
#: common to all poles (``||A||``) cannot be used, stiff loops with the W_s pole at -0.01 and
#: controller poles at 1e6 have ``|abscissa| / ||A_b||`` down to 9.2e-9.
ROBUST_STABILITY_RTOL = 1e-6

#: A feedthrough D is round-off in :func:`h2_norm` when ``max|D_ij| <= D_ROUNDOFF_RTOL *
#: ||C (sI - A)^-1 B||_inf``: a D that small changes no frequency response of the system by
#: more than 1e-13 relative. 1e-13 (~450 eps) covers the round-off of a closed-loop D computed
#: as ``D11 + D12 Dk D21`` whose exact value is 0 (a few eps times the loop's gain), and it is
#: relative to the system's own gain, so it follows the units of inputs and outputs. It is far
#: below any genuine feedthrough: D = 1e-12 on a system of gain 1 is *not* round-off (its H2 norm
#: is infinite). On the loops of tests/test_synthesis.py the H2-channel D is exactly 0 or 0.09.
D_ROUNDOFF_RTOL = 1e-13

#: Slack of the point-evaluation sanity check of :func:`hinf_norm` (round-off of
#: evaluating ``G(jw)`` on an ill-conditioned realization, not the accuracy of AB13DD).
HINF_CHECK_RTOL = 1e-5

#: Number of the highest candidate frequencies (AB13DD's peak, 0, ``|Im p|`` and ``|p|`` of every
#: pole) around which :func:`hinf_norm` maximises ``sigma_max(G(jw))`` locally. AB13DD's peak
#: frequency comes from Hamiltonian eigenvalues accurate to ~sqrt(eps): on a 62-state loop with
#: a mode at 1e-3 rad/s (damping 1e-4) its value was 6e-7 below the peak, whatever its tol. Four
#: covers AB13DD's peak plus the three strongest poles at a few ms for 141 states.
HINF_REFINE_COUNT = 4

#: Half-width of the local search of :func:`hinf_norm` around a candidate, in units of the
#: damping ratio of the nearest pole (relative frequency, on a log scale): a resonance peak has
#: relative half-power width ~zeta and a neighbouring dynamic shifts it by less. Floor 1e-12 and
#: ceiling 0.5 keep the search inside one decade for real or undamped-looking poles.
HINF_REFINE_WIDTH = 8.0

#: Relative disagreement between the controllability- and observability-Gramian H2 values
#: above which :func:`h2_norm` warns and falls back to SLICOT ``AB13BD``.
GRAMIAN_AGREEMENT_RTOL = 1e-6

#: Safety factor of :func:`certainly_stable_eigenvalues` over the first-order eigenvalue
#: error bound eps ||A|| kappa (round-off of a backward-stable eigensolver).
EIG_ERROR_SAFETY = 1e3


# ----------------------------------------------------------------------------------------
# input handling
# ----------------------------------------------------------------------------------------
def _as_statespace(sys) -> ct.StateSpace:
    """Return ``sys`` as a continuous-time StateSpace with finite matrices.

    Raises
    ------
    TypeError
        If ``sys`` is neither a StateSpace nor a TransferFunction.
    ValueError
        If the system is discrete-time or a matrix holds NaN/inf.
    """
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys)  # note: realization from tf2ss, not balanced
    if not isinstance(sys, ct.StateSpace):
        raise TypeError(f"expected control.StateSpace (or TransferFunction), got {type(sys)!r}")
    if not sys.isctime():
        raise ValueError(f"only continuous-time systems are supported (dt={sys.dt!r})")
    for name in ("A", "B", "C", "D"):
        mat = np.asarray(getattr(sys, name), dtype=float)
        if not np.all(np.isfinite(mat)):
            raise ValueError(f"system matrix {name} contains non-finite entries (NaN or inf)")
    return sys


def _balanced(sys: ct.StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diagonal (Osborne/LAPACK gebal) state scaling: ``A_b = T^-1 A T, B_b = T^-1 B, C_b = C T``.

    A diagonal similarity changes neither poles nor transfer function, but it equalises the
    row/column norms of stiff realizations (pole ratios ~1e5) before eigenvalue or Lyapunov
    computations. Permutation is disabled so that T stays diagonal.
    """
    A = np.asarray(sys.A, dtype=float)
    if A.shape[0] == 0:
        return A, np.asarray(sys.B, dtype=float), np.asarray(sys.C, dtype=float)
    Ab, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    Bb = np.asarray(sys.B, dtype=float) / scale[:, None]
    Cb = np.asarray(sys.C, dtype=float) * scale[None, :]
    return Ab, Bb, Cb


def _poles(sys: ct.StateSpace) -> np.ndarray:
    """Eigenvalues of the balanced A (empty for a static gain)."""
    return _poles_and_scale(sys)[0]


def _poles_and_scale(sys: ct.StateSpace) -> tuple[np.ndarray, float]:
    """Eigenvalues of the balanced A and ``||A_b||_2`` (the data's frequency scale)."""
    Ab, _, _ = _balanced(sys)
    if Ab.shape[0] == 0:
        return np.zeros(0, dtype=complex), 0.0
    return np.linalg.eigvals(Ab), float(np.linalg.norm(Ab, 2))


def _check_tolerance(name: str, value, upper: float | None = None) -> float:
    """``value`` as a float, finite and >= 0 (and < ``upper`` if given); else ValueError."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not np.isfinite(out) or out < 0.0 or (upper is not None and out >= upper):
        allowed = f"[0, {upper:g})" if upper is not None else "[0, inf)"
        raise ValueError(f"{name} must be finite and in {allowed}, got {value!r}")
    return out


# ----------------------------------------------------------------------------------------
# stability
# ----------------------------------------------------------------------------------------
def spectral_abscissa(sys) -> float:
    """Largest real part of the poles (eigenvalues of A).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system (a TransferFunction is converted with ``control.ss``).

    Returns
    -------
    float
        ``max Re(eig(A))``; ``-inf`` for a system without states.

    Raises
    ------
    TypeError
        ``sys`` is not a StateSpace or TransferFunction.
    ValueError
        Non-finite matrices or a discrete-time system.

    Examples
    --------
    >>> import control as ct
    >>> spectral_abscissa(ct.tf(1, [1, 3, 2]))
    -1.0
    """
    poles = _poles(_as_statespace(sys))
    return float(np.max(poles.real)) if poles.size else float("-inf")


def stability_tolerance(sys, rtol: float = STABILITY_RTOL) -> np.ndarray:
    """Per-pole distances to the imaginary axis below which :func:`is_stable` says "not stable".

    ``rtol * |p| + STABILITY_ROUNDOFF_FACTOR * eps * ||A_b||_2`` for each pole ``p`` of the
    diagonally balanced ``A_b``. Both terms are relative to the data: rescaling time multiplies
    them by the same factor as the poles, a diagonal state scaling is undone by the balancing,
    and inputs and outputs do not enter. The first is a damping-ratio floor (each pole judged on
    its own scale, so that a controller pole at -2e9 does not make a pole at -0.7 look
    unstable); the second is the round-off of the eigensolver (a pole at -1e-12 next to one at
    -2e9 is indistinguishable from 0, while the single pole of 1/(1e12 s + 1) is not).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    rtol : float, default :data:`STABILITY_RTOL`
        Damping-ratio floor.

    Returns
    -------
    numpy.ndarray
        One non-negative tolerance per pole (empty without states).

    Raises
    ------
    ValueError
        ``rtol`` negative or non-finite; non-finite matrices or a discrete-time system.

    Examples
    --------
    >>> import control as ct
    >>> bool(stability_tolerance(ct.ss(-1e-12, 1, 1, 0))[0] < 1e-20)
    True
    """
    rtol = _check_tolerance("rtol", rtol)
    poles, scale = _poles_and_scale(_as_statespace(sys))
    return rtol * np.abs(poles) + STABILITY_ROUNDOFF_FACTOR * np.finfo(float).eps * scale


def certainly_stable_eigenvalues(A) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of ``A`` and which of them are in the open left half plane beyond round-off.

    An eigenvalue counts as certainly stable when ``Re(lam) < -EIG_ERROR_SAFETY * eps *
    ||A_b||_2 * kappa(lam)``, with ``A_b`` the diagonally balanced A and ``kappa`` the
    eigenvalue's condition number ``||x|| ||y|| / |y^H x|`` (right and left eigenvectors).
    The right side bounds the round-off of the computed eigenvalue, so the test is invariant
    to the units of the state and of time (a plant scaled by 1e-6..1e6 gives the same
    answer), unlike a threshold against ``||A||`` alone: on the 4-mode beam (||A|| = 1.5e7)
    that threshold, 1e-9 ||A||, called the stable W_s pole at -0.01 "not stable". A defective
    eigenvalue (a double integrator) has kappa = inf and is never certainly stable.

    Exact zeros of ``A`` are used: A is permuted to block-triangular form (the strongly
    connected components of its nonzero pattern, as a cascade of subsystems gives them) and
    the eigenvalues and bounds are those of each diagonal block (the spectrum of a
    block-triangular matrix is the union of its diagonal blocks' spectra, exactly). A
    weight's pole next to the plant's rigid-body double pole is then judged in its own
    block: in the beam's generalized plant with W_s's pole at -1e-4, the whole matrix gives
    that eigenvalue kappa = 3e6 and a bound of 7e-4 (it was called uncertain, and the PBH
    test then called the plant "not detectable", W_s's states being unobservable from y);
    its own 2-state block gives kappa = 1 and a bound of 2e-12.

    Used by the synthesis' PBH check (which modes need a rank test), where a false "not
    certainly stable" only costs a rank test. It is *not* the stability test of the norms and
    of verification (:func:`is_stable`): on the engine's beam loops, nearly coincident slow
    poles (the W_s pole and a controller pole near -0.01) have kappa large enough that this
    bound called a loop with spectral abscissa -0.009 uncertain (measured at alpha = 7.2 of
    the alpha search).

    Parameters
    ----------
    A : array_like
        Square real matrix.

    Returns
    -------
    eigenvalues : numpy.ndarray
        Complex eigenvalues of the balanced ``A`` (same spectrum).
    stable : numpy.ndarray of bool
        Whether each is certainly in the open left half plane.

    Examples
    --------
    >>> lam, ok = certainly_stable_eigenvalues([[-1e-12]])
    >>> bool(ok[0])
    True
    >>> bool(certainly_stable_eigenvalues([[0.0, 1.0], [0.0, 0.0]])[1].any())
    False
    """
    A = np.asarray(A, dtype=float)
    if A.shape[0] == 0:
        return np.zeros(0, dtype=complex), np.zeros(0, dtype=bool)
    parts = [_block_eigenvalues(A[np.ix_(idx, idx)]) for idx in _triangular_blocks(A)]
    return (np.concatenate([lam for lam, _ in parts]),
            np.concatenate([ok for _, ok in parts]))


def _triangular_blocks(A: np.ndarray) -> list[np.ndarray]:
    """Index sets of the diagonal blocks of a block-triangular permutation of ``A``.

    The strongly connected components of the directed graph with an edge i -> j where
    A[i, j] != 0: between two components, entries are zero in one direction, so under a
    topological order of the components A is block triangular.
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    _, labels = connected_components(csr_matrix(A != 0), directed=True, connection="strong")
    return [np.flatnonzero(labels == k) for k in np.unique(labels)]


def _block_eigenvalues(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of one diagonal block and whether each is certainly stable (its bound)."""
    Ab, _ = sla.matrix_balance(A, permute=False)
    lam, yl, xr = sla.eig(Ab, left=True, right=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        dots = np.abs(np.sum(np.conj(yl) * xr, axis=0))
        kappa = np.linalg.norm(yl, axis=0) * np.linalg.norm(xr, axis=0) / dots
    kappa = np.where(np.isfinite(kappa), kappa, np.inf)
    bound = EIG_ERROR_SAFETY * np.finfo(float).eps * np.linalg.norm(Ab, 2) * kappa
    return lam, lam.real < -bound


def is_stable(sys, margin: float = 0.0, rtol: float = STABILITY_RTOL) -> bool:
    """Whether every pole satisfies ``Re(p) < -(margin + tol_p)``, ``tol_p`` from
    :func:`stability_tolerance`.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    margin : float, default 0.0
        Required decay rate (rad/s, so in the system's time units). With the default, the test
        is strict negativity up to round-off.
    rtol : float, default :data:`STABILITY_RTOL` (1e-12)
        Damping-ratio floor: a pole with ``-Re(p) <= rtol * |p|`` counts as not stable. The
        round-off term ``STABILITY_ROUNDOFF_FACTOR * eps * ||A_b||`` (2.2e-14 relative to the
        balanced A) always applies: double integrators, undamped modes and eigenvalues computed
        as ``+-1e-14`` on an O(1) system count as *not* stable, whatever ``rtol``.

    Returns
    -------
    bool
        ``True`` for a system without states. The answer does not change when time, states,
        inputs or outputs are rescaled (the thresholds are relative to the data).

    Raises
    ------
    ValueError
        ``margin`` non-finite, ``rtol`` negative or non-finite; non-finite matrices or a
        discrete-time system.

    Examples
    --------
    >>> import control as ct
    >>> is_stable(ct.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0))  # double integrator
    False
    >>> is_stable(ct.tf(1, [1e12, 1]))  # slow, but stable in any time unit
    True
    """
    rtol = _check_tolerance("rtol", rtol)
    try:
        margin = float(margin)
    except (TypeError, ValueError):
        raise ValueError(f"margin must be a real number, got {margin!r}") from None
    if not np.isfinite(margin):
        raise ValueError(f"margin must be finite, got {margin!r}")
    sys = _as_statespace(sys)
    if sys.nstates == 0:
        return True
    poles, scale = _poles_and_scale(sys)
    tol = rtol * np.abs(poles) + STABILITY_ROUNDOFF_FACTOR * np.finfo(float).eps * scale
    return bool(np.all(poles.real < -(margin + tol)))


def least_damping(sys) -> float:
    """Smallest damping ratio ``-Re(p) / |p|`` over the poles (the relative stability margin).

    Invariant to the units of time, states, inputs and outputs; 1 for real stable poles,
    0 for a pole on the imaginary axis (or at 0), negative for an unstable pole.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.

    Returns
    -------
    float
        ``inf`` for a system without states.

    Raises
    ------
    ValueError
        Non-finite matrices or a discrete-time system.

    Examples
    --------
    >>> import control as ct
    >>> round(least_damping(ct.tf(1, [1, 0.2, 1])), 12)
    0.1
    """
    poles = _poles(_as_statespace(sys))
    return _least_damping(poles)


def _least_damping(poles: np.ndarray) -> float:
    if not poles.size:
        return float("inf")
    mags = np.abs(poles)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(mags > 0, -poles.real / np.where(mags > 0, mags, 1.0), 0.0)
    return float(np.min(zeta))


# ----------------------------------------------------------------------------------------
# H-infinity norm
# ----------------------------------------------------------------------------------------
def _schur_solve(T: np.ndarray, ZB: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``(s_k I - T)^-1 ZB`` for every ``s_k``, T upper triangular: back substitution.

    Vectorised over the points ``s`` (shape (N,)); returns shape (N, n, m). Only elementwise
    operations accumulated in a fixed order (no BLAS call, no reduction), so for a given T
    the result does not depend on the BLAS kernel or on numpy's SIMD level. A point on a
    pole gives inf or nan there.
    """
    n, m = ZB.shape
    X = np.zeros((s.size, n, m), dtype=complex)
    with np.errstate(all="ignore"):
        for k in range(n - 1, -1, -1):
            acc = np.broadcast_to(ZB[k], (s.size, m)).astype(complex)
            for j in range(k + 1, n):
                if T[k, j] != 0:
                    acc = acc + T[k, j] * X[:, j, :]
            X[:, k, :] = acc / (s - T[k, k])[:, None]
    return X


def frequency_response(sys, omega) -> np.ndarray:
    """``G(j omega)`` of a continuous-time system on a grid, shape (len(omega), ny, nu).

    From the complex Schur form of A (see :class:`_Response` for why that form is accurate
    at lightly damped poles), after an exact diagonal balancing, and back substitution
    vectorised over the grid: one Schur decomposition per call instead of one Hessenberg
    reduction and solve per frequency and channel (python-control's ``sys(1j w)``). Measured
    on the beam's 18-state truth model, 21,051 frequencies: about 1 us per point and channel
    against 18 us, and a relative error of 1e-15 against a solve refined in extended
    precision where python-control's was 2e-7 (at 1e-3 rad/s) and 4e-9 (at the 34.6 rad/s
    antiresonance).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system.
    omega : array_like
        1-D grid of finite frequencies [rad/s].

    Returns
    -------
    numpy.ndarray
        Complex, shape (len(omega), ny, nu); inf or nan at a frequency on a pole.

    Raises
    ------
    ValueError
        If ``omega`` is not a 1-D array of finite numbers, or ``sys`` is discrete-time.

    Examples
    --------
    >>> G = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> np.round(frequency_response(G, [0.0, 1.0])[:, 0, 0], 12).tolist()
    [(1+0j), (0.5-0.5j)]
    """
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 1 or not np.all(np.isfinite(omega)):
        raise ValueError("omega must be a 1-D array of finite frequencies [rad/s]")
    sys = _as_statespace(sys)
    if sys.dt not in (0, None):
        raise ValueError(f"sys must be continuous-time, got dt = {sys.dt!r}")
    # diagonal balancing first (exact powers of 2, :func:`_balanced`): the beam's stiff modes
    # make ||A|| large against its slow dynamics, and the Schur form's backward error is
    # relative to ||A|| (unbalanced: 6e-7 relative error near the beam's antiresonance)
    A, B, C = _balanced(sys)
    D = np.asarray(sys.D, dtype=float)
    if A.shape[0] == 0:
        return np.broadcast_to(D.astype(complex), (omega.size, *D.shape)).copy()
    T, Z = sla.rsf2csf(*sla.schur(A, output="real"))
    X = _schur_solve(T, Z.conj().T @ B, 1j * omega)
    CZ = C @ Z
    G = np.broadcast_to(D.astype(complex), (omega.size, *D.shape)).copy()
    with np.errstate(all="ignore"):
        for k in range(A.shape[0]):        # G = D + CZ X, accumulated in a fixed order
            G = G + CZ[None, :, k, None] * X[:, None, k, :]
    return G


class _Response:
    """``sigma_max(G(jw))`` from a Schur form of A (one triangular solve per frequency).

    The real Schur form, made complex by ``rsf2csf``, keeps the real part of a lightly damped
    pole as LAPACK's 2x2 standardisation computes it (from the block's trace), so
    ``jw - lambda`` at the resonance is not a difference of two O(1) numbers: at a damping
    1e-10 peak on a modal realization the value is accurate to ~1e-15, where an LU solve of
    ``jwI - A`` or the complex Schur form (``zgees``) lose ~eps/zeta (1e-6). On a companion
    realization the eigenvalue itself is only that accurate (~1e-7 at zeta 1e-10).
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray):
        T, Z = sla.rsf2csf(*sla.schur(A, output="real"))
        self.T, self.ZB, self.CZ, self.D = T, Z.conj().T @ B, C @ Z, D
        self.n = A.shape[0]
        self.best, self.best_w = 0.0, float("nan")

    def __call__(self, w: float) -> float:
        M = (1j * w) * np.eye(self.n) - self.T
        try:  # LU of a triangular matrix does not pivot: this is the back substitution
            with np.errstate(all="ignore"):
                X = np.linalg.solve(M, self.ZB)
        except np.linalg.LinAlgError:
            return 0.0
        G = self.D + self.CZ @ X
        if not np.all(np.isfinite(G)):
            return 0.0  # w within round-off of a pole (only when not stable beyond round-off)
        value = float(np.linalg.svd(G, compute_uv=False)[0]) if G.size else 0.0
        if value > self.best:
            self.best, self.best_w = value, float(w)
        return value


def _refine_peak(resp: _Response, w0: float, poles: np.ndarray) -> None:
    """Maximise ``sigma_max`` on ``w0 * exp(h u)``, ``|u| <= 1``, h from the nearest pole."""
    if not (np.isfinite(w0) and w0 > 0.0):
        return
    mags = np.abs(poles)
    k = int(np.argmin(np.abs(np.log(np.maximum(mags, 1e-300) / w0))))
    zeta = -poles[k].real / mags[k] if mags[k] > 0 else 1.0
    h = float(np.clip(HINF_REFINE_WIDTH * zeta, 1e-12, 0.5))
    minimize_scalar(lambda u: -resp(w0 * np.exp(h * u)), bounds=(-1.0, 1.0), method="bounded",
                    options={"xatol": 1e-7, "maxiter": 200})


def hinf_norm(sys, rtol: float = 1e-8) -> float:
    """H-infinity norm of a continuous-time system (``inf`` if unstable).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system (a TransferFunction is converted with ``control.ss``).
    rtol : float, default 1e-8
        Relative accuracy requested from SLICOT ``AB13DD`` (in (0, 1)); the returned value is
        then refined by local maximisation, which does not depend on it.

    Returns
    -------
    float
        ``sup_w sigma_max(G(jw))`` if :func:`is_stable`, else ``inf``; ``sigma_max(D)`` for a
        static gain. Rescaling inputs or outputs scales it by the same factor, rescaling
        time or states leaves it unchanged (to ~1e-12 on well-conditioned data).

    Raises
    ------
    TypeError
        ``sys`` is not a StateSpace or TransferFunction.
    ValueError
        ``rtol`` outside (0, 1); non-finite matrices or a discrete-time system.

    Notes
    -----
    Remark 2 of the paper: the LMI value gamma_1 only bounds this norm; the achieved value is
    computed here, in four steps, all relative to the data:

    1. the diagonally balanced realization is rescaled in time by the power of 2 nearest its
       spectral radius (exact in floating point), so no tolerance inside SLICOT sees the units;
    2. SLICOT ``AB13DD`` (Bruinsma-Steinbuch / Boyd-Balakrishnan level sets) gives a peak and
       its frequency;
    3. ``sigma_max(G(jw))`` is evaluated at that frequency, at 0, at infinity and at every
       pole's ``|Im p|`` and ``|p|``, from a real Schur form (see :class:`_Response`);
    4. around the :data:`HINF_REFINE_COUNT` highest of these frequencies, ``sigma_max`` is
       maximised locally over a relative width :data:`HINF_REFINE_WIDTH` times the nearest
       pole's damping ratio. AB13DD's frequency is only as accurate as the Hamiltonian's
       imaginary eigenvalues (~sqrt(eps)): on a 62-state system with a mode at 1e-3 rad/s,
       damping 1e-4, its value was 6e-7 below the peak at any ``tol``; refined, 2e-9.

    The result is the best point value (a lower bound of the norm up to the round-off of one
    evaluation), or AB13DD's value if that is larger by more than :data:`HINF_CHECK_RTOL`
    (a peak the evaluations did not reproduce). If the point value exceeds AB13DD's by more
    than ``10 rtol + HINF_CHECK_RTOL`` (1e-5) relative, a ``RuntimeWarning`` is issued (AB13DD
    missed a peak). Damping ratios down to 1e-10 (and below, down to :data:`STABILITY_RTOL`)
    give finite values, accurate to ~1e-15 on a modal realization and to the accuracy of
    the eigenvalue's real part otherwise (~1e-7 at damping 1e-10 on a companion form).

    Examples
    --------
    >>> import control as ct
    >>> float(f"{hinf_norm(ct.tf(1, [1e12, 1])):.12g}")
    1.0
    >>> round(hinf_norm(ct.tf(1, [1, 2e-10, 1])) / 5e9, 5)   # damping 1e-10: ~eps/zeta accurate
    1.0
    """
    rtol = _check_tolerance("rtol", rtol, upper=1.0)
    if rtol == 0.0:
        raise ValueError("rtol must be positive (relative accuracy of AB13DD), got 0.0")
    sys = _as_statespace(sys)
    D = np.asarray(sys.D, dtype=float)
    if sys.nstates == 0:
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    if not is_stable(sys):
        return float("inf")
    if sys.ninputs == 0 or sys.noutputs == 0:
        return 0.0
    A, B, C = _balanced(sys)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    poles0 = np.linalg.eigvals(A)
    t = 2.0 ** np.round(np.log2(np.max(np.abs(poles0))))   # exact time rescaling s = t s'
    A, B, poles = A / t, B / t, poles0 / t
    jobd = "D" if np.any(D != 0) else "Z"
    gpeak, fpeak = slycot.ab13dd("C", "I", "S", jobd, n, m, p, A, np.eye(n), B, C, D, tol=rtol)
    gpeak = float(gpeak)
    resp = _Response(A, B, C, D)
    resp.best = float(np.linalg.norm(D, 2))          # the value at infinite frequency
    cands = np.array([0.0, float(fpeak), *np.abs(poles.imag), *np.abs(poles)])
    cands = cands[np.isfinite(cands)]
    values = np.array([resp(w) for w in cands])
    top = [float(fpeak)] + [float(w) for w in cands[np.argsort(-values)] if w != fpeak]
    for w in top[:HINF_REFINE_COUNT]:
        _refine_peak(resp, w, poles)
    best = resp.best
    if best > gpeak * (1.0 + 10.0 * rtol + HINF_CHECK_RTOL):
        warnings.warn(f"AB13DD returned {gpeak:.10g} below the point evaluation {best:.10g} "
                      f"(at {resp.best_w * t:.10g} rad/s); returning the latter",
                      RuntimeWarning, stacklevel=2)
    # the refined point value is the answer (it does not depend on AB13DD's tolerance); only if
    # AB13DD reports a peak no evaluation reproduces is its (larger, safe) value kept
    return best if best >= gpeak * (1.0 - HINF_CHECK_RTOL) else gpeak


# ----------------------------------------------------------------------------------------
# H2 norm
# ----------------------------------------------------------------------------------------
def d_roundoff_tolerance(sys, rtol: float = D_ROUNDOFF_RTOL) -> float:
    """Default feedthrough round-off threshold of :func:`h2_norm`: ``rtol * ||C (sI-A)^-1 B||_inf``.

    The threshold is relative to the peak gain of the strictly proper part, so it follows the
    units of inputs and outputs exactly and does not depend on those of time or states: a D at
    or below it changes no frequency response by more than ``rtol`` relative. There is no
    absolute floor (the former ``max(1, ...)`` made D = 1e-12 on a gain-1 system "round-off").

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    rtol : float, default :data:`D_ROUNDOFF_RTOL` (1e-13)
        Relative threshold.

    Returns
    -------
    float
        0 for a system without states (any nonzero D is then genuine), ``inf`` if the system is
        not :func:`is_stable` (its H2 norm is infinite anyway).

    Raises
    ------
    ValueError
        ``rtol`` negative or non-finite; non-finite matrices or a discrete-time system.

    Examples
    --------
    >>> import control as ct
    >>> float(f"{d_roundoff_tolerance(ct.ss(-1.0, 1.0, 2.0, 0.0)):.6g}")
    2e-13
    """
    rtol = _check_tolerance("rtol", rtol)
    sys = _as_statespace(sys)
    if sys.nstates == 0 or sys.ninputs == 0 or sys.noutputs == 0:
        return 0.0
    strictly = ct.ss(sys.A, sys.B, sys.C, np.zeros_like(np.asarray(sys.D, dtype=float)))
    return rtol * hinf_norm(strictly)


def _gramian_traces(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[float, float]:
    """``trace(C Wc C')`` and ``trace(B' Wo B)`` from the two Lyapunov equations (symmetrised)."""
    Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    Wc = 0.5 * (Wc + Wc.T)
    Wo = 0.5 * (Wo + Wo.T)
    return float(np.trace(C @ Wc @ C.T)), float(np.trace(B.T @ Wo @ B))


def _h2_slicot(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """H2 norm by SLICOT ``AB13BD`` (coprime factorization + square-root Lyapunov solver)."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    return float(slycot.ab13bd("C", "H", n, m, p, A.copy(), B.copy(), C.copy(),
                               np.zeros((p, m)), 0.0))


def h2_norm(sys, d_tol: float | None = None, strictly_proper: bool = False) -> float:
    """H2 norm of a continuous-time system (``inf`` if unstable or with a genuine D).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system (a TransferFunction is converted with ``control.ss``).
    d_tol : float, optional
        ``max|D_ij|`` at or below this (absolute, in the system's units) is round-off and
        ignored. Default :func:`d_roundoff_tolerance`: ``D_ROUNDOFF_RTOL`` (1e-13) times the
        H-inf norm of the strictly proper part.
    strictly_proper : bool, default False
        If True, ignore D whatever its size and return the H2 norm of the strictly proper part
        ``C (sI - A)^-1 B``. That is what Lemma 1 (eq. 31) of the paper bounds when its
        condition ``D_2c = 0`` is dropped: the LMI never sees D_2c.

    Returns
    -------
    float
        ``sqrt(trace(C Wc C'))``, ``inf`` if not :func:`is_stable` or if ``max|D| > d_tol``
        (unless ``strictly_proper``); 0 for a system without states and zero D.

    Raises
    ------
    TypeError
        ``sys`` is not a StateSpace or TransferFunction.
    ValueError
        ``d_tol`` negative or non-finite; non-finite matrices or a discrete-time system.

    Notes
    -----
    The state is diagonally balanced (``scipy.linalg.matrix_balance``) first; then both the
    controllability value ``trace(C Wc C')`` and the observability value ``trace(B' Wo B)`` are
    computed (equal in exact arithmetic). If both are non-negative and agree within
    :data:`GRAMIAN_AGREEMENT_RTOL` (1e-6) relative, the larger is returned. Otherwise the
    realization is ill-conditioned in a way diagonal balancing cannot fix (e.g. B large and C
    small along rotated state directions: ``C Wc C'`` is then a sum of huge terms cancelling):
    a ``RuntimeWarning`` is issued and the value of SLICOT ``AB13BD`` (square-root Lyapunov on a
    coprime factorization, the method behind ``control.system_norm(sys, 2)``) is returned; it
    stays accurate (~1e-7) where the plain Gramian traces are off by a factor 25.

    Examples
    --------
    >>> import control as ct
    >>> round(h2_norm(ct.ss(-1.0, 1.0, 1.0, 0.0)) ** 2, 12)   # 1/(s+1): 1/2
    0.5
    >>> h2_norm(ct.ss(-1.0, 1.0, 1.0, 1e-12))                  # D = 1e-12 x the gain: genuine
    inf
    >>> round(h2_norm(ct.ss(-1.0, 1.0, 1.0, 1e-15)) ** 2, 12)  # 1e-15: round-off
    0.5
    """
    if d_tol is not None:
        d_tol = _check_tolerance("d_tol", d_tol)
    sys = _as_statespace(sys)
    D = np.asarray(sys.D, dtype=float)
    d_max = float(np.max(np.abs(D))) if D.size else 0.0
    if sys.nstates == 0 or sys.ninputs == 0 or sys.noutputs == 0:
        return 0.0 if strictly_proper or d_max <= (d_tol or 0.0) else float("inf")
    if not is_stable(sys):
        return float("inf")
    if not strictly_proper and d_max > 0.0:
        tol = d_roundoff_tolerance(sys) if d_tol is None else d_tol
        if d_max > tol:
            return float("inf")
    A, B, C = _balanced(sys)
    tc, to = _gramian_traces(A, B, C)
    value = max(tc, to)
    if min(tc, to) >= 0.0 and abs(tc - to) <= GRAMIAN_AGREEMENT_RTOL * value:
        return float(np.sqrt(value))
    slicot = _h2_slicot(A, B, C)
    warnings.warn(f"H2 Gramian traces disagree (controllability {tc:.12g}, observability "
                  f"{to:.12g}): ill-conditioned realization; returning the SLICOT AB13BD value "
                  f"{slicot:.12g}**2", RuntimeWarning, stacklevel=2)
    return slicot


# ----------------------------------------------------------------------------------------
# closed-loop verification
# ----------------------------------------------------------------------------------------
def _exceeds(achieved: float | None, bound: float | None, rtol: float) -> bool:
    """Whether an achieved norm exceeds its bound by more than ``rtol`` relative."""
    if achieved is None or bound is None:
        return False
    return not achieved <= bound * (1.0 + rtol)


@dataclass(frozen=True)
class Verification:
    """Result of :func:`verify`: achieved closed-loop quantities next to the LMI bounds.

    Attributes
    ----------
    stable : bool
        Closed loop passes :func:`is_stable`.
    spectral_abscissa : float
        Largest real part of the closed-loop poles.
    fastest_pole, slowest_pole : float
        Largest and smallest ``|p|`` over the closed-loop poles (``nan`` without states).
    n_states : int
        Closed-loop order.
    gamma1, gamma2 : float or None
        Achieved H-inf norm of the H-inf channel, H2 norm of the H2 channel (None if not asked).
    gamma1_bound, gamma2_bound : float or None
        Bounds from the synthesis (LMI values gamma_1, gamma_2 of the paper).
    rtol : float
        Relative slack allowed above a bound.
    closed_loop : control.StateSpace
        ``P.lft(K)`` (not part of equality or repr).
    robustly_stable : bool or None
        Stable and every pole's damping ratio ``-Re(p) / |p|`` at least :attr:`robust_rtol`
        (None: not assessed, for results built without it).
    least_damping : float
        Smallest damping ratio over the closed-loop poles (:func:`least_damping`).
    robust_rtol : float
        Damping-ratio floor used for :attr:`robustly_stable` (:data:`ROBUST_STABILITY_RTOL`).
    """

    stable: bool
    spectral_abscissa: float
    fastest_pole: float
    slowest_pole: float
    n_states: int
    gamma1: float | None
    gamma2: float | None
    gamma1_bound: float | None
    gamma2_bound: float | None
    rtol: float
    closed_loop: ct.StateSpace | None = field(default=None, repr=False, compare=False)
    robustly_stable: bool | None = None
    least_damping: float = float("nan")
    robust_rtol: float = ROBUST_STABILITY_RTOL

    @property
    def failures(self) -> tuple[str, ...]:
        """Reasons the verification failed (empty when :attr:`ok`)."""
        out = []
        if not self.stable:
            out.append(f"closed loop unstable (spectral abscissa {self.spectral_abscissa:.6g})")
        elif self.robustly_stable is False:
            out.append(f"closed loop not robustly stable: least damping ratio -Re(p)/|p| = "
                       f"{self.least_damping:.3g} below {self.robust_rtol:.3g} (spectral "
                       f"abscissa {self.spectral_abscissa:.6g}, slowest pole "
                       f"{self.slowest_pole:.6g} rad/s)")
        if _exceeds(self.gamma1, self.gamma1_bound, self.rtol):
            out.append(f"H-inf norm {self.gamma1:.6g} exceeds bound {self.gamma1_bound:.6g}")
        if _exceeds(self.gamma2, self.gamma2_bound, self.rtol):
            out.append(f"H2 norm {self.gamma2:.6g} exceeds bound {self.gamma2_bound:.6g}")
        return tuple(out)

    @property
    def ok(self) -> bool:
        """Stable and every achieved norm within ``(1 + rtol)`` of its bound."""
        return not self.failures

    def summary(self) -> str:
        """Human-readable multi-line report."""
        def line(name: str, achieved: float | None, bound: float | None) -> str:
            if achieved is None:
                return f"  {name}: not computed"
            txt = f"  {name}: achieved {achieved:.6g}"
            if bound is not None:
                ratio = achieved / bound if bound > 0 else float("inf")
                txt += f", bound {bound:.6g} (achieved/bound {ratio:.4f})"
            return txt

        return "\n".join([
            f"Closed-loop verification: {'OK' if self.ok else 'FAILED'}",
            f"  stable: {self.stable} (spectral abscissa {self.spectral_abscissa:.6g}, "
            f"{self.n_states} states)",
            f"  robustly stable: {self.robustly_stable} (least damping ratio "
            f"{self.least_damping:.3g}, required {self.robust_rtol:.3g})",
            f"  pole magnitudes: slowest {self.slowest_pole:.6g}, fastest {self.fastest_pole:.6g} rad/s",
            line("gamma1 (H-inf)", self.gamma1, self.gamma1_bound),
            line("gamma2 (H2)", self.gamma2, self.gamma2_bound),
            *(f"  failure: {f}" for f in self.failures),
        ])

    def raise_if_failed(self) -> Verification:
        """Raise :class:`~paperlib.errors.VerificationError` unless :attr:`ok`; else return self.

        Raises
        ------
        VerificationError
            With ``status`` "unstable", "not robustly stable" or "norm exceeds bound" (the
            first that applies) and every failure in the message.
        """
        if not self.ok:
            if not self.stable:
                status = "unstable"
            elif self.robustly_stable is False:
                status = "not robustly stable"
            else:
                status = "norm exceeds bound"
            raise VerificationError("; ".join(self.failures) + "\n" + self.summary(), status=status)
        return self


def _rows(sys: ct.StateSpace, rows: slice, cols: Sequence[int] | None = None) -> ct.StateSpace:
    """Sub-system made of the selected output rows (and input columns, None: all)."""
    cols = slice(None) if cols is None else list(cols)
    return ct.ss(sys.A, np.asarray(sys.B)[:, cols], np.asarray(sys.C)[rows, :],
                 np.asarray(sys.D)[rows, :][:, cols])


def _static(gain) -> ct.StateSpace:
    """A static gain as a 0-state StateSpace."""
    D = np.atleast_2d(np.asarray(gain, dtype=float))
    nu, ny = D.shape
    return ct.ss(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), D)


def _check_count(name: str, value: int | None, nz: int) -> None:
    if value is not None and not (isinstance(value, (int, np.integer)) and 1 <= value <= nz):
        raise ValueError(f"{name} must be an integer in [1, {nz}] (number of z outputs), got {value!r}")


def _check_bound(name: str, value) -> float | None:
    if value is None:
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a non-negative number or None, got {value!r}") from None
    if np.isnan(out) or out < 0.0:
        raise ValueError(f"{name} must be a non-negative number or None, got {value!r}")
    return out


def verify(P, K, nz_inf: int | None = None, nz2: int | None = None,
           gamma1_bound: float | None = None, gamma2_bound: float | None = None,
           rtol: float = 1e-3, h2_strictly_proper: bool = False,
           robust_rtol: float = ROBUST_STABILITY_RTOL, w_inf: Sequence[int] | None = None,
           w2: Sequence[int] | None = None) -> Verification:
    """Close the loop ``P.lft(K)`` and compute its stability and achieved norms (Remark 2).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]`` with ``z = [z_inf; z_2]``
        (MATLAB ``h2hinfsyn`` layout). The sizes of u and y are taken from K.
    K : control.StateSpace, TransferFunction or array_like
        Controller, ``u = K y`` (python-control sign convention); an array is a static gain.
    nz_inf : int, optional
        H-inf channel = the first ``nz_inf`` rows of z. None: all of z.
    nz2 : int, optional
        H2 channel = the last ``nz2`` rows of z. None: all of z.
    gamma1_bound, gamma2_bound : float, optional
        LMI bounds to check against. gamma1 is computed when ``nz_inf`` or ``gamma1_bound`` is
        given, gamma2 when ``nz2`` or ``gamma2_bound`` is given; if none of the four is given,
        both are computed on all of z (diagnostics only).
    rtol : float, default 1e-3
        Relative slack allowed above a bound (the LMI solver's own accuracy).
    h2_strictly_proper : bool, default False
        Passed to :func:`h2_norm` as ``strictly_proper``.
    robust_rtol : float, default :data:`ROBUST_STABILITY_RTOL` (1e-6)
        Smallest damping ratio ``-Re(p) / |p|`` of every closed-loop pole for the loop to be
        robustly stable. A loop that is stable (:func:`is_stable`) but has a pole closer than
        that to the imaginary axis, relative to the pole's own frequency, fails verification
        ("not robustly stable").
    w_inf, w2 : sequence of int, optional
        Input columns of w driving the H-inf and the H2 channel (separate exogenous inputs
        per channel, eq. 19-21); None: all of w (the shared-w layout of eq. 22).

    Returns
    -------
    Verification
        Call :meth:`Verification.raise_if_failed` to turn a failure into an exception.

    Raises
    ------
    ValueError
        ``nz_inf`` / ``nz2`` not in ``[1, nz]``, a negative or NaN bound, ``rtol`` or
        ``robust_rtol`` negative or non-finite; non-finite matrices or a discrete-time system.
    TypeError
        ``P`` or ``K`` of an unsupported type.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0.0, 0.0], [0.0, 0.1], [0.0, 0.0]])   # inputs [w, u], outputs [z1, z2, y]
    >>> v = verify(P, -3.0, nz_inf=1, nz2=1, gamma1_bound=0.6)
    >>> v.ok, round(v.gamma1, 9), v.robustly_stable
    (True, 0.5, True)
    """
    rtol = _check_tolerance("rtol", rtol)
    robust_rtol = _check_tolerance("robust_rtol", robust_rtol)
    gamma1_bound = _check_bound("gamma1_bound", gamma1_bound)
    gamma2_bound = _check_bound("gamma2_bound", gamma2_bound)
    P = _as_statespace(P)
    K = _as_statespace(K if isinstance(K, (ct.StateSpace, ct.TransferFunction)) else _static(K))
    cl = P.lft(K)
    nz = P.noutputs - K.ninputs
    _check_count("nz_inf", nz_inf, nz)
    _check_count("nz2", nz2, nz)
    nw = P.ninputs - K.noutputs
    w_inf, w2 = _check_columns("w_inf", w_inf, nw), _check_columns("w2", w2, nw)
    nothing = nz_inf is None and nz2 is None and gamma1_bound is None and gamma2_bound is None
    want1 = nothing or nz_inf is not None or gamma1_bound is not None
    want2 = nothing or nz2 is not None or gamma2_bound is not None
    # lft also passes through K's extra outputs (if any) below z: keep only the z rows
    z1 = slice(0, nz_inf if nz_inf is not None else nz)
    z2 = slice(nz - (nz2 if nz2 is not None else nz), nz)
    gamma1 = hinf_norm(_rows(cl, z1, w_inf)) if want1 else None
    gamma2 = h2_norm(_rows(cl, z2, w2), strictly_proper=h2_strictly_proper) if want2 else None
    poles = _poles(cl)
    mags = np.abs(poles)
    stable = is_stable(cl)
    damping = _least_damping(poles)
    return Verification(
        stable=stable,
        spectral_abscissa=spectral_abscissa(cl),
        fastest_pole=float(mags.max()) if mags.size else float("nan"),
        slowest_pole=float(mags.min()) if mags.size else float("nan"),
        n_states=cl.nstates,
        gamma1=gamma1, gamma2=gamma2,
        gamma1_bound=gamma1_bound, gamma2_bound=gamma2_bound,
        rtol=rtol, closed_loop=cl,
        robustly_stable=bool(stable and damping >= robust_rtol),
        least_damping=damping, robust_rtol=robust_rtol,
    )


#: Newton steps of :func:`transmission_zeros`.
ZERO_POLISH_STEPS = 4
#: Largest relative move of a zero under polishing (a larger Newton step is refused, so a
#: zero cannot jump to a neighbour).
ZERO_POLISH_MAX_STEP = 1e-3


def transmission_zeros(sys) -> np.ndarray:
    """Finite zeros of a SISO system, each polished by Newton steps on the transfer function.

    The pencil (QZ) zeros of a poorly balanced realization can be far less accurate than the
    zeros are conditioned: on the 10-mode beam, 1e-15 relative noise on A moved the pencil
    zeros of u -> p_tip by up to 1e-5 relative, the polished ones by 1e-13. Each pencil zero
    z is refined by ``z <- z - G(z) / G'(z)``, ``G(s) = C (sI - A)^-1 B + D`` and
    ``G'(s) = -C (sI - A)^-2 B`` on the diagonally balanced realization, for up to
    :data:`ZERO_POLISH_STEPS` steps; a step is kept only if it lowers ``|G|`` and moves z by
    less than :data:`ZERO_POLISH_MAX_STEP` relative, so a zero never gets worse or swaps.

    Parameters
    ----------
    sys : control.StateSpace or TransferFunction
        SISO, continuous or discrete time.

    Returns
    -------
    numpy.ndarray
        Complex zeros, in the order of ``sys.zeros()``.

    Raises
    ------
    ValueError
        If ``sys`` is not SISO.

    Examples
    --------
    >>> import control
    >>> z = transmission_zeros(control.tf([1.0, 3.0], [1.0, 2.0, 5.0]))
    >>> [round(complex(x).real, 12) for x in z]
    [-3.0]
    """
    ss = ct.ss(sys)
    if ss.ninputs != 1 or ss.noutputs != 1:
        raise ValueError(f"sys must be SISO, got {ss.ninputs} inputs and {ss.noutputs} outputs")
    z0 = np.atleast_1d(np.asarray(ss.zeros(), dtype=complex))
    A, B, C, D = (np.asarray(getattr(ss, k), dtype=float) for k in "ABCD")
    if A.shape[0]:
        _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
        A, B, C = A * sc[None, :] / sc[:, None], B / sc[:, None], C * sc[None, :]
    return np.array([_polish_zero(A, B[:, 0], C[0], float(D[0, 0]), z) for z in z0],
                    dtype=complex)


def _polish_zero(A, b, c, d, z: complex) -> complex:
    if not np.isfinite(z) or A.shape[0] == 0:
        return z
    eye = np.eye(A.shape[0])
    x = np.linalg.solve(z * eye - A, b)
    g = complex(c @ x + d)
    for _ in range(ZERO_POLISH_STEPS):
        dg = complex(-c @ np.linalg.solve(z * eye - A, x))
        if dg == 0 or g == 0:
            break
        zn = z - g / dg
        if not abs(zn - z) <= ZERO_POLISH_MAX_STEP * max(abs(z), np.finfo(float).tiny):
            break
        xn = np.linalg.solve(zn * eye - A, b)
        gn = complex(c @ xn + d)
        if not abs(gn) < abs(g):
            break
        z, x, g = zn, xn, gn
    return z
