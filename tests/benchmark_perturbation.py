"""How much a 1e-10 relative perturbation of the plant data moves the beam designs (not a test).

Run: ``.venv/bin/python tests/benchmark_perturbation.py [seeds [decay_rate]]`` (default 10
seeds; ``decay_rate`` in rad/s, default the default reading's floor ``Reading().decay_rate``,
is the engine's decay-rate floor of every design, see ``benchmark_drift.py``).

Every nonzero entry of A, B, C, D of the generalized plant is multiplied by
``1 + 1e-10 * N(0, 1)`` (seeded). For each design of notebooks 03-06 (H-inf alone, H2 alone,
mixed (0.6, 0.4), scaled Lyapunov at alpha = 0.8 with the sweep's shared probe), the script
prints the largest relative change over the seeds of: the LMI optimum (certificate primal),
the controller's bounds, the achieved norms, the closed-loop poles (each pole matched to the
nearest unperturbed one, relative to its magnitude) and, for the scaled design (notebook
06's controller), the step metrics of the nominal beam. Issue #10's goal: < 1e-6 for bounds
and norms, < 1e-4 for poles, < 1e-3 for step metrics.

Measured on 2 cores, default OpenBLAS. Before (3 seeds, no floor, conditioning stage at 1e-6 /
gap 1e-2), 2026-12-17 (10 seeds, floor 5e-3 rad/s, conditioning at 1e-9 / 1e-8),
2026-12-18 (10 seeds; the H-inf design's conditioning stage measured from the exact optimum
of :mod:`paperlib.synthesis.riccati`; the other designs are unchanged), 2026-12-24
(another machine: the probe solved at the main solve's LMI margins, the Riccati search
confirming each failed level; da7f7a0 for H-inf, 8d864dc for the others) and the same day
later (the single-objective designs return the Riccati controllers: the central H-inf one
at the relaxed exact level, the optimal H2 one at the exact H2 optimum of
:mod:`paperlib.synthesis.h2exact`; mixed and scaled unchanged), and for the scaled design
(lyapunov_scale 0.8 < 1) on cc11249: its optimisation stage re-solved in the coordinates
balancing its own optimum, conditioned in the probe's, and the same for the mixed design
(scale 1) once conditioned designs were re-solved too (the row's last entries; cluster means
by connected clusters, :func:`clusters`: with clusters taken around each pole, a split triple
pole at -0.01 whose pair lies 2e-4 apart was cut in two and read 3.9e-3 there):

=======  ================================================  ================================================  ================================================  =====================================================  =======================
design   optimum                                           bounds                                            achieved                                          poles (nearest; last: single / cluster means)          step overshoot
=======  ================================================  ================================================  ================================================  =====================================================  =======================
hinf     4.3e-4 -> 3.7e-4 -> 3.7e-4 -> 2.6e-4 -> 2.6e-4    2.9e-4 -> 1.9e-4 -> 7.1e-8 -> 1.2e-8 -> 2.1e-10   3.8e-4 -> 2.2e-4 -> 3.7e-5 -> 1.7e-5 -> 3.7e-10   0.18 -> 0.37 -> 0.84 -> 0.46 -> 2.3e-6 / 2.7e-7
h2       2.0e-4 -> 9.9e-6 -> 8.7e-6 -> 8.7e-6              1.2e-4 -> 5.0e-6 -> 4.4e-6 -> 7.8e-9              6.9e-5 -> 6.3e-6 -> 5.2e-6 -> 2.1e-7              0.091 -> 0.042 -> 0.021 -> 3.4e-10 / 9.9e-10
mixed    9.1e-5 -> 3.9e-5 -> 2.0e-5 -> 6.8e-6              7.0e-4 -> 2.2e-5 -> 1.4e-5 -> 1.2e-5              1.0e-3 -> 2.9e-5 -> 2.6e-5 -> 2.7e-5              0.068 -> 0.022 -> 0.015 (0.015 / 5.4e-4) -> 0.014 / 5.8e-4
scaled   7.7e-5 -> 3.0e-5 -> 1.6e-5 -> 9.6e-6              2.5e-3 -> 1.9e-5 -> 1.0e-5 -> 9.1e-6              5.0e-3 -> 7.2e-5 -> 3.7e-5 -> 9.2e-5              0.37 -> 0.11 -> 0.054 (0.054 / 1.1e-5) -> 0.050 / 7.8e-6  0.19 -> 9.9e-3 -> 7.3e-3 -> 7.5e-3
=======  ================================================  ================================================  ================================================  =====================================================  =======================

The goal is met by the two single-objective designs (the "optimum" column there is the LMI
solver's own stopping point, which no longer enters their bounds or controllers; a k-fold
closed-loop pole, W_s's at -0.01 three times and W_T's at -600 twice, splits by a root of the
perturbation whatever the controller, hence the cluster means: :func:`cluster_change`), not by
the mixed and scaled ones, which have no exact method. The H-inf bound is a property of the problem (before the confirmation
step, seed 9 gave a bracket 1.2e-3 too high: a spurious Riccati failure); the optimum column
is still the solver's own stopping point (the certificate's primal), 0.27 % above the exact
optimum on the beam. The H-inf controller was bimodal on 8d864dc: the conditioning stage's
first trace bound (twice the optimum's trace) is borderline, its margin t came out between
-6e-4 and +2e-4, and where it was positive (4 of 10 seeds) the controller's fastest pole was
6e4-1.2e5 rad/s instead of 800-1200 (achieved 2.0e-4, poles 150); the H-inf row above is
with that factor skipped (:data:`paperlib.synthesis.options.HINF_MIN_RHO_FACTOR`, da7f7a0).
What remains elsewhere is the optimum's own spread, which the conditioning stage's relaxed
row passes on: the solver stops where its residuals, relative to the iterate's size
(trace X ~ 1e4 .. 1e6 in the scaled coordinates), meet its tolerance, and where the infimum
is not attained (H-inf: a controller pole escapes to infinity as the solver goes on) that
stopping point is not a smooth function of the data. The floor holds the slow closed-loop
pair that used to drift to the origin.
"""
from __future__ import annotations

import sys
import warnings

import control as ct
import numpy as np

from paperlib.plant import Reading, generalized_plant
from paperlib.simulation import simulate_step, step_metrics
from paperlib.synthesis import h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi

RTOL = 1e-10
STEP_KEYS = ("overshoot", "settling_time", "rise_time")


def perturbed(P: ct.StateSpace, seed: int) -> ct.StateSpace:
    rng = np.random.default_rng(seed)
    mats = []
    for M in (P.A, P.B, P.C, P.D):
        M = np.asarray(M, dtype=float)
        mats.append(M * (1.0 + RTOL * rng.standard_normal(M.shape)))
    return ct.ss(*mats, inputs=P.input_labels, outputs=P.output_labels)


def designs(gp, decay_rate: float):
    """name -> (plant attribute of the GeneralizedPlant, design function of that plant)."""
    kw_mixed = dict(h2_strictly_proper=gp.h2_strictly_proper, decay_rate=decay_rate)
    return {
        "hinf": ("P_hinf", lambda P: hinfsyn_lmi(P, gp.nmeas, gp.ncon, decay_rate=decay_rate)),
        "h2": ("P_h2", lambda P: h2syn_lmi(P, gp.nmeas, gp.ncon, **kw_mixed)),
        "mixed": ("P", lambda P: h2hinfsyn_lmi(P, gp.nmeas, gp.ncon, gp.nz2,
                                               weights=(0.6, 0.4), **kw_mixed)),
        "scaled": ("P", lambda P: h2hinfsyn_lmi(P, gp.nmeas, gp.ncon, gp.nz2,
                                                weights=(0.6, 0.4), lyapunov_scale=0.8,
                                                probe_lyapunov_scale=1.0, **kw_mixed)),
    }


def features(d, gp) -> dict[str, np.ndarray]:
    out = {"optimum": np.array([d.info.certificate.primal]),
           "bounds": np.array([v for v in (d.gamma1_bound, d.gamma2_bound) if v is not None]),
           "achieved": np.array([v for v in (d.gamma1, d.gamma2) if v is not None]),
           "poles": np.asarray(d.closed_loop.poles())}
    return out


def step(d, gp) -> dict[str, float]:
    t, o = simulate_step(d.K, gp.beam)
    m = step_metrics(t, o["p_tip"], o["u"], o["w_tip"])
    return {k: float(m[k]) for k in STEP_KEYS if k in m}


def pole_change(p0: np.ndarray, p: np.ndarray) -> float:
    if p0.size != p.size:
        return float("inf")
    worst = 0.0
    for z in p:
        j = int(np.argmin(np.abs(p0 - z)))
        worst = max(worst, abs(p0[j] - z) / max(abs(p0[j]), 1e-300))
    return worst


#: Poles within this relative distance of each other form one cluster in :func:`cluster_change`.
CLUSTER_RTOL = 1e-2


def clusters(p0: np.ndarray, rtol: float = CLUSTER_RTOL) -> list[np.ndarray]:
    """Index sets of p0 whose poles are chained within ``rtol`` of each other (connected
    components: a split triple pole, a complex pair and a real pole 1e-4 apart around -0.01,
    is one cluster even where the pair's members lie 2e-4 apart)."""
    parent = list(range(p0.size))

    def root(k: int) -> int:
        while parent[k] != k:
            k = parent[k]
        return k

    for a in range(p0.size):
        for b in range(a + 1, p0.size):
            if abs(p0[a] - p0[b]) <= rtol * max(abs(p0[a]), abs(p0[b])):
                parent[root(b)] = root(a)
    groups: dict[int, list[int]] = {}
    for k in range(p0.size):
        groups.setdefault(root(k), []).append(k)
    return [np.array(g) for g in groups.values()]


def cluster_change(p0: np.ndarray, p: np.ndarray, rtol: float = CLUSTER_RTOL
                   ) -> tuple[float, float]:
    """(largest relative change of a single pole, of a cluster's mean) from p0 to p.

    A k-fold pole splits by about the k-th root of a perturbation whatever the controller
    (the beam's loops have W_s's pole at -0.01 three times and W_T's at -600 twice: in the
    plant and in the controller's copy of it), so :func:`pole_change` measures the problem's
    structure there, not the design. A cluster (:func:`clusters`) is compared by its mean,
    which moves in proportion to the perturbation, over the same number of poles of p
    nearest to that mean.
    """
    if p0.size != p.size:
        return float("inf"), float("inf")
    single = cluster = 0.0
    for idx in clusters(p0, rtol):
        mean0 = p0[idx].mean()
        near = p[np.argsort(np.abs(p - mean0))[:idx.size]]
        change = abs(near.mean() - mean0) / max(abs(mean0), 1e-300)
        if idx.size == 1:
            single = max(single, change)
        else:
            cluster = max(cluster, change)
    return single, cluster


def main() -> None:
    warnings.simplefilter("ignore")
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    gp = generalized_plant(Reading())
    decay_rate = float(sys.argv[2]) if len(sys.argv) > 2 else gp.decay_rate
    print(f"perturbation: relative {RTOL:g} on every entry of A, B, C, D; {seeds} seeds; "
          f"decay-rate floor of every design {decay_rate:g} rad/s")
    for name, (attr, design) in designs(gp, decay_rate).items():
        P = getattr(gp, attr)
        base = design(P)
        f0 = features(base, gp)
        s0 = step(base, gp) if name == "scaled" else {}
        worst = {k: 0.0 for k in f0}
        worst_step = {k: 0.0 for k in s0}
        for seed in range(seeds):
            d = design(perturbed(P, seed))
            f = features(d, gp)
            for k in ("optimum", "bounds", "achieved"):
                worst[k] = max(worst[k], float(np.max(np.abs(f[k] / f0[k] - 1))))
            worst["poles"] = max(worst["poles"], pole_change(f0["poles"], f["poles"]))
            single, cluster = cluster_change(f0["poles"], f["poles"])
            worst["single poles"] = max(worst.get("single poles", 0.0), single)
            worst["cluster means"] = max(worst.get("cluster means", 0.0), cluster)
            for k, v in (step(d, gp) if s0 else {}).items():
                worst_step[k] = max(worst_step[k], abs(v / s0[k] - 1) if s0[k] else abs(v))
        line = ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
        steps = ", ".join(f"{k} {v:.1e}" for k, v in worst_step.items())
        print(f"{name:7s} largest relative change: {line}" + (f"; step {steps}" if steps else ""))


if __name__ == "__main__":
    main()
