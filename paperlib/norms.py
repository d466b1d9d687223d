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
from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as sla
import slycot

from paperlib.errors import VerificationError

__all__ = [
    "STABILITY_RTOL",
    "D_ROUNDOFF_RTOL",
    "GRAMIAN_AGREEMENT_RTOL",
    "HINF_CHECK_RTOL",
    "spectral_abscissa",
    "stability_tolerance",
    "is_stable",
    "certainly_stable_eigenvalues",
    "d_roundoff_tolerance",
    "hinf_norm",
    "h2_norm",
    "Verification",
    "verify",
]

#: Relative tolerance of the stability test: a pole counts as stable when
#: ``Re(p) < -(margin + STABILITY_RTOL * max(1, ||A_bal||_2))``, ``A_bal`` the diagonally
#: balanced A. 1e-9 is ~1e7 x machine epsilon: far above the eigenvalue error of a
#: well-conditioned pole, far below the slowest genuine pole of the paper's plant (0.01 rad/s).
STABILITY_RTOL = 1e-9

#: Relative threshold under which a feedthrough D is treated as round-off in :func:`h2_norm`.
D_ROUNDOFF_RTOL = 1e-9

#: Slack of the point-evaluation sanity check of :func:`hinf_norm` (round-off of
#: evaluating ``G(jw)`` on an ill-conditioned realization, not the accuracy of AB13DD).
HINF_CHECK_RTOL = 1e-5

#: Relative disagreement between the controllability- and observability-Gramian H2 values
#: above which :func:`h2_norm` warns and falls back to SLICOT ``AB13BD``.
GRAMIAN_AGREEMENT_RTOL = 1e-6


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
    Ab, _, _ = _balanced(sys)
    if Ab.shape[0] == 0:
        return np.zeros(0, dtype=complex)
    return np.linalg.eigvals(Ab)


# ----------------------------------------------------------------------------------------
# stability
# ----------------------------------------------------------------------------------------
def spectral_abscissa(sys) -> float:
    """Largest real part of the poles (eigenvalues of A).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.

    Returns
    -------
    float
        ``max Re(eig(A))``; ``-inf`` for a system without states.
    """
    poles = _poles(_as_statespace(sys))
    return float(np.max(poles.real)) if poles.size else float("-inf")


def stability_tolerance(sys, rtol: float = STABILITY_RTOL) -> np.ndarray:
    """Per-pole round-off tolerances used by :func:`is_stable`: ``rtol * max(1, |p|)``.

    Each pole is judged on its own scale. A scale common to all poles (``||A||`` or the
    spectral radius) fails on wide spectra: a Riccati controller with a pole at -2e9 would
    make a pole at -0.7 look "unstable". The floor ``rtol`` (1e-9 rad/s) catches double
    integrators, whose computed eigenvalues are ``+-1e-7 j`` with real parts ``~1e-12``.
    Eigenvalues are computed on the balanced realization.
    """
    poles = _poles(_as_statespace(sys))
    return rtol * np.maximum(1.0, np.abs(poles))


#: Safety factor of :func:`certainly_stable_eigenvalues` over the first-order eigenvalue
#: error bound eps ||A|| kappa (round-off of a backward-stable eigensolver).
EIG_ERROR_SAFETY = 1e3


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
    Ab, _ = sla.matrix_balance(A, permute=False)
    lam, yl, xr = sla.eig(Ab, left=True, right=True)
    with np.errstate(divide="ignore"):
        dots = np.abs(np.sum(np.conj(yl) * xr, axis=0))
        kappa = np.linalg.norm(yl, axis=0) * np.linalg.norm(xr, axis=0) / dots
    kappa = np.where(np.isfinite(kappa), kappa, np.inf)
    bound = EIG_ERROR_SAFETY * np.finfo(float).eps * np.linalg.norm(Ab, 2) * kappa
    return lam, lam.real < -bound


def is_stable(sys, margin: float = 0.0, rtol: float = STABILITY_RTOL) -> bool:
    """Whether every pole satisfies ``Re(p) < -(margin + rtol * max(1, |p|))``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    margin : float, default 0.0
        Required decay rate (rad/s). With the default, the test is strict negativity up to
        round-off.
    rtol : float, default :data:`STABILITY_RTOL` (1e-9)
        Round-off allowance relative to each pole's magnitude: poles within
        ``1e-9 * max(1, |p|)`` of the imaginary axis (double integrators, undamped modes,
        eigenvalues computed as ``+-1e-14``) count as *not* stable. Pass ``rtol=0`` for the
        bare test ``Re(p) < -margin``.

    Returns
    -------
    bool
        ``True`` for a system without states.

    Examples
    --------
    >>> import control as ct
    >>> is_stable(ct.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0))  # double integrator
    False
    """
    sys = _as_statespace(sys)
    if sys.nstates == 0:
        return True
    poles = _poles(sys)
    return bool(np.all(poles.real < -(margin + rtol * np.maximum(1.0, np.abs(poles)))))


# ----------------------------------------------------------------------------------------
# H-infinity norm
# ----------------------------------------------------------------------------------------
def _sigma_max_at(sys: ct.StateSpace, omegas) -> float:
    """Largest singular value of ``G(j w)`` over the given (finite) frequencies.

    A frequency at which ``j w I - A`` is singular in floating point (a stable pole within
    round-off of the axis, e.g. -1e-12) is skipped: this is only a lower-bound check.
    """
    A, B, C = _balanced(sys)
    D = np.asarray(sys.D, dtype=float)
    n = A.shape[0]
    best = 0.0
    for w in omegas:
        if not np.isfinite(w):
            continue
        try:
            G = D + (C @ np.linalg.solve(1j * w * np.eye(n) - A, B) if n else 0.0)
        except np.linalg.LinAlgError:
            continue
        best = max(best, float(np.linalg.norm(G, 2)))
    return best


def hinf_norm(sys, rtol: float = 1e-8) -> float:
    """H-infinity norm of a continuous-time system (``inf`` if unstable).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system (a TransferFunction is converted with ``control.ss``).
    rtol : float, default 1e-8
        Relative accuracy requested from SLICOT ``AB13DD``.

    Returns
    -------
    float
        ``sup_w sigma_max(G(jw))`` if :func:`is_stable`, else ``inf``; ``sigma_max(D)`` for a
        static gain.

    Raises
    ------
    ValueError
        Non-finite matrices or a discrete-time system.

    Notes
    -----
    Remark 2 of the paper: the LMI value gamma_1 only bounds this norm; the achieved value is
    computed here. The level-set algorithm of ``AB13DD`` (with SLICOT's own equilibration)
    locates peaks of modes with damping 1e-3 to ~1e-10 relative, where a 1000-point grid is off by
    percents. As a sanity check the result is compared with ``sigma_max(G(jw))`` evaluated at
    the returned peak frequency, at 0 and at every pole's ``|Im p|`` and ``|p|``: this is a
    lower bound of the true norm up to the round-off of the point evaluation itself (about
    1e-6 relative on a realization with cond(T) ~ 1e8); if it exceeds the SLICOT value by more
    than ``10 rtol + HINF_CHECK_RTOL`` (1e-5) relative a ``RuntimeWarning`` is issued and the
    lower bound is returned (the larger, safe value for verification).
    """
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
    jobd = "D" if np.any(D != 0) else "Z"
    gpeak, fpeak = slycot.ab13dd("C", "I", "S", jobd, n, m, p, A, np.eye(n), B, C, D, tol=rtol)
    gpeak = float(gpeak)
    poles = np.linalg.eigvals(A)
    lower = _sigma_max_at(sys, [0.0, float(fpeak), *np.abs(poles.imag), *np.abs(poles)])
    if lower > gpeak * (1.0 + 10.0 * rtol + HINF_CHECK_RTOL):
        warnings.warn(f"AB13DD returned {gpeak:.10g} below the point evaluation {lower:.10g}; "
                      "returning the latter", RuntimeWarning, stacklevel=2)
        return lower
    return gpeak


# ----------------------------------------------------------------------------------------
# H2 norm
# ----------------------------------------------------------------------------------------
def d_roundoff_tolerance(sys, rtol: float = D_ROUNDOFF_RTOL) -> float:
    """Default feedthrough round-off threshold of :func:`h2_norm`.

    ``rtol * max(1, ||C_b||_2 ||B_b||_2 / max(1, ||A_b||_2))`` on the diagonally balanced
    realization: the second term is a scale-aware estimate of the size of the strictly proper
    gain, so the threshold follows the units of the system while an O(1) system gets an
    absolute 1e-9. A closed-loop D computed as ``D11 + D12 Dk D21`` with exact zero blocks
    (e.g. Nh fixed to 0) carries round-off of order 1e-16 x that scale.
    """
    Ab, Bb, Cb = _balanced(_as_statespace(sys))
    norm = lambda M: float(np.linalg.norm(M, 2)) if M.size else 0.0  # noqa: E731
    return rtol * max(1.0, norm(Cb) * norm(Bb) / max(1.0, norm(Ab)))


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
        ``max|D_ij|`` at or below this is round-off and ignored. Default
        :func:`d_roundoff_tolerance` (1e-9 relative to the system's gain scale).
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
    ValueError
        Non-finite matrices or a discrete-time system.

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
    """
    sys = _as_statespace(sys)
    D = np.asarray(sys.D, dtype=float)
    d_max = float(np.max(np.abs(D))) if D.size else 0.0
    if not strictly_proper:
        tol = d_roundoff_tolerance(sys) if d_tol is None else float(d_tol)
        if d_max > tol:
            return float("inf")
    if sys.nstates == 0 or sys.ninputs == 0 or sys.noutputs == 0:
        return 0.0
    if not is_stable(sys):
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

    @property
    def failures(self) -> tuple[str, ...]:
        """Reasons the verification failed (empty when :attr:`ok`)."""
        out = []
        if not self.stable:
            out.append(f"closed loop unstable (spectral abscissa {self.spectral_abscissa:.6g})")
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
            f"  pole magnitudes: slowest {self.slowest_pole:.6g}, fastest {self.fastest_pole:.6g} rad/s",
            line("gamma1 (H-inf)", self.gamma1, self.gamma1_bound),
            line("gamma2 (H2)", self.gamma2, self.gamma2_bound),
            *(f"  failure: {f}" for f in self.failures),
        ])

    def raise_if_failed(self) -> Verification:
        """Raise :class:`~paperlib.errors.VerificationError` unless :attr:`ok`; else return self."""
        if not self.ok:
            status = "unstable" if not self.stable else "norm exceeds bound"
            raise VerificationError("; ".join(self.failures) + "\n" + self.summary(), status=status)
        return self


def _rows(sys: ct.StateSpace, rows: slice) -> ct.StateSpace:
    """Sub-system made of the selected output rows."""
    return ct.ss(sys.A, sys.B, np.asarray(sys.C)[rows, :], np.asarray(sys.D)[rows, :])


def _static(gain) -> ct.StateSpace:
    """A static gain as a 0-state StateSpace."""
    D = np.atleast_2d(np.asarray(gain, dtype=float))
    nu, ny = D.shape
    return ct.ss(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), D)


def _check_count(name: str, value: int | None, nz: int) -> None:
    if value is not None and not (isinstance(value, (int, np.integer)) and 1 <= value <= nz):
        raise ValueError(f"{name} must be an integer in [1, {nz}] (number of z outputs), got {value!r}")


def verify(P, K, nz_inf: int | None = None, nz2: int | None = None,
           gamma1_bound: float | None = None, gamma2_bound: float | None = None,
           rtol: float = 1e-3, h2_strictly_proper: bool = False) -> Verification:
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

    Returns
    -------
    Verification
        Call :meth:`Verification.raise_if_failed` to turn a failure into an exception.
    """
    P = _as_statespace(P)
    K = _as_statespace(K if isinstance(K, (ct.StateSpace, ct.TransferFunction)) else _static(K))
    cl = P.lft(K)
    nz = P.noutputs - K.ninputs
    _check_count("nz_inf", nz_inf, nz)
    _check_count("nz2", nz2, nz)
    nothing = nz_inf is None and nz2 is None and gamma1_bound is None and gamma2_bound is None
    want1 = nothing or nz_inf is not None or gamma1_bound is not None
    want2 = nothing or nz2 is not None or gamma2_bound is not None
    # lft also passes through K's extra outputs (if any) below z: keep only the z rows
    z1 = slice(0, nz_inf if nz_inf is not None else nz)
    z2 = slice(nz - (nz2 if nz2 is not None else nz), nz)
    gamma1 = hinf_norm(_rows(cl, z1)) if want1 else None
    gamma2 = h2_norm(_rows(cl, z2), strictly_proper=h2_strictly_proper) if want2 else None
    poles = _poles(cl)
    mags = np.abs(poles)
    return Verification(
        stable=is_stable(cl),
        spectral_abscissa=spectral_abscissa(cl),
        fastest_pole=float(mags.max()) if mags.size else float("nan"),
        slowest_pole=float(mags.min()) if mags.size else float("nan"),
        n_states=cl.nstates,
        gamma1=gamma1, gamma2=gamma2,
        gamma1_bound=gamma1_bound, gamma2_bound=gamma2_bound,
        rtol=rtol, closed_loop=cl,
    )
