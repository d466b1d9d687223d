"""Tests of the LMI synthesis engine (paperlib.synthesis).

Independent references:
- Scherer, Gahinet & Chilali (1997), Example 7 (the plant python-control uses in its
  hinfsyn/h2syn examples): H-inf optimum 9.5081, H2 optimum 7.7484.
- python-control's Riccati ct.hinfsyn / ct.h2syn on regular plants, compared through the norms
  of their own closed loops P.lft(K) (their returned gamma is not trusted).
- The beam plant of the paper (paperlib.plant), and its regularized version.
"""
from __future__ import annotations

import warnings

import control as ct
import numpy as np
import pytest
import slycot
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from paperlib import norms
from paperlib import synthesis as syn
from paperlib.synthesis import engine, lmis, options, preprocess
from paperlib.plant import Reading, generalized_plant, regularized
from paperlib.synthesis import (Design, InfeasibleError, NotStabilizableError, SynthesisError,
                                h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi)

RTOL_BOUND = 1e-3  # verify_rtol default: achieved may exceed the bound by 0.1 %


#: The fixed-X conditioning stage (off by default) at the tolerances it was validated at.
FIXED_X = dict(condition_fixed_x=True, condition_tol=1e-6, condition_gap_tol=1e-2,
               riccati_controller=False)   # the LMI conditioning stage under test


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


# --------------------------------------------------------------------------------------------
# plants
# --------------------------------------------------------------------------------------------
SGC_A = np.array([[0.0, 10.0, 2.0], [-1.0, 1.0, 0.0], [0.0, 2.0, -5.0]])
SGC_B1 = np.array([[1.0], [0.0], [1.0]])
SGC_B2 = np.array([[0.0], [1.0], [0.0]])
SGC_C2 = np.array([[0.0, 1.0, 0.0]])
SGC_D21 = np.array([[2.0]])
SGC_C1_INF = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
SGC_D12_INF = np.array([[0.0], [1.0]])
SGC_C1_2 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
SGC_D12_2 = np.array([[0.0], [0.0], [1.0]])
SGC_HINF_OPT = 9.5081
SGC_H2_OPT = 7.7484


def sgc_plant(C1: np.ndarray, D12: np.ndarray) -> ct.StateSpace:
    """SGC 1997 Example 7 generalized plant, inputs [w; u], outputs [z; y]."""
    nz = C1.shape[0]
    D = np.block([[np.zeros((nz, 1)), D12], [SGC_D21, np.zeros((1, 1))]])
    return ct.ss(SGC_A, np.hstack([SGC_B1, SGC_B2]), np.vstack([C1, SGC_C2]), D)


SGC_HINF = sgc_plant(SGC_C1_INF, SGC_D12_INF)
SGC_H2 = sgc_plant(SGC_C1_2, SGC_D12_2)
SGC_MIXED = sgc_plant(np.vstack([SGC_C1_INF, SGC_C1_2]), np.vstack([SGC_D12_INF, SGC_D12_2]))


def random_plant(seed: int, n: int = 4) -> ct.StateSpace:
    """Regular random plant: A ~ N(0, 1), D12 = [0; 1], D21 = [0, 1], nw = nz = 2, nu = ny = 1."""
    r = np.random.default_rng(seed)
    A = r.standard_normal((n, n))
    B1, B2 = r.standard_normal((n, 2)), r.standard_normal((n, 1))
    C1, C2 = r.standard_normal((2, n)), r.standard_normal((1, n))
    D = np.zeros((3, 3))
    D[1, 2] = 1.0   # D12 = [0; 1]
    D[2, 1] = 1.0   # D21 = [0, 1]
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D)


def check_design(P: ct.StateSpace, d: Design, nz_inf: int | None = None,
                 nz2: int | None = None, h2_strictly_proper: bool = False) -> None:
    """Property 5: stable closed loop, K stabilises P, achieved norms within the bounds."""
    assert isinstance(d, Design)
    assert norms.is_stable(d.closed_loop)
    cl = P.lft(d.K)
    assert norms.is_stable(cl)
    nz = P.noutputs - d.K.ninputs
    if d.gamma1_bound is not None:
        assert np.isfinite(d.gamma1) and np.isfinite(d.gamma1_bound)
        assert d.gamma1 <= d.gamma1_bound * (1 + RTOL_BOUND)
        rows = slice(0, nz_inf if nz_inf is not None else nz)
        g1 = norms.hinf_norm(ct.ss(cl.A, cl.B, np.asarray(cl.C)[rows], np.asarray(cl.D)[rows]))
        assert g1 == pytest.approx(d.gamma1, rel=1e-6)
    if d.gamma2_bound is not None:
        assert np.isfinite(d.gamma2) and np.isfinite(d.gamma2_bound)
        assert d.gamma2 <= d.gamma2_bound * (1 + RTOL_BOUND)
        rows = slice(nz - (nz2 if nz2 is not None else nz), nz)
        g2 = norms.h2_norm(ct.ss(cl.A, cl.B, np.asarray(cl.C)[rows], np.asarray(cl.D)[rows]),
                           strictly_proper=h2_strictly_proper)
        assert g2 == pytest.approx(d.gamma2, rel=1e-6)
    for M in (d.K.A, d.K.B, d.K.C, d.K.D):
        assert np.all(np.isfinite(M))


# --------------------------------------------------------------------------------------------
# 1. SGC 1997 Example 7
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("options", [{}, {"time_scale": 1.0}])
def test_sgc_hinf_optimum(options):
    d = hinfsyn_lmi(SGC_HINF, 1, 1, **options)
    check_design(SGC_HINF, d)
    assert d.gamma1 == pytest.approx(SGC_HINF_OPT, rel=5e-3)
    assert d.gamma1_bound >= d.gamma1 * (1 - 1e-3)
    assert d.gamma1_bound == pytest.approx(SGC_HINF_OPT, rel=5e-3)


def test_sgc_h2_optimum():
    d = h2syn_lmi(SGC_H2, 1, 1)
    check_design(SGC_H2, d)
    assert d.gamma2 == pytest.approx(SGC_H2_OPT, rel=5e-3)
    assert d.gamma2_bound >= d.gamma2 * (1 - 1e-3)
    assert d.gamma2_bound == pytest.approx(SGC_H2_OPT, rel=5e-3)
    assert d.info.nh_fixed_zero
    assert np.all(d.K.D == 0)


@pytest.mark.parametrize("weights", [(0.5, 0.5), (0.9, 0.1)])
def test_sgc_mixed(weights):
    d = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=weights)
    check_design(SGC_MIXED, d, nz_inf=2, nz2=3)
    # a mixed design cannot beat either single-objective optimum
    assert d.gamma1 >= SGC_HINF_OPT * (1 - 1e-3)
    assert d.gamma2 >= SGC_H2_OPT * (1 - 1e-3)
    for b, a in ((d.gamma1_bound, d.gamma1), (d.gamma2_bound, d.gamma2)):
        assert a <= b * (1 + RTOL_BOUND)


@pytest.mark.parametrize("call, optimum", [
    (lambda o: hinfsyn_lmi(SGC_HINF, 1, 1, synthesizer=o), lambda d: (d.gamma1, SGC_HINF_OPT)),
    (lambda o: h2syn_lmi(SGC_H2, 1, 1, synthesizer=o), lambda d: (d.gamma2, SGC_H2_OPT)),
])
def test_kh_elimination_matches_full_lmi(monkeypatch, call, optimum):
    """Kh eliminated (default) and Kh kept as a variable give the same optimum: the projection
    lemma is exact and the closed-form Kh satisfies the LMI."""
    assert lmis._Structure(n=4, nw=1, nu=1, ny=1, nz_inf=2, nz2=0, nh_zero=False,
                           d2_zero=False, mu_cap=False, conditioning=False,
                           radius=False).eliminate_kh
    eliminated = call(syn.Synthesizer())
    monkeypatch.setattr(lmis._Structure, "eliminate_kh", property(lambda self: False))
    owner = syn.Synthesizer()
    full = call(owner)
    assert "Kh" in owner.problem(lmis._Structure(
        n=SGC_HINF.nstates, nw=1, nu=1, ny=1, nz_inf=2, nz2=0, nh_zero=False,
        d2_zero=False, mu_cap=False, conditioning=False, radius=False)).v
    (a, best), (b, _) = optimum(eliminated), optimum(full)
    assert a == pytest.approx(b, rel=2e-3)
    assert a == pytest.approx(best, rel=5e-3)


def test_kh_kept_when_two_lmis_share_it():
    """Mixed with lyapunov_scale < 1: the H-inf and the H2 Lyapunov LMIs both contain Kh."""
    s = dict(n=4, nw=1, nu=1, ny=1, nz_inf=2, nz2=3, nh_zero=False, d2_zero=False,
             mu_cap=False, conditioning=False, radius=False)
    assert not lmis._Structure(h2_lmi=True, **s).eliminate_kh
    assert lmis._Structure(h2_lmi=False, **s).eliminate_kh


def test_sgc_mixed_hinf_cap():
    d = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, hinf_max=12.0)
    check_design(SGC_MIXED, d, nz_inf=2, nz2=3)
    assert d.gamma1_bound <= 12.0 * (1 + 1e-6)
    assert d.gamma1 <= 12.0 * (1 + RTOL_BOUND)


# --------------------------------------------------------------------------------------------
# 2. random regular plants vs python-control's Riccati synthesis
# --------------------------------------------------------------------------------------------
H2_SEEDS = tuple(range(12))
#: Accuracy of the optimal level of SLICOT's gamma iteration (sb10ad) taken as a lower bound:
#: no controller's loop can lie below the optimum by more than the iteration's tolerance.
RICCATI_GAMMA_RTOL = 1e-3
HINF_RICCATI_SEEDS = (0,)   # ct.hinfsyn takes 4-11 s per call here: one seed (0, 5, 10 measured ok)
FRACTION_SEEDS = tuple(range(30))
# measured on FRACTION_SEEDS: hinfsyn_lmi returns 29/30 designs (before the Lyapunov
# balancing of the probe: 21/30)
MIN_HINF_FRACTION = 0.9


def test_random_h2_vs_riccati():
    returned = 0
    for seed in H2_SEEDS:
        P = random_plant(seed)
        K = ct.h2syn(P, 1, 1)
        cl = P.lft(K)
        assert norms.is_stable(cl)
        ref = norms.h2_norm(cl)
        try:
            d = h2syn_lmi(P, 1, 1)
        except SynthesisError:
            continue
        returned += 1
        check_design(P, d)
        assert d.gamma2 == pytest.approx(ref, rel=5e-3), seed
        assert d.gamma2 >= ref * (1 - 1e-6), seed   # cannot beat the Riccati optimum
    assert returned >= 11   # measured: 12 of seeds 0-11 (8 before the probe balancing)


def test_random_hinf_vs_riccati():
    for seed in HINF_RICCATI_SEEDS:
        P = random_plant(seed)
        # the reference is the problem's optimal level from SLICOT's Riccati gamma iteration
        # (sb10ad), not the norm of its central controller's loop: that controller is computed
        # at the end of the iteration and its loop can lie above the optimum (seed 0: loop
        # 5.787 against the level 5.749; the LMI design achieves 5.753)
        K, _, gamma_opt, _ = ct.hinfsyn(P, 1, 1)
        cl = P.lft(K)
        assert norms.is_stable(cl), seed
        assert norms.hinf_norm(cl) >= gamma_opt * (1 - RICCATI_GAMMA_RTOL), seed
        d = hinfsyn_lmi(P, 1, 1)           # these seeds return a design (measured)
        check_design(P, d)
        assert d.gamma1 <= gamma_opt * (1 + 5e-3), seed                  # near-optimal
        assert d.gamma1 >= gamma_opt * (1 - RICCATI_GAMMA_RTOL), seed    # no loop beats it


def test_random_hinf_fraction_returned():
    ok, errors = 0, {}
    for seed in FRACTION_SEEDS:
        P = random_plant(seed)
        try:
            d = hinfsyn_lmi(P, 1, 1)
        except SynthesisError as exc:
            errors[type(exc).__name__] = errors.get(type(exc).__name__, 0) + 1
            continue
        check_design(P, d)
        ok += 1
    assert ok / len(FRACTION_SEEDS) >= MIN_HINF_FRACTION, (ok, errors)


# --------------------------------------------------------------------------------------------
# 3. errors
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("call, name", [
    (lambda: hinfsyn_lmi(SGC_HINF, 0, 1), "nmeas"),
    (lambda: hinfsyn_lmi(SGC_HINF, 3, 1), "nmeas"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 0), "ncon"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 2), "ncon"),
    (lambda: h2syn_lmi(SGC_H2, 1.0, 1), "nmeas"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=0), "nz2"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=5), "nz2"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(-0.1, 1.1)), "weights"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.6)), "weights"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(np.nan, 1.0)), "weights"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=0.5), "weights"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, lyapunov_scale=0.0), "lyapunov_scale"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, lyapunov_scale=-1.0), "lyapunov_scale"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, lyapunov_scale=np.inf), "lyapunov_scale"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, hinf_max=-1.0), "hinf_max"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, solver_tol=-1.0), "solver_tol"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, max_iter=0), "max_iter"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, resolve_passes=-1), "resolve_passes"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, resolve_passes=11), "resolve_passes"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, resolve_passes=1.5), "resolve_passes"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, resolve_passes=True), "resolve_passes"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, rho_factors=(0.5,)), "rho_factors"),
    (lambda: hinfsyn_lmi(SGC_HINF, 1, 1, condition_gap_tol=0.0), "condition_gap_tol"),
    (lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, probe_lyapunov_scale=0.0),
     "probe_lyapunov_scale"),
])
def test_value_errors_name_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@pytest.mark.parametrize("matrix", ["A", "B", "C", "D"])
def test_non_finite_plant(matrix):
    P = sgc_plant(SGC_C1_INF, SGC_D12_INF)
    M = np.array(getattr(P, matrix), dtype=float)
    M[0, 0] = np.nan
    setattr(P, matrix, M)
    with pytest.raises(ValueError, match=f"P.{matrix}"):
        hinfsyn_lmi(P, 1, 1)


def test_unknown_option():
    with pytest.raises(TypeError, match="no_such_option"):
        hinfsyn_lmi(SGC_HINF, 1, 1, no_such_option=1)
    with pytest.raises(TypeError, match="no_such_option"):
        h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, no_such_option=1)


def _augment_unstable(reach_u: bool, seen_y: bool) -> ct.StateSpace:
    """SGC H-inf plant plus a mode xdot4 = x4 + w (unstable, s = +1)."""
    A = np.zeros((4, 4))
    A[:3, :3] = SGC_A
    A[3, 3] = 1.0
    B = np.zeros((4, 2))
    B[:3] = np.hstack([SGC_B1, SGC_B2])
    B[3, 0] = 1.0
    B[3, 1] = 1.0 if reach_u else 0.0
    C = np.zeros((3, 4))
    C[:, :3] = np.vstack([SGC_C1_INF, SGC_C2])
    C[0, 3] = 1.0
    C[2, 3] = 1.0 if seen_y else 0.0
    return ct.ss(A, B, C, SGC_HINF.D)


@pytest.mark.parametrize("reach_u, seen_y, word", [(False, True, "stabilizable"),
                                                   (True, False, "detectable")])
def test_not_stabilizable_raised_before_solve(monkeypatch, reach_u, seen_y, word):
    P = _augment_unstable(reach_u, seen_y)

    def no_solve(*args, **kwargs):
        raise AssertionError("a solve was attempted")

    monkeypatch.setattr(lmis._Problem, "solve", no_solve)
    monkeypatch.setattr(engine.Synthesizer, "problem", no_solve)
    for call in (lambda: hinfsyn_lmi(P, 1, 1), lambda: h2syn_lmi(P, 1, 1)):
        with pytest.raises(NotStabilizableError, match=word):
            call()


def test_beam_capped_mixed_designs_hold_the_cap_and_trade_gamma2_monotonically():
    """Eq. (28) on the beam (common Lyapunov, condition=False): hinf_max = 0.13 failed with
    hinf_max_exceeded (the bare row mu <= mu_max was met to 3e-6 only, above CAP_RTOL); the
    normalised cap row holds it. The constrained optimum cannot rise when the cap is relaxed."""
    from paperlib.synthesis.options import CAP_RTOL

    gp = generalized_plant(Reading())
    g2 = []
    for cap in (0.125, 0.13, 0.14):
        d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, hinf_max=cap, condition=False,
                          h2_strictly_proper=gp.h2_strictly_proper)
        check_design(gp.P, d, nz_inf=gp.P.noutputs - gp.nmeas - gp.nz2, nz2=gp.nz2,
                     h2_strictly_proper=gp.h2_strictly_proper)
        assert d.gamma1_bound <= cap * (1 + CAP_RTOL)
        g2.append(d.gamma2_bound)
    assert g2[0] >= g2[1] >= g2[2], g2


def test_hinf_max_below_optimum():
    with pytest.raises(InfeasibleError) as info:
        h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, hinf_max=0.9 * SGC_HINF_OPT)
    assert isinstance(info.value.status, str) and info.value.status
    assert info.value.status in str(info.value)


# --------------------------------------------------------------------------------------------
# 4-6, 8. the beam plant
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def gp():
    return generalized_plant(Reading())


@pytest.fixture(scope="module")
def beam_hinf(gp):
    return hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon)


@pytest.fixture(scope="module")
def beam_h2(gp):
    return h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon, h2_strictly_proper=True)


def test_beam_hinf(gp, beam_hinf):
    check_design(gp.P_hinf, beam_hinf)
    # closed-form lower bound: the n -> z_s feedthrough -W_s(inf) = -0.09 cannot be changed by
    # any controller (D12 = 0 on the z_s row), so no closed loop has an H-inf norm below 0.09
    d_ns = gp.P_hinf.D[0, list(gp.P_hinf.input_labels).index("n")]
    assert abs(d_ns) == pytest.approx(0.09, rel=1e-12)
    assert beam_hinf.gamma1 >= abs(d_ns)
    assert beam_hinf.gamma1_bound >= beam_hinf.gamma1 * (1 - 1e-3)


def test_beam_h2(gp, beam_h2):
    check_design(gp.P_h2, beam_h2, h2_strictly_proper=True)


def test_beam_mixed(gp):
    d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.6, 0.4),
                      h2_strictly_proper=True)
    check_design(gp.P, d, nz_inf=gp.nz_inf, nz2=gp.nz2, h2_strictly_proper=True)


def test_beam_mixed_limit_hinf(gp, beam_hinf):
    d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.999, 0.001),
                      h2_strictly_proper=True)
    check_design(gp.P, d, nz_inf=gp.nz_inf, nz2=gp.nz2, h2_strictly_proper=True)
    assert d.gamma1_bound == pytest.approx(beam_hinf.gamma1_bound, rel=5e-2)
    assert d.gamma1_bound >= beam_hinf.gamma1_bound * (1 - 1e-2)   # cannot beat H-inf alone


def test_beam_mixed_limit_h2(gp, beam_h2):
    d = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.001, 0.999),
                      h2_strictly_proper=True)
    check_design(gp.P, d, nz_inf=gp.nz_inf, nz2=gp.nz2, h2_strictly_proper=True)
    assert d.gamma2_bound == pytest.approx(beam_h2.gamma2_bound, rel=5e-2)
    # both bounds come out of the conditioning stage (objective relaxed by 0.2 %)
    assert d.gamma2_bound >= beam_h2.gamma2_bound * (1 - 1e-2)


@pytest.mark.parametrize("design, weights", [
    (lambda gp, beam_hinf: hinfsyn_lmi(SGC_HINF, 1, 1), (1.0, 0.0)),
    (lambda gp, beam_hinf: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5)), (0.5, 0.5)),
    (lambda gp, beam_hinf: beam_hinf, (1.0, 0.0)),
    (lambda gp, beam_hinf: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.6, 0.4),
                                         h2_strictly_proper=True, **FIXED_X), (0.6, 0.4)),
    (lambda gp, beam_hinf: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.6, 0.4),
                                         h2_strictly_proper=True), (0.6, 0.4)),
], ids=["sgc_hinf", "sgc_mixed", "beam_hinf", "beam_mixed_fixed_x", "beam_mixed_x_and_y"])
def test_conditioning_stays_within_relaxation(gp, beam_hinf, design, weights):
    """The conditioning point's certified objective alpha1 g1b^2 + alpha2 g2b^2 is at most
    (1 + relax) times the optimum, as documented: the exact optimum where the certificate has
    one (H-inf alone on a regular problem, here SGC's), else the solver's. Before the relaxed row was scaled, the solver's
    feasibility tolerance (relative to trace X ~ 1e4 on the beam) let the beam's H-inf level
    rise 0.41 % instead of 0.2 %."""
    d = design(gp, beam_hinf)
    dg = d.info
    assert dg.relax_used == pytest.approx(syn.SynthesisOptions().relax)
    objective = weights[0] * d.gamma1_bound ** 2 + weights[1] * (d.gamma2_bound or 0.0) ** 2
    exact = dg.certificate.exact
    optimum = dg.certificate.primal if exact is None else exact.upper
    upper = optimum * (1 + dg.relax_used) * (1 + 1e-4)
    assert optimum * (1 - 1e-4) <= objective <= upper


def test_fixed_x_chord_bound():
    """Closed form behind the fixed-X margin: on 0 <= t <= t0 the chord bounds
    (Xf - t I)^-1 from above, so Y - Xf^-1 - t (I + K) >= 0 certifies [[Y, I], [I, Xf]] >= t I."""
    rng = np.random.default_rng(3)
    M = rng.standard_normal((6, 6))
    Xf = M @ M.T + 0.05 * np.eye(6)
    values = dict(A=np.eye(6), B1=np.ones((6, 1)), B2=np.ones((6, 1)), C2=np.ones((1, 6)),
                  D21=np.ones((1, 1)))
    for tag, nz in (("inf", 0), ("2", 1)):   # as _plant_values: both channels, rows or none
        values.update({f"C1_{tag}": np.ones((nz, 6)), f"D11_{tag}": np.zeros((nz, 1)),
                       f"D12_{tag}": np.ones((nz, 1))})
    fixed, _ = lmis._fixed_x_values(values, dict(X=Xf, Nh=np.zeros((1, 1))))
    t0, Xi, Kc = fixed["t0"], fixed["Xi"], fixed["Kc"]
    assert t0 == pytest.approx(options.FIXED_X_T0 * np.linalg.eigvalsh(Xf)[0])
    for t in np.linspace(0.0, t0, 7):
        gap = Xi + t * (Kc - np.eye(6)) - np.linalg.inv(Xf - t * np.eye(6))
        assert np.linalg.eigvalsh(gap)[0] >= -1e-9 * np.linalg.norm(Xi)
        Y = Xi + t * Kc                       # the smallest Y the certificate allows
        Xb = np.block([[Y, np.eye(6)], [np.eye(6), Xf]])
        assert np.linalg.eigvalsh(Xb)[0] >= t * (1 - 1e-9) - 1e-12


@pytest.mark.parametrize("design", [
    lambda gp: h2syn_lmi(SGC_H2, 1, 1, **FIXED_X),
    lambda gp: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5), **FIXED_X),
    lambda gp: h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, nz2=gp.nz2, weights=(0.6, 0.4),
                             h2_strictly_proper=True, **FIXED_X),
], ids=["sgc_h2", "sgc_mixed", "beam_mixed"])
def test_fixed_x_stage_margin_is_certified(gp, design):
    """With the fixed-X stage on (at its former loose tolerances, where it was validated),
    designs with an H2 channel come out of it, and its margin t
    is a true lower bound on the smallest eigenvalue of [[Y, I], [I, X]] at the returned point
    (the engine's X, Y are read through a spy on _finish)."""
    seen = {}
    finish = engine._finish

    def spy(P, pl, spec, cand, *args):
        seen["sol"] = cand.sol
        return finish(P, pl, spec, cand, *args)

    engine._finish = spy
    try:
        d = design(gp)
    finally:
        engine._finish = finish
    dg = d.info
    assert dg.conditioning == "fixed X" and dg.attempts == ()
    X, Y = seen["sol"]["X"], seen["sol"]["Y"]
    n = X.shape[0]
    lmin = np.linalg.eigvalsh(np.block([[Y, np.eye(n)], [np.eye(n), X]]))[0]
    assert 0 < dg.conditioning_margin <= lmin * (1 + 1e-6)


def test_fixed_x_stage_falls_back_to_x_and_y(gp, monkeypatch):
    """A failed fixed-X stage is recorded and the stage over X and Y gives the design."""
    def fail(self, values, opts):
        raise syn.SolverError("forced", status="forced_failure")

    monkeypatch.setattr(lmis._FixedXProblem, "solve", fail)
    d = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5), condition_fixed_x=True)
    assert d.info.conditioning == "X and Y"
    assert any("fixed-X" in a and "forced_failure" in a for a in d.info.attempts)
    ref = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5), condition_fixed_x=False)
    assert d.gamma1_bound == pytest.approx(ref.gamma1_bound, rel=1e-9)
    assert d.gamma2_bound == pytest.approx(ref.gamma2_bound, rel=1e-9)


def test_beam_mixed_design_is_a_function_of_the_problem(gp):
    """Issue #10's perturbation test on the beam's mixed (0.6, 0.4) design, with the default
    reading's decay-rate floor: plant data perturbed by relative 1e-10 (2 seeds) move the
    bounds and achieved norms by less than 2e-4. Measured 2.2e-5 / 2.9e-5 (3 seeds); with
    the conditioning stage at its former loose tolerances (1e-6, gap 1e-2) 2.6e-3 / 7.9e-4,
    and without the floor 4.9e-4 / 2.4e-4. Every closed-loop pole lies left of -decay_rate."""
    from tests.benchmark_perturbation import perturbed   # the benchmark's own perturbation
    kw = dict(nz2=gp.nz2, weights=(0.6, 0.4), h2_strictly_proper=True,
              decay_rate=gp.decay_rate)
    base = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, **kw)
    assert base.info.decay_rate == gp.decay_rate > 0
    assert np.max(base.closed_loop.poles().real) <= -gp.decay_rate * (1 - 1e-6)
    ref = np.array([base.gamma1_bound, base.gamma2_bound, base.gamma1, base.gamma2])
    for seed in (0, 1):
        d = h2hinfsyn_lmi(perturbed(gp.P, seed), gp.nmeas, gp.ncon, **kw)
        got = np.array([d.gamma1_bound, d.gamma2_bound, d.gamma1, d.gamma2])
        assert np.max(np.abs(got / ref - 1)) < 2e-4, (seed, got / ref - 1)


def test_beam_shared_probe(gp):
    """A scaling probe taken at alpha = 1 (as the alpha search does) still gives a verified,
    near-optimal design at alpha = 0.5."""
    kw = dict(nz2=gp.nz2, weights=(0.6, 0.4), lyapunov_scale=0.5, h2_strictly_proper=True)
    own = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, **kw)
    shared = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, probe_lyapunov_scale=1.0, **kw)
    for d in (own, shared):
        check_design(gp.P, d, nz_inf=gp.nz_inf, nz2=gp.nz2, h2_strictly_proper=True)
    index = [syn.mixed_index(0.6, 0.4, d.gamma1_bound, d.gamma2_bound) for d in (own, shared)]
    assert index[1] == pytest.approx(index[0], rel=3e-2)


def test_beam_deterministic(gp, beam_hinf):
    d = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon)
    for name in "ABCD":
        assert np.array_equal(getattr(d.K, name), getattr(beam_hinf.K, name)), name
    assert d.gamma1_bound == beam_hinf.gamma1_bound


def test_sgc_deterministic():
    for call in (lambda: h2syn_lmi(SGC_H2, 1, 1),
                 lambda: hinfsyn_lmi(SGC_HINF, 1, 1, time_scale=1.0),
                 lambda: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5))):
        d1, d2 = call(), call()
        for name in "ABCD":
            assert np.array_equal(getattr(d1.K, name), getattr(d2.K, name)), name


def _outcome(call):
    try:
        d = call()
    except SynthesisError as exc:
        return type(exc).__name__, exc.status
    return tuple(np.asarray(getattr(d.K, k)).tobytes() for k in "ABCD")


def test_probe_kept_per_solver_options():
    """A synthesizer keeps one probe per (plant, problem, probe solver options)."""
    owner = syn.Synthesizer()
    hinfsyn_lmi(SGC_HINF, 1, 1, synthesizer=owner)
    hinfsyn_lmi(SGC_HINF, 1, 1, static_regularization=1e-6, synthesizer=owner)
    assert len(owner.probes) == 2
    hinfsyn_lmi(SGC_HINF, 1, 1, condition=False, synthesizer=owner)  # not a probe option
    assert len(owner.probes) == 2


def test_result_independent_of_previous_solves():
    """A design does not depend on what was solved before: on a synthesizer that already
    solved other problems (compiled problems and probes re-used) it is bit-identical to the
    design from a fresh one. (cvxpy's default warm start once re-used the previous Clarabel
    solver object: random seed 18 failed verification when solved first and returned a
    design after seed 14 had been solved.)"""
    first = _outcome(lambda: h2syn_lmi(random_plant(18, 3), 1, 1))
    owner = syn.Synthesizer()
    _outcome(lambda: h2syn_lmi(random_plant(14, 3), 1, 1, static_regularization=1e-6,
                               synthesizer=owner))
    _outcome(lambda: h2syn_lmi(random_plant(18, 3), 1, 1, solver_tol=1e-7, synthesizer=owner))
    assert _outcome(lambda: h2syn_lmi(random_plant(18, 3), 1, 1, synthesizer=owner)) == first
    assert _outcome(lambda: h2syn_lmi(random_plant(18, 3), 1, 1, synthesizer=owner)) == first


RICCATI_SHIFTS = (1e-1, 1e-2, 1e-4)


@pytest.fixture(scope="module")
def regularized_designs(gp):
    """shift -> (regularized plant, LMI design, Riccati gamma, norm of Riccati's own loop)."""
    out = {}
    for shift in RICCATI_SHIFTS:
        rp = regularized(gp, shift, 1e-3)
        P = rp.P_hinf
        d = hinfsyn_lmi(P, rp.nmeas, rp.ncon)
        K, _, gamma_riccati, _ = ct.hinfsyn(P, rp.nmeas, rp.ncon)
        cl = P.lft(K)
        own = norms.hinf_norm(cl) if norms.is_stable(cl) else np.inf
        out[shift] = (P, d, float(gamma_riccati), own)
    return out


@pytest.mark.parametrize("shift", RICCATI_SHIFTS)
def test_beam_regularized_vs_riccati(gp, regularized_designs, shift):
    """Beam plant made regular (beam states shifted by -shift, sensor noise 1e-3): the LMI's
    achieved H-inf norm within 1 % of the Riccati optimum, and its controller stabilises the
    unshifted plant. Measured: shift 0.1: LMI 0.114779 vs Riccati gamma 0.114698 (+0.07 %),
    whose own loop achieves 0.114807; shift 0.01: 0.115258 vs 0.114685 (+0.50 %), own loop
    0.11754; shift 1e-4: 0.115532 vs 0.114684 (+0.74 %), but Riccati's own loop achieves
    0.22476 there (and is unstable at 1e-3): its gamma is consistent across shifts, its
    controller is not trustworthy at small shifts."""
    P, d, gamma_riccati, _ = regularized_designs[shift]
    check_design(P, d)
    assert gamma_riccati * (1 - 1e-3) <= d.gamma1 <= gamma_riccati * 1.01
    assert norms.is_stable(gp.P_hinf.lft(d.K))


def test_beam_riccati_trustworthy_at_large_shift(regularized_designs):
    """Where Riccati's controller achieves its gamma (shift 0.1), the LMI design is no worse."""
    _, d, gamma_riccati, own = regularized_designs[1e-1]
    assert own <= gamma_riccati * (1 + 5e-3)
    assert d.gamma1 <= own * (1 + 1e-3)


def test_beam_regularization_limit(gp, beam_hinf, regularized_designs):
    """The regularized beams are regular problems: each design carries the exact optimum
    (two-Riccati bracket), which agrees with SLICOT's gamma and falls to its limit as the
    shift shrinks (measured 0.1146984, 0.1146848, 0.1146839). The original plant is not regular
    (no bracket); its LMI design stops above that limit (achieved 0.11511, +0.37 %). Before the exact optimum
    anchored the conditioning stage, the LMI levels rose as the shift shrank (0.114779,
    0.115258, 0.115532): where the solver stopped, not the optimum."""
    exact = [np.sqrt(regularized_designs[s][1].info.certificate.exact.upper)
             for s in RICCATI_SHIFTS]
    for s, level in zip(RICCATI_SHIFTS, exact):
        assert level == pytest.approx(regularized_designs[s][2], rel=1e-6)
    assert exact == sorted(exact, reverse=True)                # shift 0.1 -> 1e-4: falling
    assert beam_hinf.info.certificate.exact is None
    assert beam_hinf.gamma1 >= exact[-1] * (1 - 1e-6)


# --------------------------------------------------------------------------------------------
# 7. property test: verified design or typed error, never NaN
# --------------------------------------------------------------------------------------------
PROPERTY_OUTCOMES: list[str] = []   # "design" or the error class, for reporting


N_PROPERTY = 200


@settings(max_examples=N_PROPERTY, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2 ** 31 - 1), n=st.integers(2, 4),
       kind=st.sampled_from(["hinf", "h2", "mixed"]))
def test_property_verified_or_typed_error(seed, n, kind):
    P = random_plant(seed, n)
    try:
        if kind == "hinf":
            d = hinfsyn_lmi(P, 1, 1)
            check_design(P, d)
        elif kind == "h2":
            d = h2syn_lmi(P, 1, 1)
            check_design(P, d)
        else:
            d = h2hinfsyn_lmi(P, 1, 1, nz2=1, weights=(0.5, 0.5))
            check_design(P, d, nz_inf=1, nz2=1)
    except SynthesisError as exc:
        assert type(exc) is not SynthesisError or exc.status is not None
        PROPERTY_OUTCOMES.append(f"{kind}:{type(exc).__name__}")
        return
    PROPERTY_OUTCOMES.append(f"{kind}:design")
    assert d.status in ("optimal", "optimal_inaccurate")
    assert "OK" in d.info.verification


def test_property_fraction_of_designs():
    """Runs after the property test (file order): at least 95 % of the calls give a design."""
    assert len(PROPERTY_OUTCOMES) >= N_PROPERTY
    designs = sum(o.endswith(":design") for o in PROPERTY_OUTCOMES)
    assert designs / len(PROPERTY_OUTCOMES) >= 0.95, PROPERTY_OUTCOMES


# --------------------------------------------------------------------------------------------
# rigid body: the Riccati route fails, the LMI solves it, shifted Riccati optima converge to it
# --------------------------------------------------------------------------------------------
def rigid_body_plant(eps: float) -> ct.StateSpace:
    """Force -> position 1/(s + eps)^2; w = sensor noise n only; e = -(p + n) weighted by
    10/(s + 1) into z_1, z_2 = 0.1 u; y = e. At eps = 0 the rigid mode is on the imaginary
    axis and not driven by w, so [A - jwI, B1; C2, D21] loses rank at w = 0."""
    A = np.array([[-eps, 1.0, 0.0], [0.0, -eps, 0.0], [-10.0, 0.0, -1.0]])
    B = np.array([[0.0, 0.0], [0.0, 1.0], [-10.0, 0.0]])
    C = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    D = np.array([[0.0, 0.0], [0.0, 0.1], [-1.0, 0.0]])
    return ct.ss(A, B, C, D)


def test_rigid_body_riccati_fails_lmi_solves_and_shifted_riccati_converges():
    P0 = rigid_body_plant(0.0)
    with pytest.raises(slycot.exceptions.SlycotArithmeticError):   # jw-axis zero at s = 0
        ct.hinfsyn(P0, 1, 1)
    d = hinfsyn_lmi(P0, 1, 1)
    check_design(P0, d)
    # Riccati optima of the shifted (regular) plants; their own controllers are unreliable
    # here (measured: achieved norms 2.59, inf, 3.27), so the returned levels are compared
    gammas = [ct.hinfsyn(rigid_body_plant(eps), 1, 1)[2] for eps in (1e-1, 1e-2, 1e-3)]
    assert abs(gammas[2] - gammas[1]) < abs(gammas[1] - gammas[0])      # converging
    limit = gammas[-1]
    # the infimum is not attained at eps = 0 (closed-loop pole -> 0); measured 0.26 % above
    assert d.gamma1 == pytest.approx(limit, rel=1e-2)
    assert d.gamma1_bound >= limit * (1 - 1e-3)    # no certificate below the infimum


@pytest.mark.parametrize("time_scale", [1e-6, 1.0, 1e6])
def test_pbh_check_invariant_to_time_units(time_scale):
    """The PBH check gives the same verdict when time (A, B by w0; C by 1) is rescaled."""
    for reach_u, seen_y, word in ((False, True, "stabilizable"), (True, False, "detectable")):
        P = _augment_unstable(reach_u, seen_y)
        Ps = ct.ss(time_scale * P.A, time_scale * P.B, P.C, P.D)
        with pytest.raises(NotStabilizableError, match=word):
            preprocess._check_stabilizable(np.asarray(Ps.A), np.asarray(Ps.B)[:, -1:], np.asarray(Ps.C)[-1:])
    Pok = _augment_unstable(True, True)
    Ps = ct.ss(time_scale * Pok.A, time_scale * Pok.B, Pok.C, Pok.D)
    preprocess._check_stabilizable(np.asarray(Ps.A), np.asarray(Ps.B)[:, -1:], np.asarray(Ps.C)[-1:])


def test_beam_with_four_modes_is_designed():
    """Reading(n_modes=4): ||A|| = 1.5e7 made the old absolute-threshold PBH test call the
    stable, unobservable W_s pole at -0.01 'not detectable'; it is a stable mode."""
    gp = generalized_plant(Reading(n_modes=4))
    d = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon)
    check_design(gp.P_hinf, d)


@pytest.mark.parametrize("pole", [1e-4, 1e-5])
def test_beam_with_w_s_pole_next_to_the_rigid_body_pair_is_designed(pole):
    """W_s's pole at -1e-4 (or -1e-5), next to the beam's double pole at 0: in the whole A
    its eigenvalue's condition number (3e6) made the round-off bound 7e-4, the mode was
    called uncertain and, being unobservable from y, 'not detectable'. In its own diagonal
    block (W_s is a cascade: exact zeros above it) it is certainly stable."""
    from paperlib import weights as wts

    gp = generalized_plant(Reading(), weights={"W_s": wts.W_s(pole=pole)})
    d = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, condition=False)
    check_design(gp.P_hinf, d)


@pytest.mark.parametrize("kind", ["hinf", "h2", "mixed"])
def test_decay_rate_floor_moves_every_pole_left_and_costs_performance(kind):
    """Option decay_rate (the plant shifted to A + sigma I, the controller shifted back): the
    verified loop has every pole at Re p <= -sigma, and the floor cannot lower the optimum.
    sigma = 2 binds for all three SGC designs (their spectral abscissae without it are
    -1.54, -0.54 and -1.20)."""
    sigma = 2.0
    design = {"hinf": lambda **k: hinfsyn_lmi(SGC_HINF, 1, 1, **k),
              "h2": lambda **k: h2syn_lmi(SGC_H2, 1, 1, **k),
              "mixed": lambda **k: h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, **k)}[kind]
    plant = {"hinf": SGC_HINF, "h2": SGC_H2, "mixed": SGC_MIXED}[kind]
    free, floored = design(), design(decay_rate=sigma)
    assert np.linalg.eigvals(free.closed_loop.A).real.max() > -sigma
    assert np.linalg.eigvals(floored.closed_loop.A).real.max() <= -sigma
    check_design(plant, floored, nz_inf=2 if kind == "mixed" else None,
                 nz2=3 if kind == "mixed" else None)
    assert floored.info.decay_rate == sigma and free.info.decay_rate == 0.0
    for key in ("gamma1_bound", "gamma2_bound"):
        if getattr(free, key) is not None:
            assert getattr(floored, key) > getattr(free, key)


def test_decay_rate_is_validated():
    with pytest.raises(ValueError, match="decay_rate"):
        hinfsyn_lmi(SGC_HINF, 1, 1, decay_rate=-1.0)


@pytest.mark.parametrize("k", [1e-3, 1e3])
def test_decay_rate_is_in_the_plants_time_unit(k):
    """The same plant in another time unit, P(s / k) = (k A, k B, C, D), with the floor k sigma
    is the same problem: the H-inf level is unchanged and every closed-loop pole scales by k
    (the shift is applied as sigma / w0 in the time-scaled LMIs). A floor in the wrong unit
    would change the level by orders of magnitude (42.35 at sigma = 2, 9.52 without); the
    solver's stopping point moved it by 1.1e-4 between the three time units (measured)."""
    sigma = 2.0
    P = SGC_HINF
    Pk = ct.ss(k * np.asarray(P.A), k * np.asarray(P.B), P.C, P.D)
    d, dk = hinfsyn_lmi(P, 1, 1, decay_rate=sigma), hinfsyn_lmi(Pk, 1, 1, decay_rate=k * sigma)
    assert dk.gamma1_bound == pytest.approx(d.gamma1_bound, rel=1e-3)
    # the conditioning stage picks another point of the relaxed set (measured 0.7 % apart)
    assert dk.gamma1 == pytest.approx(d.gamma1, rel=1e-2)
    assert np.linalg.eigvals(dk.closed_loop.A).real.max() <= -k * sigma


def test_unattainable_decay_rate_is_refused_before_any_solve(monkeypatch):
    """A mode that u cannot move (here at s = -1) bounds the decay rate: decay_rate = 2 is
    refused with an error naming the parameter, before any solve; 0.5 designs."""
    A = np.diag([-1.0, 1.0])
    B = np.array([[1.0, 0.0], [1.0, 1.0]])        # w reaches both modes, u only the second
    C = np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]])
    D = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    P = ct.ss(A, B, C, D)
    d = hinfsyn_lmi(P, 1, 1, decay_rate=0.5)
    assert np.linalg.eigvals(d.closed_loop.A).real.max() <= -0.5

    def no_solve(*args, **kwargs):
        raise AssertionError("a solve was attempted")

    monkeypatch.setattr(lmis._Problem, "solve", no_solve)
    with pytest.raises(NotStabilizableError, match="decay_rate = 2 rad/s cannot be met") as err:
        hinfsyn_lmi(P, 1, 1, decay_rate=2.0)
    assert err.value.status == "decay_rate_unattainable"
