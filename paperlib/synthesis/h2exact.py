"""Exact H2 optimum of a regular problem and its optimal controller, by Riccati equations.

For a plant with D12 of full column rank, D21 of full row rank and D22 = 0, and a controller
whose feedthrough D_K is fixed, the smallest H2 norm of the strictly proper part of the
closed loop is that of the standard H2 problem of the plant with ``u = D_K y + u'``
absorbed (A + B2 D_K C2, B1 + B2 D_K D21, C1 + D12 D_K C2; its feedthrough D11 + D12 D_K D21
is not part of the strictly proper loop), solved by the two H2 Riccati equations (Zhou,
Doyle & Glover 1996, Theorem 14.7; SLICOT SB10HD). That optimum ``J(D_K)`` is attained, by a
unique controller.

- Lemma 1 with D_2c = 0 (``h2_strictly_proper=False``, D11 = 0 on the H2 rows): full-rank
  D12 and D21 force D_K = 0, so the optimum is ``J(0)``.
- Lemma 1 without D_2c = 0 (``h2_strictly_proper=True``, the beam: W_s(inf) n reaches z_s
  directly): D_K is free. In the Youla form of the observer-based parametrization the
  closed loop is affine in Q and D_K = Q(inf), so ``J`` is convex in D_K and the optimum
  is its minimum. For a scalar D_K (one input, one output) it is found by Brent's method and
  bracketed by convexity: with ``J(D +- h) >= J(D)`` the minimum lies in [D - h, D + h]
  and is at least ``J(D) - max(J(D +- h) - J(D))`` (rigorous up to the round-off of the
  evaluations of J, about 1e-8 relative on the beam). Larger D_K: no exact answer is
  claimed.

The full-order LMIs of the engine (Lemma 1) have the same infimum, so this is a certificate
of the H2 design independent of where the interior-point solver stopped, and the optimal
controller a function of the data alone. Measured on the beam (decay-rate floor 5e-3 rad/s,
D_K free): gamma2* = 0.1341053, the solver's own optimum 1.8e-5 above it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.optimize as sopt
import slycot

from .lmis import _plant_values
from .options import H2_DK_STEPS, RICCATI_RTOL, RICCATI_STABLE_RTOL, SynthesisOptions
from .preprocess import _Plant, _Spec
from .riccati import _full_column_rank, _RiccatiController

__all__: list[str] = []


@dataclass(frozen=True)
class _H2Parts:
    """The H2 channel of the engine's normalised plant (H2 columns of w)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D12: np.ndarray
    C2: np.ndarray
    D21: np.ndarray


@dataclass(frozen=True)
class _H2Exact:
    """Bracket of the H2 optimum (gamma2^2, user units) and the controller attaining the upper
    end (normalised units, see :class:`~paperlib.synthesis.riccati._RiccatiController`)."""

    lower: float
    upper: float
    method: str
    controller: _RiccatiController


def _parts(pl: _Plant, spec: _Spec) -> _H2Parts | None:
    """The H2 channel's data if D12 has full column rank and D21 full row rank, else None."""
    v = _plant_values(pl, spec)
    cols = list(spec.columns("2", v["B1"].shape[1]))
    parts = _H2Parts(v["A"], v["B1"][:, cols], v["B2"], v["C1_2"], v["D12_2"], v["C2"],
                     v["D21"][:, cols])
    if not (_full_column_rank(parts.D12) and _full_column_rank(parts.D21.T)):
        return None
    return parts


def _value(p: _H2Parts, dk: np.ndarray) -> tuple[float, _RiccatiController] | None:
    """J(dk): the smallest squared H2 norm of the strictly proper loop with D_K = dk, and the
    controller reaching it (SB10HD on the absorbed plant, the norm from the closed loop's
    controllability Gramian); None if SB10HD refuses the data."""
    A = p.A + p.B2 @ dk @ p.C2
    B1 = p.B1 + p.B2 @ dk @ p.D21
    C1 = p.C1 + p.D12 @ dk @ p.C2
    nz, nw, nu, ny, n = p.D12.shape[0], p.B1.shape[1], p.B2.shape[1], p.C2.shape[0], A.shape[0]
    D = np.block([[np.zeros((nz, nw)), p.D12], [p.D21, np.zeros((ny, nu))]])
    try:
        Ak, Bk, Ck, Dk, _ = slycot.sb10hd(n, nw + nu, nz + ny, nu, ny, A, np.hstack([B1, p.B2]),
                                          np.vstack([C1, p.C2]), D)
    except (slycot.exceptions.SlycotError, ValueError, ArithmeticError):
        return None
    Acl = np.block([[A + p.B2 @ Dk @ p.C2, p.B2 @ Ck], [Bk @ p.C2, Ak]])
    Bcl = np.vstack([B1 + p.B2 @ Dk @ p.D21, Bk @ p.D21])
    Ccl = np.hstack([C1 + p.D12 @ Dk @ p.C2, p.D12 @ Ck])
    poles = np.linalg.eigvals(Acl)     # the relative stability test of the Riccati solutions
    if poles.real.max() >= -RICCATI_STABLE_RTOL * np.abs(poles).max():
        return None
    W = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
    value = float(np.trace(Ccl @ W @ Ccl.T))
    if not np.isfinite(value) or value < 0:
        return None
    return value, _RiccatiController(Ak, Bk, Ck, Dk + dk, None)


def _h2_exact(pl: _Plant, spec: _Spec, opts: SynthesisOptions, dk_start: np.ndarray | None
              ) -> _H2Exact | None:
    """The exact H2 optimum of H2 alone on the normalised plant ``pl``, or None.

    ``dk_start`` is the LMI optimum's D_K (normalised units, the change of variables' Nh) from
    which the scalar search starts. None where the module's conditions fail: an H-inf
    channel, a variable radius, D12 or D21 rank deficient, D_K free and not scalar, SB10HD
    failing, or a minimum that the convexity test does not confirm.
    """
    if spec.nz_inf or not spec.nz2 or opts.variable_radius is not None:
        return None
    p = _parts(pl, spec)
    if p is None:
        return None
    f = pl.level_factor("2")              # normalised level nu = f gamma2^2
    nu, ny = p.B2.shape[1], p.C2.shape[0]
    if opts.strictly_proper or not spec.h2_strictly_proper:
        got = _value(p, np.zeros((nu, ny)))
        if got is None:
            return None
        return _H2Exact(got[0] * (1 - RICCATI_RTOL) / f, got[0] / f,
                        "H2 Riccati solution with D_K = 0 (regular problem)", got[1])
    if nu * ny != 1:
        return None
    return _scalar_dk(p, f, 0.0 if dk_start is None else float(np.ravel(dk_start)[0]))


def _scalar_dk(p: _H2Parts, f: float, start: float) -> _H2Exact | None:
    """:func:`_h2_exact` for a free scalar D_K: Brent's method from ``start``, then the
    convexity bracket of the module docstring at the first step of ``H2_DK_STEPS`` (relative
    to the minimiser) at which both neighbours lie above the minimum.

    ``J`` is flat near its minimum and computed with round-off: on the beam it changes by
    2e-9 (relative) over 2.5e-5 of D_K, about its evaluation noise (1e-8 relative), so Brent
    stops anywhere in that band and the smallest step may see a neighbour below the point
    (under the second numerical environment, for one perturbed beam). A larger step then
    gives a wider but valid bracket; the value at the point, the design's bound, is within the
    noise of the optimum either way.
    """
    def J(x: float) -> float:
        got = _value(p, np.array([[x]]))
        return np.inf if got is None else got[0]

    width = max(abs(start), 1.0) * 0.1
    res = sopt.minimize_scalar(J, bracket=(start - width, start + width), method="brent",
                               options={"xtol": 1e-10})
    x = float(res.x)
    best = _value(p, np.array([[x]]))
    if best is None:
        return None
    for step in H2_DK_STEPS:
        h = step * max(abs(x), 1.0)
        sides = (J(x - h), J(x + h))
        if all(np.isfinite(s) and s >= best[0] for s in sides):
            lower = best[0] - max(s - best[0] for s in sides) - RICCATI_RTOL * best[0]
            return _H2Exact(lower / f, best[0] / f,
                            "H2 Riccati solution, scalar D_K minimised (convex; bracket by "
                            "convexity)", best[1])
    return None
