"""Properties of the LMI engine that do not depend on one plant: units, certificates, records.

Independent references: exact scaling laws of the H-inf and H2 norms (inputs, outputs,
states, time), the SGC 1997 Example 7 optima, and SLICOT's Riccati gamma iteration.
"""
from __future__ import annotations

import dataclasses
import warnings

import control as ct
import numpy as np
import pytest

from paperlib.plant import Reading, generalized_plant
from paperlib.synthesis import (Certificate, Design, SolverError, SynthesisInfo,
                                SynthesisOptions, Synthesizer, h2hinfsyn_lmi, h2syn_lmi,
                                hinfsyn_lmi)
from test_synthesis import (SGC_H2, SGC_H2_OPT, SGC_HINF, SGC_HINF_OPT, SGC_MIXED,
                            random_plant)

#: Scale invariance on regular random plants, measured (6 seeds, factors 1e-6..1e6 on w, z,
#: u, y, x and t): H-inf optimum within 1e-7, H2 within 8.1e-5 (states) of the exact law.
HINF_SCALE_RTOL = 1e-6
H2_SCALE_RTOL = 2e-4
#: The beam's optima are not attained (the rigid-body modes are zeros of w -> y on the
#: imaginary axis) and move with round-off: measured spread over h2_input_scale 1e-6, 1, 1e6
#: 1.1e-3 (H-inf), 3e-4 (H2), 6e-5 (mixed).
BEAM_SCALE_RTOL = 3e-3


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def _scaled(P: ct.StateSpace, cw=1.0, cz=1.0, cu=1.0, cy=1.0, cx=1.0, ctime=1.0) -> ct.StateSpace:
    """P with w, z, u, y multiplied by the factors, x = cx x' and time t = ctime t'."""
    nw, nz = P.ninputs - 1, P.noutputs - 1
    Si = np.diag([cw] * nw + [cu])
    So = np.diag([cz] * nz + [cy])
    A, B, C, D = (np.asarray(getattr(P, k)) for k in "ABCD")
    return ct.ss(A * ctime, B @ Si / cx * ctime, cx * So @ C, So @ D @ Si)


SCALINGS = {   # factor c -> (keyword, exact factor of the level gamma)
    "w": lambda c: (dict(cw=c), c, c),
    "z": lambda c: (dict(cz=c), c, c),
    "u": lambda c: (dict(cu=c), 1.0, 1.0),
    "y": lambda c: (dict(cy=c), 1.0, 1.0),
    "x": lambda c: (dict(cx=c), 1.0, 1.0),
    "t": lambda c: (dict(ctime=c), 1.0, np.sqrt(c)),   # H-inf unchanged, H2 scales sqrt(c)
}


@pytest.mark.parametrize("what", sorted(SCALINGS))
@pytest.mark.parametrize("seed", [0, 3])
@pytest.mark.parametrize("exponent", [-6, 6])
def test_scale_invariance_random(what, seed, exponent):
    """Scaling any of w, z, u, y, x, t by 1e-6 or 1e6 scales the optimum by the exact law."""
    P = random_plant(seed, 4)
    kw, f_inf, f_2 = SCALINGS[what](10.0 ** exponent)
    Ps = _scaled(P, **kw)
    for design, f, rtol in ((hinfsyn_lmi, f_inf, HINF_SCALE_RTOL),
                            (h2syn_lmi, f_2, H2_SCALE_RTOL)):
        base, d = design(P, 1, 1), design(Ps, 1, 1)
        assert d.info.certificate.primal / f ** 2 == pytest.approx(
            base.info.certificate.primal, rel=rtol)
        achieved = d.gamma1 if design is hinfsyn_lmi else d.gamma2
        ref = base.gamma1 if design is hinfsyn_lmi else base.gamma2
        assert achieved / f == pytest.approx(ref, rel=1e-2)   # another point of the same set


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_beam_input_scale(scale):
    """The beam with every exogenous input scaled (Reading(h2_input_scale)): the optimum and
    achieved levels scale by the factor. Before the normalisation of w and z, 1e-6 gave a
    verified design 137 times above the optimum and 1e6 a false InfeasibleError."""
    gp, gs = generalized_plant(Reading()), generalized_plant(Reading(h2_input_scale=scale))
    for P, Ps in ((gp.P_hinf, gs.P_hinf),):
        base, d = hinfsyn_lmi(P, gp.nmeas, gp.ncon), hinfsyn_lmi(Ps, gs.nmeas, gs.ncon)
        assert d.info.certificate.primal / scale ** 2 == pytest.approx(
            base.info.certificate.primal, rel=BEAM_SCALE_RTOL)
        assert d.gamma1 / scale == pytest.approx(base.gamma1, rel=BEAM_SCALE_RTOL)
    kw = dict(weights=(0.6, 0.4), h2_strictly_proper=True)
    base = h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, **kw)
    d = h2hinfsyn_lmi(gs.P, gs.nmeas, gs.ncon, gs.nz2, **kw)
    assert d.info.certificate.primal / scale ** 2 == pytest.approx(
        base.info.certificate.primal, rel=BEAM_SCALE_RTOL)


#: SGC 1997 Example 7, H-inf: the loop of SLICOT's Riccati controller has the H-inf norm
#: 9.5080855 (refined frequency search); the LMI optimum lies at or below it.
SGC_HINF_ACHIEVED = 9.5080855


def test_certificate_near_the_optimum():
    """SGC 1997 Example 7: the certificate's primal and dual lie within 3e-5 of the square
    of an achieved H-inf level (measured: primal 1.9e-5 above, with the margins of the
    time-scaled problem), the gap below 1e-5. The dual value is the solver's: it is not a
    rigorous lower bound (here it is above the achieved level's square by 1.9e-5)."""
    c = hinfsyn_lmi(SGC_HINF, 1, 1).info.certificate
    assert isinstance(c, Certificate)
    ref = SGC_HINF_ACHIEVED ** 2
    assert ref * (1 - 1e-9) <= c.primal <= ref * (1 + 3e-5)
    assert c.dual == pytest.approx(ref, rel=3e-5)
    assert 0 <= c.gap < 1e-5
    assert np.sqrt(c.primal) == pytest.approx(SGC_HINF_OPT, abs=1e-4)
    c2 = h2syn_lmi(SGC_H2, 1, 1).info.certificate
    assert np.sqrt(c2.primal) == pytest.approx(SGC_H2_OPT, abs=1e-4)


def test_certificate_below_riccati_level():
    """Random regular plant: the dual value is no larger than the square of SLICOT's optimal
    level (gamma iteration, accurate to 1e-3), and the primal no smaller than the dual."""
    from test_synthesis import RICCATI_GAMMA_RTOL
    P = random_plant(0, 4)
    _, _, level, _ = ct.hinfsyn(P, 1, 1)
    c = hinfsyn_lmi(P, 1, 1).info.certificate
    assert c.dual <= (level * (1 + RICCATI_GAMMA_RTOL)) ** 2
    assert c.primal >= c.dual * (1 - 1e-9)


def test_dual_defect_of_the_beam_designs_is_small():
    """The certificate's dual defect (r'x at the solver's own primal point, relative to the
    objective) on the beam's H-inf, H2 and mixed designs: measured 3.6e-6, 1.6e-6, 6.4e-7,
    and 1.2e-5 for H-inf under the second numerical environment; asserted below 1e-4, thirty
    times under the refusal threshold."""
    gp = generalized_plant(Reading())
    kw = dict(decay_rate=gp.decay_rate)
    designs = (hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, **kw),
               h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon, h2_strictly_proper=True, **kw),
               h2hinfsyn_lmi(gp.P, gp.nmeas, gp.ncon, gp.nz2, weights=(0.6, 0.4),
                             h2_strictly_proper=True, **kw))
    for d in designs:
        assert 0.0 <= d.info.certificate.dual_defect < 1e-4


def test_inconsistent_certificate_is_refused():
    """COMPleib's FS, H2: before the dual-defect check the engine returned a verified design
    2.65 % above the library's verified reference (17240 against 16795) as optimal; its dual
    defect is 0.08-0.11 (both numerical environments). It is refused
    with a typed error instead."""
    from tests.benchlib import load_plants
    plant = load_plants()["FS"]
    with pytest.raises(SolverError, match="certificate is inconsistent") as err:
        h2syn_lmi(plant.statespace(), plant.ny, plant.nu)
    assert err.value.status == "inconsistent_certificate"


def test_resolve_scope_and_monotonicity():
    """By default single-channel problems without an exact optimum (COMPleib's AC7 and ROC2
    H-inf: tests/test_benchlib.py) and mixed problems that are conditioned or have an
    explicit H2 Lyapunov LMI (SGC's mixed problem, and at lyapunov_scale 0.5 also without
    the conditioning stage) are re-solved; SGC's regular H-inf and H2 problems (exact
    optima) and its unconditioned mixed problem at scale 1 (a sweep point) are not. Every
    re-solve is recorded, the kept objective is the lowest seen, the passes stop after the
    first gain below RESOLVE_MIN_GAIN, and the certificate's dual is the lowest of all
    solves (never above the first solve's)."""
    from paperlib.synthesis.options import RESOLVE_MIN_GAIN
    h2 = h2syn_lmi(SGC_H2, 1, 1)
    assert h2.info.certificate.exact is not None and h2.info.resolve_changes == ()
    hinf = hinfsyn_lmi(SGC_HINF, 1, 1)
    assert hinf.info.certificate.exact is not None and hinf.info.resolve_changes == ()
    assert h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, condition=False).info.resolve_changes == ()
    assert h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3).info.resolve_changes != ()
    once = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, lyapunov_scale=0.5, resolve_passes=0)
    assert once.info.resolve_changes == ()
    mixed = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, lyapunov_scale=0.5)
    changes = mixed.info.resolve_changes
    assert 1 <= len(changes) <= 3
    assert all(c <= -RESOLVE_MIN_GAIN for c in changes[:-1])
    lowest = once.info.certificate.primal * (1 + min(min(changes), 0.0))
    cert = mixed.info.certificate
    assert cert.primal == pytest.approx(lowest, rel=1e-12)
    assert cert.dual <= once.info.certificate.dual
    assert cert.gap == pytest.approx((cert.primal - cert.dual) / cert.primal, rel=1e-12)
    # without the conditioning stage the design is the re-solve's optimum itself: its bounds
    # give the certificate's (lowest) primal
    raw = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, lyapunov_scale=0.5, weights=(0.5, 0.5),
                        condition=False)
    assert raw.info.resolve_changes and min(raw.info.resolve_changes) < -1e-7   # measured -2e-7
    index = 0.5 * raw.gamma1_bound ** 2 + 0.5 * raw.gamma2_bound ** 2
    assert index == pytest.approx(raw.info.certificate.primal, rel=1e-9)


def test_mixed_optimum_below_one_does_not_depend_on_the_path():
    """The beam's mixed problem at lyapunov_scale 0.5 (weights (0.6, 0.4), the reading's
    decay-rate floor), where the H2 Lyapunov LMI is not implied. Before the default probe at
    max(alpha, 1) and the mixed re-solves, the design stopped 2.5e-3 above the objective
    that another path reaches, with a dual claiming a gap of 5e-7. Against two other paths
    (its own probe at 0.5 re-solved, and solver_tol 1e-10), the default objective is within
    1e-5 of the lowest, and so is its dual, which is the solver's claim, not a rigorous bound
    (measured: the default is the lowest, its dual 4.9e-7 below it; under the second
    numerical environment the solver_tol 1e-10 path went 6.6e-6 lower, 6.1e-6 below the
    default's dual)."""
    gp = generalized_plant(Reading())
    kw = dict(weights=(0.6, 0.4), lyapunov_scale=0.5, decay_rate=gp.decay_rate,
              h2_strictly_proper=gp.h2_strictly_proper)
    args = (gp.P, gp.nmeas, gp.ncon, gp.nz2)
    default = h2hinfsyn_lmi(*args, **kw).info.certificate
    others = [h2hinfsyn_lmi(*args, probe_lyapunov_scale=0.5, **kw).info.certificate,
              h2hinfsyn_lmi(*args, solver_tol=1e-10, **kw).info.certificate]
    lowest = min(c.primal for c in [default, *others])
    assert default.primal <= lowest * (1 + 1e-5)
    assert default.dual <= lowest * (1 + 1e-5)


def test_dual_contradicted_by_the_verified_loop_is_flagged():
    """Single-channel LMIs are exact, so a verified level below the certificate's dual
    contradicts it. COMPleib's AC12 (H-inf): dual 0.097 in gamma^2, the design's own loop
    0.064 (the library's reference controller reaches 6.5e-4): flagged. The beam's H-inf
    design (dual 4e-4 above its shifted loop's level; measured against the exact optimum in
    notebook 03) and its H2 design (its optimal controller reaches the exact optimum, 3.5e-5
    below the dual): flagged. SGC 1997's regular H-inf problem: its loop lies above its
    dual, the exact optimum (the Riccati controller's level) 1.3e-5 below it: flagged; the
    mixed problem is never checked."""
    from tests.benchlib import load_plants
    plant = load_plants()["AC12"]
    ac12 = hinfsyn_lmi(plant.statespace(), plant.ny, plant.nu).info.certificate
    assert ac12.contradicted_by is not None and ac12.contradicted_by < 0.8 * ac12.dual
    sgc = hinfsyn_lmi(SGC_HINF, 1, 1).info.certificate   # its dual 1.3e-5 above the exact optimum
    assert sgc.contradicted_by == sgc.exact.upper < sgc.dual * (1 - 1e-5)
    gp = generalized_plant(Reading())
    beam = hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon, decay_rate=gp.decay_rate)
    cert = beam.info.certificate
    assert cert.contradicted_by is not None
    assert cert.exact.lower <= cert.contradicted_by < cert.dual * (1 - 1e-4)
    assert "dual contradicted" in beam.summary()
    h2 = h2syn_lmi(gp.P_h2, gp.nmeas, gp.ncon, h2_strictly_proper=True, decay_rate=gp.decay_rate)
    c2 = h2.info.certificate    # the H2 optimal controller reaches the exact optimum, 3.5e-5 below the dual
    assert c2.contradicted_by == pytest.approx(c2.exact.upper, rel=1e-6)   # norm to ~1e-7
    assert c2.contradicted_by < c2.dual * (1 - 1e-5)
    assert h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3).info.certificate.contradicted_by is None


def test_defect_threshold_follows_the_requested_accuracy():
    """A defect of 5e-3 (the LMI-Toolbox emulation's mixed beam design under the second
    environment) is refused at tolerance 1e-8 and accepted at the emulation's 1e-2."""
    from paperlib.synthesis.solver import SolveResult, _defect_check
    res = SolveResult("optimal", 20, 0.1, 1.0, 1.0, 1e-9, 1e-9, dual_defect=5e-3)
    with pytest.raises(SolverError, match="inconsistent"):
        _defect_check(res, 1e-8)
    _defect_check(res, 1e-2)
    _defect_check(dataclasses.replace(res, dual_defect=None), 1e-8)   # maximisations


def test_nonbinding_cap_is_the_free_design():
    """hinf_max far above the optimum: the same design as without a cap (weight 1e-6 on
    gamma1^2). A cap of 1e6 once made the beam's design fail verification after 28 s."""
    capped = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, hinf_max=1e6)
    free = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(1e-6, 1 - 1e-6))
    # the two objectives differ by 1e-6 relative, and each primal lies within its claimed gap
    # of the optimum (gaps 3.7e-4 and 5.4e-4 here: SGC's mixed problem stops there even at
    # solver_tol 1e-8); measured apart by 9e-6 with one probe and 2e-4 with another
    c1, c2 = capped.info.certificate, free.info.certificate
    assert c1.primal == pytest.approx(c2.primal, rel=max(c1.gap, c2.gap) + 1e-6)
    assert capped.gamma2 == pytest.approx(free.gamma2, rel=1e-2)
    assert capped.gamma1 <= 1e6


def test_options_object_and_overrides():
    """``options=SynthesisOptions(...)`` and keyword options give the same design; keywords
    override the object's fields; a wrong type or field is a TypeError before any work."""
    a = hinfsyn_lmi(SGC_HINF, 1, 1, options=SynthesisOptions(relax=1e-2))
    b = hinfsyn_lmi(SGC_HINF, 1, 1, relax=1e-2)
    c = hinfsyn_lmi(SGC_HINF, 1, 1, options=SynthesisOptions(relax=0.5), relax=1e-2)
    for d in (b, c):
        assert np.array_equal(a.K.A, d.K.A) and np.array_equal(a.K.D, d.K.D)
    with pytest.raises(TypeError, match="SynthesisOptions"):
        hinfsyn_lmi(SGC_HINF, 1, 1, options={"relax": 1e-2})
    with pytest.raises(TypeError, match="unknown synthesis option"):
        hinfsyn_lmi(SGC_HINF, 1, 1, relx=1e-2)
    with pytest.raises(TypeError, match="Synthesizer"):
        hinfsyn_lmi(SGC_HINF, 1, 1, synthesizer=object())


def test_info_is_a_typed_record():
    """The design carries a SynthesisInfo (no free-form dictionary): a misspelt field is an
    AttributeError, not a silently missing key."""
    d = h2syn_lmi(SGC_H2, 1, 1, riccati_controller=False)
    assert isinstance(d, Design) and isinstance(d.info, SynthesisInfo)
    assert d.info.conditioning in ("fixed X", "X and Y", None)
    assert d.info.cond_I_minus_XY >= 1.0
    optimal = h2syn_lmi(SGC_H2, 1, 1)     # the H2 optimal controller: no I - XY inverted
    assert optimal.info.conditioning == "H2 optimal" and optimal.info.cond_I_minus_XY is None
    assert not hasattr(d, "diagnostics")
    with pytest.raises(AttributeError):
        d.info.conditoning   # noqa: B018


def test_synthesizer_shares_compiled_problems():
    """One synthesizer compiles a structure once for a series of designs."""
    owner = Synthesizer()
    hinfsyn_lmi(SGC_HINF, 1, 1, synthesizer=owner)
    n_problems = len(owner._problems)
    hinfsyn_lmi(SGC_HINF * 2.0, 1, 1, synthesizer=owner)
    assert len(owner._problems) == n_problems


def test_transfer_function_plant():
    """A transfer-function plant is realized minimally: SGC's H-inf plant given as a transfer
    function has the optimum of its state-space form."""
    d_tf = hinfsyn_lmi(ct.tf(SGC_HINF), 1, 1)
    d_ss = hinfsyn_lmi(SGC_HINF, 1, 1)
    assert d_tf.info.scaling.states_minimal == SGC_HINF.nstates
    # another realization: the solver stops elsewhere, by 2.1e-6 on one machine and 1.09e-5
    # on another (measured; the engine issue: the optimum is not converged to 1e-5 yet, and
    # the two certificates' [dual, primal] intervals did not even overlap there)
    assert d_tf.info.certificate.primal == pytest.approx(d_ss.info.certificate.primal, rel=3e-5)


def test_undamped_plant_error_names_the_poles():
    """zeta = 0 (undamped flexible modes): Clarabel fails; the error names the stage, the
    settings tried and the undamped poles instead of an opaque 'Clarabel failed'."""
    gp = generalized_plant(Reading(zeta=0.0))
    with pytest.raises(SolverError) as info:
        hinfsyn_lmi(gp.P_hinf, gp.nmeas, gp.ncon)
    msg = str(info.value)
    assert "optimisation stage" in msg and "undamped poles" in msg and "36.41j" in msg
    # which failure Clarabel reports differs between machines: "solver_error" where this was
    # written, "optimal_inaccurate" (refused by the engine's status check) on another
    assert info.value.status in ("solver_error", "optimal_inaccurate"), info.value.status


def test_uncapped_lmis_are_never_called_infeasible():
    """Without a cap the level is free, so the LMIs of a stabilizable plant are feasible.
    COMPleib's FS (H-inf optimum about 7.8e4, D21 = 0) was declared infeasible by Clarabel
    in 10 iterations under every normalisation; the probe now retries with z scaled down.
    The optimum is within 0.1 % of the verified SLICOT reference 77918.6, and the controller
    within that plus the conditioning stage's relaxation (gamma^2 may rise by ``relax`` =
    0.2 %, gamma by 0.1 %; measured +0.12 % with the stage solved to 1e-9)."""
    from tests import benchlib
    plant = benchlib.load_plants()["FS"]
    d = hinfsyn_lmi(plant.statespace(), plant.ny, plant.nu)
    assert np.sqrt(d.info.certificate.primal) == pytest.approx(77918.6, rel=1e-3)
    assert d.gamma1 == pytest.approx(77918.6, rel=1e-3 + d.info.relax_used / 2)


def test_retry_ladder_skips_a_regularization_above_its_tolerance():
    """After a failed solve at (1e-8, 1e-8) the engine retried at (1e-8, 1e-6), which never
    succeeded in a whole reproduce (a regularized KKT system cannot meet a tolerance below
    its regularization); every other pair is still tried, in order, and the last error names
    them all."""
    from paperlib.synthesis import solver
    from paperlib.synthesis.options import SynthesisOptions

    assert solver._retry_settings(SynthesisOptions()) == [
        (1e-8, 1e-8), (1e-6, 1e-8), (1e-6, 1e-6), (1e-5, 1e-8), (1e-5, 1e-6)]
    # the caller's own pair is kept even when its regularization is above its tolerance
    assert solver._retry_settings(SynthesisOptions(static_regularization=1e-6))[0] == (1e-8, 1e-6)
    tried = []

    class Failing:
        def solve(self, values, opts):
            tried.append((opts.solver_tol, opts.static_regularization, values["eps"]))
            raise SolverError("Clarabel stopped", status="solver_error")

    with pytest.raises(SolverError, match=r"all 5 solver settings.*\(1e-05, 1e-06\)") as err:
        solver._solve_with_retries(Failing(), {}, SynthesisOptions(), "optimisation")
    assert err.value.status == "solver_error"
    assert [t[:2] for t in tried] == solver._retry_settings(SynthesisOptions())
    assert [t[2] for t in tried] == [10 * t[0] for t in tried]   # margin follows the tolerance
