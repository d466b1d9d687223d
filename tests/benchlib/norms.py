"""Closed-loop norms for the benchmark library, independent of paperlib.

* :func:`closed_loop` -- the lower LFT of a plant and a controller (D22 = 0), written out;
* :func:`hinf_norm`   -- Bruinsma-Steinbuch (1990) iteration on the Hamiltonian, started
  from a dense frequency grid; returns the upper side of the final bracket;
* :func:`h2_norm`     -- controllability Gramian (Lyapunov equation), cross-checked with the
  observability Gramian.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla


STABILITY_RTOL = 100 * np.finfo(float).eps


def closed_loop(plant, Ak, Bk, Ck, Dk):
    """(Acl, Bcl, Ccl, Dcl) of w -> z for u = K y, K = (Ak, Bk, Ck, Dk), plant D22 = 0."""
    A, B1, B2, C1, C2 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2
    D11, D12, D21 = plant.D11, plant.D12, plant.D21
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (Ak, Bk, Ck, Dk))
    nk = Ak.shape[0] if Ak.size else 0
    if nk == 0:
        Ak = np.zeros((0, 0)); Bk = np.zeros((0, plant.ny)); Ck = np.zeros((plant.nu, 0))
    Dk = Dk.reshape(plant.nu, plant.ny)
    Acl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    Bcl = np.vstack([B1 + B2 @ Dk @ D21, Bk @ D21])
    Ccl = np.hstack([C1 + D12 @ Dk @ C2, D12 @ Ck])
    Dcl = D11 + D12 @ Dk @ D21
    return Acl, Bcl, Ccl, Dcl


def _balanced(A, B, C):
    """Diagonal similarity balancing of A (no permutation), applied to B and C."""
    if A.size == 0:
        return A, B, C
    _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
    return A * (1 / sc)[:, None] * sc[None, :], B / sc[:, None], C * sc[None, :]


def spectral_abscissa(A) -> float:
    return float(np.max(np.linalg.eigvals(A).real)) if np.size(A) else -np.inf


def _sigma(A, B, C, D, w) -> float:
    n = A.shape[0]
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
    return float(np.linalg.norm(G, 2))


def _grid(A) -> np.ndarray:
    ev = np.linalg.eigvals(A)
    mags = np.abs(ev[np.abs(ev) > 0])
    lo = mags.min() if mags.size else 1.0
    hi = mags.max() if mags.size else 1.0
    g = np.logspace(np.log10(lo) - 3, np.log10(hi) + 3, 400)
    return np.unique(np.concatenate([[0.0], g, np.abs(ev.imag), mags]))


def _hamiltonian_candidates(A, B, C, D, gamma) -> np.ndarray:
    """Frequencies w >= 0 that may satisfy sigma_max(G(jw)) = gamma.

    The eigenvalues of the Hamiltonian H(gamma) near the imaginary axis, with a loose
    tolerance: a crossing pair near a peak is split off the axis by rounding (a double
    eigenvalue moves by ~sqrt(eps ||H||)), so a tight tolerance can miss a true peak.
    Every candidate is then evaluated on the frequency response by the caller, so false
    candidates cost time only.
    """
    m = B.shape[1]
    R = gamma ** 2 * np.eye(m) - D.T @ D
    Ri = np.linalg.inv(R)
    Ah = A + B @ Ri @ D.T @ C
    H = np.block([[Ah, B @ Ri @ B.T],
                  [-C.T @ (np.eye(C.shape[0]) + D @ Ri @ D.T) @ C, -Ah.T]])
    ev = np.linalg.eigvals(H)
    tol = 1e-3 * np.abs(ev) + np.sqrt(np.finfo(float).eps * np.linalg.norm(H, 1))
    im = ev[np.abs(ev.real) <= tol]
    return np.sort(np.unique(np.abs(im.imag)))


def _local_max(A, B, C, D, w: float, lo: float, hi: float) -> tuple[float, float]:
    from scipy.optimize import minimize_scalar
    if hi <= lo:
        return _sigma(A, B, C, D, w), w
    r = minimize_scalar(lambda x: -_sigma(A, B, C, D, x), bounds=(lo, hi), method="bounded",
                        options={"xatol": 1e-10 * max(1.0, w)})
    s0 = _sigma(A, B, C, D, w)
    return (float(-r.fun), float(r.x)) if -r.fun > s0 else (s0, w)


def hinf_norm(A, B, C, D, rtol: float = 1e-7, max_iter: int = 60) -> dict:
    """H-inf norm of a stable (A, B, C, D): dict(value, lower, omega, iterations, method).

    ``lower`` is the largest sigma_max(G(jw)) evaluated (a frequency grid with local
    maximisation around its peaks, then Bruinsma-Steinbuch steps at the Hamiltonian's
    candidate crossings, their midpoints and local maxima near them); ``value`` =
    lower (1 + 2 rtol) once H(value) has no candidate crossing that raises ``lower``.
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    if A.shape[0] == 0:
        v = float(np.linalg.norm(D, 2))
        return dict(value=v, lower=v, omega=0.0, iterations=0, method="static")
    grid = _grid(A)
    vals = np.array([_sigma(A, B, C, D, w) for w in grid])
    lower, omega = 0.0, 0.0
    # local maximisation around the 5 largest local maxima of the grid
    peaks = [i for i in range(len(grid)) if (i == 0 or vals[i] >= vals[i - 1])
             and (i == len(grid) - 1 or vals[i] >= vals[i + 1])]
    for i in sorted(peaks, key=lambda i: -vals[i])[:5]:
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        s, w = _local_max(A, B, C, D, grid[i], lo, hi)
        if s > lower:
            lower, omega = s, w
    dn = float(np.linalg.norm(D, 2))
    if dn > lower:
        lower, omega = dn, np.inf
    if lower == 0.0:
        return dict(value=0.0, lower=0.0, omega=0.0, iterations=0, method="zero")
    for it in range(1, max_iter + 1):
        gamma = lower * (1 + 2 * rtol)
        ws = _hamiltonian_candidates(A, B, C, D, gamma)
        best, wbest = lower, omega
        cands = list(ws) + (list(0.5 * (ws[:-1] + ws[1:])) if ws.size > 1 else [])
        for w in cands:
            s = _sigma(A, B, C, D, w)
            if s > best:
                best, wbest = s, float(w)
        for w in ws:
            s, x = _local_max(A, B, C, D, w, w * (1 - 1e-2), w * (1 + 1e-2) + 1e-12)
            if s > best:
                best, wbest = s, x
        if best <= lower * (1 + rtol):
            if best > lower:
                lower, omega = best, wbest
            return dict(value=lower * (1 + 2 * rtol), lower=lower, omega=omega,
                        iterations=it, method="hamiltonian")
        lower, omega = best, wbest
    return dict(value=lower * (1 + 2 * rtol), lower=lower, omega=omega, iterations=max_iter,
                method="max_iter")


def h2_norm(A, B, C, D, d_rtol: float = 1e-9) -> dict:
    """H2 norm of a stable (A, B, C, D); infinite if D is not zero (relative to the data)."""
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    scale = max(1.0, np.linalg.norm(C, 2) * np.linalg.norm(B, 2))
    dn = float(np.linalg.norm(D, 2)) if D.size else 0.0
    if dn > d_rtol * scale:
        return dict(value=np.inf, value_obs=np.inf, d_norm=dn)
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Q = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    v1 = float(np.sqrt(max(np.trace(C @ P @ C.T), 0.0)))
    v2 = float(np.sqrt(max(np.trace(B.T @ Q @ B), 0.0)))
    return dict(value=max(v1, v2), value_ctrb=v1, value_obs=v2, d_norm=dn)


def verify(plant, Ak, Bk, Ck, Dk, kind: str) -> dict:
    """Closed loop of the original plant with K: stability and the achieved norm."""
    Acl, Bcl, Ccl, Dcl = closed_loop(plant, Ak, Bk, Ck, Dk)
    sa = spectral_abscissa(Acl)
    # stable: every eigenvalue left of -STABILITY_RTOL ||Acl|| (about 100 eps ||Acl||, the
    # size of a rounding error in the eigenvalues; NN16 gave a SLICOT closed loop with
    # abscissa -2.2e-10 at ||Acl|| = 1.3e7, i.e. marginal)
    thr = STABILITY_RTOL * max(1.0, float(np.linalg.norm(Acl, 2))) if Acl.size else 0.0
    out = dict(stable=bool(sa < -thr), spectral_abscissa=sa, stability_threshold=-thr,
               controller_order=int(np.shape(Ak)[0]))
    if not out["stable"]:
        out["achieved"] = None
        return out
    if kind == "hinf":
        # two realizations (as given, and diagonally balanced): near-optimal controllers make
        # the closed loop ill-conditioned and the frequency response noisy at ~1e-4; the
        # larger value is kept and the spread recorded
        r = hinf_norm(Acl, Bcl, Ccl, Dcl)
        rb = hinf_norm(*_balanced(Acl, Bcl, Ccl), Dcl)
        top = r if r["value"] >= rb["value"] else rb
        out.update(achieved=top["value"], achieved_lower=top["lower"],
                   peak_frequency=top["omega"], norm_method=top["method"],
                   realization_spread=abs(r["value"] - rb["value"]) / top["value"])
    else:
        r = h2_norm(Acl, Bcl, Ccl, Dcl)
        out.update(achieved=r["value"], achieved_obs=r.get("value_obs"),
                   achieved_ctrb=r.get("value_ctrb"), d_norm=r["d_norm"])
    if not np.isfinite(out["achieved"]):
        out["achieved"] = None
    return out
