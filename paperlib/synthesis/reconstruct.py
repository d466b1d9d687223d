"""Controller reconstruction from the LMI variables (SGC 1997; paper eq. 39) and mapping back.
"""
from __future__ import annotations

import numpy as np

from ..errors import SolverError
from .preprocess import _Plant, _Spec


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



def _exact_d2_zero(pl: _Plant, spec: _Spec, sol: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``sol`` with Nh moved to the nearest point of D11_2 + D12_2 Nh D21 = 0 (least squares).

    The equality is solved by the LMI stage only to the solver's tolerance; the residue
    (about 1e-9) is a genuine feedthrough of the H2 channel, whose H2 norm is then infinite
    (verification rejected designs on COMPleib's AC7, AC9 and TMD for it). The correction
    ``dN = -pinv(D12_2) R pinv(D21)`` is of the residue's size, so the LMI's certificate is
    unaffected beyond the verification tolerance. Only the H2 channel's input columns
    (``spec.w2``) enter.
    """
    nz, nz2 = pl.C1.shape[0], spec.nz2
    cols = list(spec.columns("2", pl.D21.shape[1]))
    D11, D12, D21 = pl.D11[nz - nz2:][:, cols], pl.D12[nz - nz2:], pl.D21[:, cols]
    Nh = sol["Nh"]
    R = D11 + D12 @ Nh @ D21
    return dict(sol, Nh=Nh - np.linalg.pinv(D12) @ R @ np.linalg.pinv(D21))
