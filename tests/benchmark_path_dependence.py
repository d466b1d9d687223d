"""Does the scaled-Lyapunov optimum (eq. 40-41) depend on the path? (not a test).

Run from the repository root::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python tests/benchmark_path_dependence.py [--no-floor]

For the beam's mixed problem (weights (0.6, 0.4), ``condition=False``) at Lyapunov scales
0.3, 0.7 and 1, the engine is run twice, each with one solve (``resolve_passes=0``): with
the scaling probe at the design's own scale (``probe_lyapunov_scale=scale``, the default
before e1b68df) and at scale 1 (the alpha search's shared probe, and now the default below
1, where the optimisation stage is also re-solved: ``SynthesisOptions.resolve_passes``). The two runs solve the same LMI problem: the probe only picks a z factor and a state
transformation, under which the margin-free LMIs of eq. 31-41 are exactly invariant. Each
line prints the engine's primal bound, its margin-free dual ("certificate") and the gap.

Independently of the engine, each returned controller is then analysed: with the closed loop
fixed (balanced by its regularized Gramians), the smallest ``0.6 mu + 0.4 nu`` for which a
matrix ``P`` satisfies the bounded-real LMI at level ``mu`` and the H2 LMIs with ``P2 = P /
scale`` (the engine's convention, see ``paperlib.synthesis.lmis``) is solved by Clarabel,
and the returned ``P`` is checked by eigenvalues in numpy (the largest violation is printed).
When that ``P`` is feasible (violation <= 0), the value is an upper bound of the synthesis
optimum: a "certificate" of the synthesis problem above it cannot be a valid lower bound.
On these non-minimal loops (Hankel singular values down to ~1e-13 of the largest) Clarabel
reports the analysis "optimal_inaccurate", so that column is indicative only.

Since the notebooks' designs carry the reading's decay-rate floor (0.005 rad/s), so does this
script (``--no-floor`` for the measurement below it); the analysis is then of the loop shifted
by the floor, whose LMIs the synthesis solved. Measured with the floor (2026-12-18, default
OpenBLAS): at scale 0.3 the two runs return 0.03188927 (own probe) and 0.03185085 (at 1),
1.2e-3 apart, and the own probe's controller alone is certified (analysis, violation 2.4e-10)
at 0.03186850, 6.5e-4 below that run's primal and its "dual" 0.03188924; at 0.7 they are
0.02640685 and 0.02638588 (7.9e-4 apart; the own probe's dual again lies above the other
run's primal); at 1 identical. The same solve stopped at gap 2e-8 and at the default stops
at the same point (79 iterations): with the floor the optimum no longer creeps, but where it
stops still depends on the coordinates the probe picks by up to 1.2e-3.

Measured without the floor (2026-12-17, 2 cores, default OpenBLAS): at scale 0.3 the two runs return bounds
0.030778 and 0.030268 (1.7 % apart), each with a primal-dual gap near 1e-6, so at least one
of the two duals is not a valid lower bound of the common LMI problem; at 0.7 they are 0.1 %
apart and at 1 identical (the probe is then the problem itself).

The last columns explain how: for the solver's own data (``min c'x``, ``b - A x`` in the
cone), the dual point z leaves the residual ``r = A'z + c`` (Clarabel's dual residual is
relative to the iterate's size), and ``-b'z`` bounds ``c'x`` only up to ``r'x``. At the
returned point ``r'x`` is tiny (|r'x| / objective <= 4e-6), but the point itself is large
(max |x| 4e4 .. 1.3e6, trace(X) up to 3e5 in the scaled coordinates): the infimum is
approached with growing Lyapunov variables, and along that direction ``r'x`` is not
small. A dual bound is only valid with a bound on ||x|| (then ``-b'z - ||r|| R``).

The last two columns try to turn the dual point into a valid certificate: the least-norm
correction d that makes A'(z + d) + c = 0 exact. It fails on the beam: z's smallest
eigenvalue in its PSD blocks is about 1e-12 (the point sits on the boundary of the dual
cone), the correction is of the size of r (1e-6 .. 2e-5), and z + d leaves the cone by
2e-7 .. 3e-6 in all six runs (and by 3e-7 .. 9e-7 on the beam's H-inf-alone and H2-alone
problems, measured the same way). That is what the
theory predicts when the primal infimum is not attained: the dual then has no interior
point that a small correction could stay inside of.

The second table needs no second path: scale 0.7, own probe, the same solve stopped earlier
(``gap_tol`` 2e-8 instead of the default 1e-8). Measured: 80 iterations, primal 0.0262804,
dual 0.0262804; the default run creeps on for 89 more iterations to a primal of 0.0260367,
0.9 % below the earlier stop's dual: that dual was not a lower bound.
"""
from __future__ import annotations

import os
import sys
import warnings

import cvxpy as cp
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from paperlib.plant import Reading, generalized_plant  # noqa: E402
from paperlib.synthesis import Synthesizer, h2hinfsyn_lmi  # noqa: E402

WEIGHTS = (0.6, 0.4)
SCALES = (0.3, 0.7, 1.0)
GRAMIAN_FLOOR = 1e-9   # relative regularization of the closed loop's Gramians (non-minimal)


def balanced(A: np.ndarray, B: np.ndarray, C: np.ndarray):
    """(A, B, C) in the coordinates balancing the regularized Gramians."""
    n = A.shape[0]
    Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    Wc = (Wc + Wc.T) / 2 + GRAMIAN_FLOOR * np.trace(Wc) / n * np.eye(n)
    Wo = (Wo + Wo.T) / 2 + GRAMIAN_FLOOR * np.trace(Wo) / n * np.eye(n)
    L = np.linalg.cholesky(Wc)
    U, s, _ = np.linalg.svd(L.T @ Wo @ L)
    T = L @ U @ np.diag(s ** -0.25)
    Ti = np.linalg.inv(T)
    return Ti @ A @ T, Ti @ B, C @ T


def analysis(cl, nz_inf: int, nz2: int, scale: float, shift: float = 0.0
             ) -> tuple[float, float, str]:
    """Smallest certified index of the fixed closed loop: (value, worst violation, status).

    ``shift``: the decay-rate floor; the loop is analysed as A + shift I, the loop whose
    LMIs the synthesis solved (so the value bounds the synthesis optimum from above).
    """
    A = np.asarray(cl.A, dtype=float) + shift * np.eye(cl.A.shape[0])
    A, B, C = balanced(A, *(np.asarray(m, dtype=float) for m in (cl.B, cl.C)))
    D = np.asarray(cl.D, dtype=float)
    n, nw = B.shape
    Ci, Di, C2 = C[:nz_inf], D[:nz_inf], C[nz_inf:nz_inf + nz2]
    P = cp.Variable((n, n), symmetric=True)
    mu = cp.Variable()
    Q = cp.Variable((nz2, nz2), symmetric=True)

    def blocks(Pv, muv, Qv, lib):
        He = A.T @ Pv + Pv @ A
        m1 = lib([[He, Pv @ B, Ci.T], [B.T @ Pv, -np.eye(nw), Di.T], [Ci, Di, -muv * np.eye(nz_inf)]])
        m2 = lib([[He, Pv @ B], [B.T @ Pv, -scale * np.eye(nw)]])
        m3 = lib([[Pv, C2.T], [C2, Qv]])
        return m1, m2, m3

    m1, m2, m3 = blocks(P, mu, Q, cp.bmat)
    e = 1e-9
    cons = [(m1 + m1.T) / 2 << -e * np.eye(m1.shape[0]), (m2 + m2.T) / 2 << -e * np.eye(m2.shape[0]),
            (m3 + m3.T) / 2 >> e * np.eye(m3.shape[0])]
    prob = cp.Problem(cp.Minimize(WEIGHTS[0] * mu + WEIGHTS[1] * scale * cp.trace(Q)), cons)
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10,
               max_iter=500)
    Pv, Qv = (P.value + P.value.T) / 2, (Q.value + Q.value.T) / 2
    k1, k2, k3 = blocks(Pv, float(mu.value), Qv, np.block)
    worst = max(np.linalg.eigvalsh((k1 + k1.T) / 2).max(), np.linalg.eigvalsh((k2 + k2.T) / 2).max(),
                -np.linalg.eigvalsh((k3 + k3.T) / 2).min())
    value = WEIGHTS[0] * float(mu.value) + WEIGHTS[1] * scale * float(np.trace(Qv))
    return value, float(worst), prob.status


def _smallest_eig(v: np.ndarray, k: int) -> float:
    """Smallest eigenvalue of the symmetric k x k matrix stored as Clarabel's scaled svec
    (upper triangle by columns, off-diagonal entries times sqrt(2))."""
    M = np.zeros((k, k))
    iu = [(i, j) for j in range(k) for i in range(j + 1)]
    for (i, j), val in zip(iu, v):
        M[i, j] = M[j, i] = val if i == j else val / np.sqrt(2)
    return float(np.linalg.eigvalsh(M)[0])


class RawCapture:
    """The solver data and raw result of every cvxpy solve (instrumentation of this script)."""

    def __init__(self) -> None:
        self.last: tuple | None = None
        from cvxpy.reductions.solvers import solving_chain
        original = solving_chain.SolvingChain.solve_via_data

        def capture(chain, problem, data, warm_start, verbose, solver_opts):
            raw = original(chain, problem, data, warm_start, verbose, solver_opts)
            self.last = (data, raw)
            return raw
        solving_chain.SolvingChain.solve_via_data = capture

    def repair(self) -> tuple[float, float]:
        """(smallest eigenvalue of the dual point's PSD blocks before, after a repair).

        The repair is the least-norm correction d with A'(z + d) + c = 0 (equality rows
        free); if z + d stayed in the dual cone, -b'(z + d) would be a valid lower bound.
        """
        data, raw = self.last
        A, c, z = sp.csc_matrix(data["A"]), data["c"], np.asarray(raw.z)
        dims = data["dims"]
        w = np.ones(A.shape[0])
        w[:dims.zero] = 1e-6          # put the correction on the free (equality) rows
        y = spla.lsqr((sp.diags(1 / w) @ A).T.tocsr(), -(A.T @ z + c), atol=1e-15,
                      btol=1e-15, iter_lim=20000)[0]
        zr = z + y / w
        off = dims.zero + dims.nonneg + sum(dims.soc)
        before, after = np.inf, np.inf
        for k in dims.psd:
            m = k * (k + 1) // 2
            before = min(before, _smallest_eig(z[off:off + m], k))
            after = min(after, _smallest_eig(zr[off:off + m], k))
            off += m
        return float(before), float(after)

    def residual(self) -> tuple[float, float, float]:
        """(|r'x| / |c'x|, max |r|, max |x|) of the last solve, r = A'z + c."""
        data, raw = self.last
        x, z = np.asarray(raw.x), np.asarray(raw.z)
        r = data["A"].T @ z + data["c"]
        return abs(float(r @ x)) / abs(float(data["c"] @ x)), float(np.abs(r).max()), \
            float(np.abs(x).max())


def main(argv: list[str]) -> None:
    warnings.simplefilter("ignore")
    capture = RawCapture()
    gp = generalized_plant(Reading())
    # the notebooks' designs carry the reading's decay-rate floor; --no-floor drops it
    floor = 0.0 if "--no-floor" in argv else gp.decay_rate
    print(f"decay-rate floor {floor:g} rad/s")
    nz_inf = gp.P.noutputs - gp.nmeas - gp.nz2
    print(f"beam, weights {WEIGHTS}, condition=False; index = 0.6 gamma1^2 + 0.4 gamma2^2")
    print(f"{'scale':>5s} {'probe':>6s} {'primal bound':>13s} {'dual':>13s} {'gap':>9s} "
          f"{'z scale':>8s} {'analysis of K':>13s} {'violation':>9s} {'status':>18s} "
          f"{'|rx|/obj':>8s} {'max|r|':>8s} {'max|x|':>8s} {'eig z':>9s} {'repaired':>9s}")
    for scale in SCALES:
        for probe in (scale, 1.0):
            d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=WEIGHTS,
                              lyapunov_scale=scale, probe_lyapunov_scale=probe,
                              resolve_passes=0, h2_strictly_proper=gp.h2_strictly_proper,
                              condition=False, decay_rate=floor,
                              synthesizer=Synthesizer(store=None))
            c = d.info.certificate
            rel, r_max, x_max = capture.residual()   # the optimisation stage's solve
            eig_z, eig_repaired = capture.repair()
            value, worst, status = analysis(d.closed_loop, nz_inf, gp.nz2, scale, floor)
            print(f"{scale:5g} {'own' if probe == scale else 'at 1':>6s} {c.primal:13.8f} "
                  f"{c.dual:13.8f} {c.gap:9.1e} {d.info.scaling.z_scale:8.4g} {value:13.8f} "
                  f"{worst:9.1e} {status:>18s} {rel:8.1e} {r_max:8.1e} {x_max:8.1e} "
                  f"{eig_z:9.1e} {eig_repaired:9.1e}")
    print("\nscale 0.7, own probe, the same solve stopped at two gap tolerances:")
    print(f"{'gap_tol':>8s} {'iterations':>10s} {'primal bound':>13s} {'dual':>13s}")
    for gap_tol in (2e-8, None):
        d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=WEIGHTS, lyapunov_scale=0.7,
                          probe_lyapunov_scale=0.7, resolve_passes=0,
                          h2_strictly_proper=gp.h2_strictly_proper, condition=False,
                          gap_tol=gap_tol, decay_rate=floor, synthesizer=Synthesizer(store=None))
        c = d.info.certificate
        print(f"{'default' if gap_tol is None else f'{gap_tol:g}':>8s} {d.iterations:10d} "
              f"{c.primal:13.8f} {c.dual:13.8f}")


if __name__ == "__main__":
    main(sys.argv[1:])
