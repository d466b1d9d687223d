"""The LMIs of the change of variables (SGC 1997; paper eq. 31-41) as compiled cvxpy problems.

Variables X, Y, Kh, Lh, Mh, Nh (the paper's S, R, K, L, M, N of eq. 35-39) and the levels
mu = gamma1^2 (H-inf, eq. 32 squared form) and nu = gamma2^2 (H2, eq. 31). The plant data
are cvxpy Parameters (DPP): one compiled problem serves every plant of the same dimensions
(:class:`~paperlib.synthesis.engine.Synthesizer` keeps them). Wherever Kh enters one LMI
only (H-inf alone, H2 alone, the mixed problem with lyapunov_scale >= 1, where the H2
Lyapunov LMI is implied), it is eliminated by the projection lemma and recovered in closed
form. :class:`_FixedXProblem` is the conditioning stage with X fixed.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from ..errors import InfeasibleError
from .options import CAP_ROW_WEIGHT, FIXED_X_T0, OBJECTIVE_WEIGHT, SynthesisOptions
from .solver import SolveResult, _clarabel_solve
from .preprocess import _Plant, _Spec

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
    w_inf: tuple[int, ...] | None = None   # input columns of the H-inf channel (None: all)
    w2: tuple[int, ...] | None = None      # input columns of the H2 channel (None: all)

    def select(self, channel: str) -> np.ndarray | None:
        """Constant selection matrix E (nw x k) of the channel's input columns, or None (all).

        Separate exogenous inputs per channel (eq. 19-21): a channel's LMI sees
        ``B1 E``, ``D11 E``, ``D21 E`` only (parameter times constant: DPP is kept).
        """
        cols = self.w_inf if channel == "inf" else self.w2
        if cols is None:
            return None
        return np.eye(self.nw)[:, list(cols)]

    def width(self, channel: str) -> int:
        """Number of input columns of the channel."""
        cols = self.w_inf if channel == "inf" else self.w2
        return self.nw if cols is None else len(cols)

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
            self.p.update(cap_w=par(pos=True), cap_rhs=par(nonneg=True))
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
        E = self.s.select("inf")
        W = _hinf_w(self.s.width("inf"), _cols(Db, E), self.v["mu"])
        return (cp.hstack([_cols(r["Bb1"], E), Cb1.T]), cp.hstack([_cols(r["Bb2"], E), Cb2.T]),
                W)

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
            E2 = s.select("2")
            if s.h2_lmi:
                cons += self._lyapunov_lmis(r, _cols(r["Bb1"], E2), _cols(r["Bb2"], E2),
                                            -p["alpha"] * np.eye(s.width("2")))
            if s.d2_zero:
                cons.append(_cols(Db2, E2) == 0)
        if s.mu_cap:
            cons.append(p["cap_w"] * v["mu"] <= p["cap_rhs"])   # see _cap_row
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

    def solve(self, values: dict[str, Any], opts: SynthesisOptions) -> SolveResult:
        """Set the parameter values and solve with Clarabel."""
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


def _cols(M, E: np.ndarray | None):
    """``M E`` (the channel's input columns of M), or M itself when E is None."""
    return M if E is None else M @ E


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
            self.p.update(cap_w=par(pos=True), cap_rhs=par(nonneg=True))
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
            E = s.select("inf")
            W = _hinf_w(s.width("inf"), _cols(p["Db_inf"], E), v["mu"])
            Cb1 = p["C1_inf"] @ v["Y"] + p["D12_inf"] @ v["Mh"]
            out.append((cp.hstack([_cols(p["Bb1"], E), Cb1.T]),
                        cp.hstack([_cols(Bb2, E), p["Cb2_inf"].T]), W))
        if s.nz2 and s.h2_lmi:
            E2 = s.select("2")
            out.append((_cols(p["Bb1"], E2), _cols(Bb2, E2),
                        -p["alpha"] * np.eye(s.width("2"))))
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
            cons.append(p["cap_w"] * v["mu"] <= p["cap_rhs"])   # see _cap_row
        cons += [_level_cost(p, v, "cw") <= p["obj_max"], cp.trace(Y) <= p["rho"],
                 v["t"] <= p["t0"], _sym(Y - p["Xi"] - v["t"] * p["Kc"]) >> 0]
        return cons

    def solve(self, values: dict[str, Any], opts: SynthesisOptions) -> SolveResult:
        """Set the parameter values and solve with Clarabel."""
        return _clarabel_solve(self.problem, self.p, values, opts)

    def values(self, base: dict[str, np.ndarray], fixed: dict[str, np.ndarray]
               ) -> dict[str, np.ndarray]:
        """The solution with X, Nh from the optimum and Kh = G2 W^-1 G1^T - (A + B2 Nh C2)^T."""
        out = dict(base, X=fixed["X"], Nh=fixed["Nh"])
        out.update({k: np.asarray(x.value, dtype=float) for k, x in self.v.items()})
        out["Kh"] = _central_kh(self._lmi_blocks()[0], fixed["kh_offset"])
        return out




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



def _plant_values(pl: _Plant, spec: _Spec) -> dict[str, np.ndarray]:
    nz = pl.C1.shape[0]
    vals = {"A": pl.A, "B1": pl.B1, "B2": pl.B2, "C2": pl.C2, "D21": pl.D21}
    rows = {"inf": slice(0, spec.nz_inf), "2": slice(nz - spec.nz2, nz)}
    for tag, sl in rows.items():
        vals.update({f"C1_{tag}": pl.zs * pl.C1[sl], f"D11_{tag}": pl.zs * pl.D11[sl],
                     f"D12_{tag}": pl.zs * pl.D12[sl]})
    return vals


def _nh_zero(pl: _Plant, spec: _Spec, opts: SynthesisOptions) -> tuple[bool, bool]:
    """Decide how D_cl = 0 on the H2 channel is imposed: (Nh fixed to 0, equality needed).

    With ``opts.strictly_proper`` Nh (= D_K) is fixed to 0 in every case; D_2c = 0 is then
    D11_2 = 0 on the H2 columns, which the plant must satisfy.
    """
    nz = pl.C1.shape[0]
    cols = list(spec.columns("2", pl.D21.shape[1]))
    D11 = pl.D11[nz - spec.nz2:][:, cols]
    if opts.strictly_proper:
        if spec.nz2 and not spec.h2_strictly_proper and np.any(np.abs(D11) > 0):
            raise InfeasibleError("the H2 channel has a feedthrough D11 that a strictly proper "
                                  "controller (D_K = 0) cannot cancel: its H2 norm is infinite "
                                  "(use h2_strictly_proper=True for Lemma 1 without D_2c = 0)",
                                  status="h2_infinite")
        return True, False
    if not spec.nz2 or spec.h2_strictly_proper:
        return False, False
    D12, D21 = pl.D12[nz - spec.nz2:], pl.D21[:, cols]
    full_col = np.linalg.matrix_rank(D12) == D12.shape[1] if D12.size else False
    full_row = np.linalg.matrix_rank(D21) == D21.shape[0] if D21.size else False
    if full_col and full_row:
        if np.any(np.abs(D11) > 0):
            raise InfeasibleError("the H2 channel has a feedthrough D11 that no controller can "
                                  "cancel with Nh = 0: its H2 norm is infinite "
                                  "(use h2_strictly_proper=True for Lemma 1 without D_2c = 0)",
                                  status="h2_infinite")
        return True, False
    return False, True


def _values(pl: _Plant, spec: _Spec, opts: SynthesisOptions,
            weight: float = OBJECTIVE_WEIGHT) -> dict[str, Any]:
    """Parameter values of the LMI problem for one plant scaling.

    The normalised levels are mu = f1 gamma1^2 and nu = f2 gamma2^2
    (:meth:`_Plant.level_factor`), so the user's objective ``c_mu gamma1^2 + c_nu gamma2^2``
    is ``c_mu/f1 mu + c_nu/f2 nu``; the solver gets those coefficients scaled so that the
    larger is ``weight`` (:data:`~paperlib.synthesis.options.OBJECTIVE_WEIGHT`), and ``objective_unit``
    converts back (a user objective is ``objective_unit`` times the solver's). Kept in user
    units (the old form), a plant whose w was scaled by 1e-6 gave coefficients of 1e-11 and
    the solver stopped 137 times above the optimum. The H-inf cap is mu <= f1 hinf_max^2.
    """
    values = _plant_values(pl, spec)
    f1, f2 = pl.level_factor("inf"), pl.level_factor("2")
    c_mu, c_nu = spec.c_mu / f1, spec.c_nu / f2
    unit = max(c_mu, c_nu) / weight
    values.update(eps=opts.lmi_margin, c_mu=c_mu / unit, c_nu=c_nu / unit,
                  alpha=spec.alpha, radius=opts.variable_radius, objective_unit=unit)
    if spec.mu_max is not None:
        values.update(_cap_row(spec.mu_max * f1))
    return values


def _cap_row(mu_max: float) -> dict[str, float]:
    """Parameters of the H-inf cap row ``cap_w mu <= cap_rhs``, i.e. mu <= ``mu_max``.

    Clarabel's feasibility test of a row is relative to the size of the whole iterate, so the
    bare row ``mu <= mu_max`` (mu_max ~ 4e-4 in the scaled units of the beam's capped
    problem, the probe being taken without the cap) was met only to 3e-6 relative, above
    :data:`~paperlib.synthesis.options.CAP_RTOL`: hinf_max = 0.13 failed with
    ``hinf_max_exceeded``. The row is divided by mu_max and scaled by
    :data:`~paperlib.synthesis.options.CAP_ROW_WEIGHT`.
    """
    return dict(cap_w=CAP_ROW_WEIGHT / mu_max, cap_rhs=CAP_ROW_WEIGHT)


def _base_structure(pl: _Plant, spec: _Spec, opts: SynthesisOptions, nh_zero: bool,
                    d2_zero: bool) -> dict[str, Any]:
    """Fields of :class:`_Structure` shared by the probe, optimisation and conditioning."""
    n, nw, nu, _, ny = pl.dims
    # [[He, Bb], [Bb', -alpha I]] < 0 is a principal block of the H-inf LMI when alpha >= 1
    # and the H2 channel's input columns are among the H-inf channel's
    nested = set(spec.columns("2", nw)) <= set(spec.columns("inf", nw))
    h2_lmi = not (spec.mixed and spec.alpha >= 1.0 and nested)
    return dict(n=n, nw=nw, nu=nu, ny=ny, nz_inf=spec.nz_inf, nz2=spec.nz2, nh_zero=nh_zero,
                d2_zero=d2_zero, mu_cap=spec.mu_max is not None,
                radius=opts.variable_radius is not None, h2_lmi=h2_lmi,
                w_inf=spec.w_inf if spec.nz_inf else None, w2=spec.w2 if spec.nz2 else None)

