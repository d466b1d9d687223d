"""The exact H-inf optimum of regular problems (paperlib.synthesis.riccati) and its use.

Independent references: the SGC 1997 Example 7 optimum (9.5081, published), SLICOT's
gamma-iteration (``sb10ad``, bisection to 1e-12) on random regular plants with and without a
feedthrough D11, the exact scaling laws of the H-inf norm, and verified designs (no
controller reaches a level below the optimum).
"""
from __future__ import annotations

import dataclasses
import warnings

import control as ct
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from slycot import sb10ad

from paperlib.plant import Reading, generalized_plant
from paperlib.synthesis import ExactOptimum, Synthesizer, h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi
from paperlib.synthesis.engine import _checked_certificate
from paperlib.synthesis.options import SynthesisOptions
from paperlib.synthesis.preprocess import _Spec
from paperlib.synthesis.riccati import hinf_optimum
from test_synthesis import SGC_H2, SGC_H2_OPT, SGC_HINF, SGC_HINF_OPT, SGC_MIXED, random_plant

#: Agreement with SLICOT's bisection (tolerance 1e-12), measured: 4e-11 .. 1e-10 relative on
#: SGC 1997 and eight random plants; over 1800 random plants (seeds 0-599, three D11) all
#: within 1e-8 but one plant (seed 243, optimum 2e5, SLICOT's rcond 2.7e-9) at 1e-7.
SLICOT_RTOL = 1e-6
#: The bracket's relative width (RICCATI_RTOL 1e-10 on gamma, doubled by squaring).
WIDTH_RTOL = 1e-9


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def _parts(P: ct.StateSpace, ny: int = 1, nu: int = 1) -> tuple[np.ndarray, ...]:
    A, B, C, D = (np.asarray(getattr(P, k), dtype=float) for k in "ABCD")
    nz, nw = P.noutputs - ny, P.ninputs - nu
    return (A, B[:, :nw], B[:, nw:], C[:nz], D[:nz, :nw], D[:nz, nw:], C[nz:], D[nz:, :nw])


#: SLICOT's gamma is trusted where its own condition estimates (``rcond``) are above this: on
#: random plant 2400 (rcond 1e-16) it returned 2.50006 while its own loop reached 2.5420 and
#: the LMI solver's optimum, independent of this module, was 2.5228 (the bracket's value).
SLICOT_RCOND_MIN = 1e-10


def _slicot(P: ct.StateSpace, rcond: bool = False):
    out = sb10ad(P.nstates, P.ninputs, P.noutputs, 1, 1, 1e100, np.asarray(P.A),
                 np.asarray(P.B), np.asarray(P.C), np.asarray(P.D), job=1, gtol=1e-12)
    return (float(out[0]), float(np.min(out[9]))) if rcond else float(out[0])


def _with_d11(seed: int, d11: float) -> ct.StateSpace:
    P = random_plant(seed)
    D = np.asarray(P.D).copy()
    D[0, 0] = d11
    return ct.ss(P.A, P.B, P.C, D)


def test_sgc_optimum():
    lo, hi = hinf_optimum(*_parts(SGC_HINF), upper=20.0)
    assert lo < hi <= lo * (1 + WIDTH_RTOL)
    assert hi == pytest.approx(SGC_HINF_OPT, abs=1e-4)
    assert hi == pytest.approx(_slicot(SGC_HINF), rel=SLICOT_RTOL)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), d11=st.sampled_from([0.0, 0.3, 0.6]))
def test_agrees_with_slicot_on_random_plants(seed, d11):
    P = _with_d11(seed, d11)
    try:
        ref, rcond = _slicot(P, rcond=True)
    except Exception:   # noqa: BLE001  SLICOT's own failures are not this test's subject
        return
    if rcond < SLICOT_RCOND_MIN:      # SLICOT's gamma not trustworthy here (see the constant)
        return
    bracket = hinf_optimum(*_parts(P), upper=2.0 * ref + 1.0)
    assert bracket is not None
    assert bracket[0] <= ref * (1 + SLICOT_RTOL) and bracket[1] >= ref * (1 - SLICOT_RTOL)


def test_where_slicot_is_ill_conditioned_the_lmi_solver_agrees():
    """Random plant 2400: SLICOT's bisection returns 2.50006 with rcond 1e-16 and its own loop
    reaches 2.5420; the bracket says 2.52279 (the filter equation's Hamiltonian has eigenvalues
    on the axis below it). The LMI solver's own optimum (the certificate's primal, computed
    without this module) lies within 1e-4 of the bracket, and the verified design not below it."""
    P = _with_d11(2400, 0.0)
    _, rcond = _slicot(P, rcond=True)
    assert rcond < SLICOT_RCOND_MIN
    d = hinfsyn_lmi(P, 1, 1, synthesizer=Synthesizer(store=None))
    ex = d.info.certificate.exact
    assert np.sqrt(ex.upper) == pytest.approx(2.52279, rel=1e-5)
    assert ex.lower <= d.info.certificate.primal <= ex.upper * (1 + 1e-4)
    assert d.gamma1 ** 2 >= ex.lower * (1 - 1e-9)


@pytest.mark.parametrize("what", ["w", "z", "x", "t"])
@pytest.mark.parametrize("c", [1e-6, 1e6])
def test_exact_scaling_laws(what, c):
    """w or z scaled by c scales the optimum by c; a state or time scaling leaves it."""
    A, B1, B2, C1, D11, D12, C2, D21 = _parts(_with_d11(1, 0.3))
    base = hinf_optimum(A, B1, B2, C1, D11, D12, C2, D21, upper=1e3)[1]
    if what == "w":
        args, f = (A, c * B1, B2, C1, c * D11, D12, C2, c * D21), c
    elif what == "z":
        args, f = (A, B1, B2, c * C1, c * D11, c * D12, C2, D21), c
    elif what == "x":
        T = np.diag(np.logspace(0, np.log10(c), A.shape[0]))
        Ti = np.linalg.inv(T)
        args, f = (Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, D11, D12, C2 @ T, D21), 1.0
    else:
        args, f = (c * A, c * B1, c * B2, C1, D11, D12, C2, D21), 1.0
    lo, hi = hinf_optimum(*args, upper=1e3 * f)
    assert hi / f == pytest.approx(base, rel=1e-8)


@pytest.mark.parametrize("seed", range(6))
def test_ill_conditioned_coordinates_give_the_optimum_or_nothing(seed):
    """A random similarity with cond(T) = 1e4 leaves the optimum unchanged to the accuracy
    such coordinates allow (round-off in the Riccati solutions grows like cond(T)^2; measured
    up to 4.9e-7 over these seeds, against 1e-10 in the plants' own coordinates); where it
    makes a Riccati solution look indefinite, no bracket is claimed rather than a wrong one."""
    A, B1, B2, C1, D11, D12, C2, D21 = _parts(_with_d11(seed, 0.3 * (seed % 2)))
    base = hinf_optimum(A, B1, B2, C1, D11, D12, C2, D21, upper=1e3)[1]
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.standard_normal(A.shape))
    V, _ = np.linalg.qr(rng.standard_normal(A.shape))
    T = U @ np.diag(np.logspace(0, 4, A.shape[0])) @ V
    Ti = np.linalg.inv(T)
    out = hinf_optimum(Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, D11, D12, C2 @ T, D21, upper=1e3)
    assert out is None or out[1] == pytest.approx(base, rel=2e-6)


def test_no_answer_where_the_conditions_do_not_apply():
    A, B1, B2, C1, D11, D12, C2, D21 = _parts(SGC_HINF)
    assert hinf_optimum(A, B1, B2, C1, D11, D12, C2, 0 * D21, upper=20.0) is None   # D21 = 0
    assert hinf_optimum(A, B1, B2, C1, D11, 0 * D12, C2, D21, upper=20.0) is None   # D12 = 0
    assert hinf_optimum(*_parts(SGC_HINF), upper=9.0) is None       # upper below the optimum
    with pytest.raises(ValueError, match="upper"):
        hinf_optimum(*_parts(SGC_HINF), upper=float("nan"))


def test_unshifted_beam_is_not_claimed():
    """The beam without a decay-rate floor is not regular (its double integrator cannot be
    reached from w): the conditions fail at the level the LMI reaches, so no bracket."""
    gp = generalized_plant(Reading())
    assert hinf_optimum(*_parts(gp.P_hinf, gp.nmeas, gp.ncon), upper=0.1152) is None


def test_unshifted_beam_design_claims_no_bracket():
    """In the engine's normalised coordinates the same plant's filter equation has a closed-loop
    pair at Re p = +-1.5e-9 max|p| (the axis zero split by round-off); it must count as no
    solution. With a threshold of 1e-10 some levels passed and the design carried a bracket
    whose lower end lay above a verified design's level (0.115107 against 0.115089)."""
    gp = generalized_plant(Reading())
    d = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, synthesizer=Synthesizer(store=None))
    assert d.info.certificate.exact is None


def test_sgc_design_is_certified_and_anchored():
    """SGC 1997: the H-inf design carries the exact bracket; its bound is the bracket's upper
    end relaxed by ``relax`` (conditioning anchored there), its achieved level not below it."""
    d = hinfsyn_lmi(SGC_HINF, 1, 1)
    ex = d.info.certificate.exact
    assert isinstance(ex, ExactOptimum)
    assert np.sqrt(ex.upper) == pytest.approx(_slicot(SGC_HINF), rel=SLICOT_RTOL)
    assert d.info.certificate.lower_bound == ex.lower
    assert ex.lower <= d.info.certificate.primal * (1 + 1e-9)
    assert d.gamma1 ** 2 >= ex.lower * (1 - 1e-9)
    assert d.gamma1_bound ** 2 <= ex.upper * (1 + d.info.relax_used) * (1 + 1e-7)


def test_mixed_and_capped_designs_have_no_exact_bracket():
    d = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5))
    assert d.info.certificate.exact is None
    assert d.info.certificate.lower_bound is None


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_beam_bound_is_a_property_of_the_problem(scale):
    """The beam's H-inf design (decay-rate floor of the default reading) with every exogenous
    input scaled: the exact bracket and the returned bound scale by the factor to 1e-7. The
    solver's own optimum moved by 1.1e-3 under the same scaling (``BEAM_SCALE_RTOL`` in
    test_engine)."""
    gp, gs = generalized_plant(Reading()), generalized_plant(Reading(h2_input_scale=scale))
    kw = dict(decay_rate=gp.decay_rate, synthesizer=Synthesizer(store=None))
    base = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, **kw)
    d = hinfsyn_lmi(gs.P_hinf, gs.nmeas, gs.ncon, **kw)
    assert d.info.certificate.exact.upper / scale ** 2 == pytest.approx(
        base.info.certificate.exact.upper, rel=1e-8)
    assert d.gamma1_bound / scale == pytest.approx(base.gamma1_bound, rel=1e-7)


def test_a_spurious_failure_above_the_optimum_is_confirmed_away(monkeypatch):
    """The two-Riccati conditions are monotone in the level, so a failed test above an
    achievable level is round-off. One failure injected at the first test inside
    (1.0001, 1.2) x the optimum leaves SGC's bracket where it was; without the confirmation
    step the bracket closed on it (measured on the beam: seed 9 of the perturbation
    benchmark, 1.2e-3 above the optimum)."""
    import paperlib.synthesis.riccati as ric
    ref_lo, ref_hi = hinf_optimum(*_parts(SGC_HINF), upper=20.0)
    real = ric._achievable
    injected, scale = [], []

    def flaky(nd, gamma, nu, ny):
        # the search runs on normalised data; its first test is at ``upper`` = 20
        if not scale:
            scale.append(gamma / 20.0)
        level = gamma / scale[0]
        if not injected and ref_hi * 1.0001 < level < ref_hi * 1.2:
            injected.append(level)
            return "no solution", None
        return real(nd, gamma, nu, ny)

    monkeypatch.setattr(ric, "_achievable", flaky)
    lo, hi = hinf_optimum(*_parts(SGC_HINF), upper=20.0)
    assert injected, "no test fell inside the injection window"
    assert hi == pytest.approx(ref_hi, rel=1e-9) and lo == pytest.approx(ref_lo, rel=1e-9)
    monkeypatch.setattr(ric, "RICCATI_CONFIRM_STEP", 1.0)   # confirmation below 0: skipped
    injected.clear()
    scale.clear()
    lo0, hi0 = hinf_optimum(*_parts(SGC_HINF), upper=20.0)
    assert injected and lo0 > ref_hi * 1.0001


@pytest.mark.parametrize("seed", [2, 5])
def test_beam_hinf_controller_is_not_bimodal(seed):
    """Seeds 2 and 5 of the perturbation benchmark (relative 1e-10): with the conditioning
    stage's trace factor 2 they gave controllers with a pole at 5.9e4-6.6e4 rad/s (the
    nominal one: 812) and achieved levels 2e-4 above the nominal; from HINF_MIN_RHO_FACTOR on, the
    same design as the nominal one to 2e-5 (measured 1.7e-5 over 10 seeds). That is the LMI
    conditioning stage, the fallback of the central controller (``riccati_controller=False``)."""
    from benchmark_perturbation import perturbed
    gp = generalized_plant(Reading())
    kw = dict(decay_rate=gp.decay_rate, synthesizer=Synthesizer(store=None), riccati_controller=False)
    nominal = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, **kw)
    d = hinfsyn_lmi(perturbed(gp.P_hinf, seed), gp.nmeas, gp.ncon, **kw)
    assert d.gamma1 == pytest.approx(nominal.gamma1, rel=2e-5)
    assert nominal.info.fastest_controller_pole < 1e4
    assert d.info.fastest_controller_pole < 1e4


def test_beam_bound_is_insensitive_to_round_off():
    """A random relative 1e-12 perturbation of the beam's data moves the exact optimum and
    the returned bound by less than 1e-7 (the solver's optimum moved by 1.4e-3 under 1e-15,
    issue #10)."""
    gp = generalized_plant(Reading())
    P = gp.P_hinf
    rng = np.random.default_rng(7)
    Pp = ct.ss(*(np.asarray(M) * (1 + 1e-12 * rng.standard_normal(np.shape(M)))
                 for M in (P.A, P.B, P.C, P.D)))
    kw = dict(decay_rate=gp.decay_rate, synthesizer=Synthesizer(store=None))
    a, b = hinfsyn_lmi(P, 1, 1, **kw), hinfsyn_lmi(Pp, 1, 1, **kw)
    assert b.info.certificate.exact.lower == pytest.approx(a.info.certificate.exact.lower,
                                                           rel=1e-8)
    assert b.gamma1_bound == pytest.approx(a.gamma1_bound, rel=1e-7)


def test_a_contradicted_bracket_is_dropped():
    """A verified level below the bracket's lower end would mean the Riccati tests misjudged
    the problem: the engine drops the bracket and says so instead of returning it."""
    d = hinfsyn_lmi(SGC_HINF, 1, 1)
    ex = d.info.certificate.exact
    wrong = ExactOptimum(lower=ex.lower * 1.01, upper=ex.upper * 1.01, method=ex.method)
    cert = dataclasses.replace(d.info.certificate, exact=wrong)
    bad = dataclasses.replace(d, info=dataclasses.replace(d.info, certificate=cert))
    notes: list[str] = []
    spec, opts = _Spec(nz_inf=1, nz2=0, c_mu=1.0, c_nu=0.0), SynthesisOptions()
    kept = _checked_certificate(bad, spec, opts, notes)
    assert kept.info.certificate.exact is None
    assert notes and "dropped" in notes[0]
    assert _checked_certificate(d, spec, opts, []).info.certificate.exact == ex


@pytest.mark.parametrize("seed", [2, 5, 9])
def test_beam_central_hinf_controller_is_a_function_of_the_data(seed):
    """The default H-inf design of a regular problem is the two-Riccati central controller at
    (1 + relax) times the exact optimum. Under a 1e-10 relative perturbation of the beam's
    data (seeds of the perturbation benchmark; 9 once gave a spurious Riccati bracket) its
    achieved level moves by 2e-10 (measured; the LMI conditioning stage's by 1.7e-5), its
    fastest pole stays at 1521 rad/s and cond(I - XY / gamma^2) at 1.5e3 (the LMI point's
    cond(I - XY): 1e11). Asserted: achieved within 1e-8; every single closed-loop pole within
    1e-4 (issue #10's floor) and the mean of every cluster of near-repeated poles within 1e-5
    (measured up to 2.3e-6 and 2.7e-7, and 1.2e-5 and 1.5e-6 under the second numerical
    environment, where SB10FD's round-off is larger; W_s's pole at -0.01 is a triple pole of the loop and W_T's at -600 a double one,
    which split by about a root of the perturbation whatever the controller:
    ``benchmark_perturbation.cluster_change``); and the bound as before."""
    from benchmark_perturbation import cluster_change, perturbed
    gp = generalized_plant(Reading())
    kw = dict(decay_rate=gp.decay_rate, synthesizer=Synthesizer(store=None))
    nominal = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, **kw)
    d = hinfsyn_lmi(perturbed(gp.P_hinf, seed), gp.nmeas, gp.ncon, **kw)
    for x in (nominal, d):
        assert x.info.conditioning == "central"
        assert x.info.cond_I_minus_XY < 1e5
        assert x.gamma1_bound ** 2 == pytest.approx(
            x.info.certificate.exact.upper * (1 + x.info.relax_used), rel=1e-12)
    assert d.gamma1 == pytest.approx(nominal.gamma1, rel=1e-8)
    single, cluster = cluster_change(np.linalg.eigvals(np.asarray(nominal.closed_loop.A)),
                                     np.linalg.eigvals(np.asarray(d.closed_loop.A)))
    assert single <= 1e-4 and cluster <= 1e-5, (single, cluster)


def test_sgc_h2_exact_optimum_and_optimal_controller():
    """SGC 1997's H2 problem is regular with D11 = 0, so Lemma 1's D_2c = 0 forces D_K = 0 and
    the exact optimum is the H2 Riccati solution's (paperlib.synthesis.h2exact): it matches
    the published 7.7484 to its digits, the LMI solver's own optimum lies above it, and the
    returned controller is the optimal one, reaching it (verified independently)."""
    d = h2syn_lmi(SGC_H2, 1, 1)
    ex = d.info.certificate.exact
    assert ex is not None and "D_K = 0" in ex.method
    assert ex.lower <= ex.upper <= ex.lower * (1 + 1e-9)
    assert np.sqrt(ex.upper) == pytest.approx(SGC_H2_OPT, abs=1e-4)
    assert d.info.certificate.primal >= ex.lower
    assert d.info.conditioning == "H2 optimal" and d.info.relax_used == 0.0
    assert d.gamma2 == pytest.approx(np.sqrt(ex.upper), rel=1e-8)
    assert d.gamma2_bound == pytest.approx(np.sqrt(ex.upper), rel=1e-12)


@pytest.mark.parametrize("seed", [2, 9])
def test_beam_h2_optimal_controller_is_a_function_of_the_data(seed):
    """The beam's H2 problem (D_K free: W_s(inf) n reaches z_s directly) has its exact
    optimum by a scalar search over D_K, bracketed by convexity (measured width 1.5e-8 to
    7e-8 in gamma2^2; gamma2* = 0.1341053, the LMI solver's optimum 1.8e-5 above). Under
    1e-10 perturbations the bound moved by 7.8e-9 and the poles by 3.3e-10 (single) and
    8.2e-10 (cluster means); asserted: the bracket within 1e-5 (the widest step of
    H2_DK_STEPS), bound within 1e-7, poles within 1e-6, achieved within 1e-6 (the achieved
    H2 norm of this ill-conditioned realization is computed to about 1e-7). With the smallest
    step alone, seed 9 under the second numerical environment found no bracket (evaluation
    noise) and the design fell back to the LMI conditioning stage."""
    from benchmark_perturbation import cluster_change, perturbed
    gp = generalized_plant(Reading())
    kw = dict(h2_strictly_proper=True, decay_rate=gp.decay_rate,
              synthesizer=Synthesizer(store=None))
    nominal = h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon, **kw)
    d = h2syn_lmi(perturbed(gp.P_h2, seed), gp.nmeas, gp.ncon, **kw)
    for x in (nominal, d):
        ex = x.info.certificate.exact
        assert x.info.conditioning == "H2 optimal"
        assert ex.lower <= ex.upper <= ex.lower * (1 + 1e-5)
        assert x.info.certificate.primal >= ex.lower
    assert d.gamma2_bound == pytest.approx(nominal.gamma2_bound, rel=1e-7)
    assert d.gamma2 == pytest.approx(nominal.gamma2, rel=1e-6)
    single, cluster = cluster_change(np.linalg.eigvals(np.asarray(nominal.closed_loop.A)),
                                     np.linalg.eigvals(np.asarray(d.closed_loop.A)))
    assert single <= 1e-6 and cluster <= 1e-6, (single, cluster)
