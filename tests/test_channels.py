"""Engine options of issue 12: a strictly proper controller (D_K = 0) and separate exogenous
inputs per channel (eq. 19-21), each against an independent reference.

References: python-control's Riccati controllers (SLICOT) on SGC 1997 Example 7, whose H2 and
central H-inf controllers are strictly proper (D11 = 0, regular plant), so the optima do not
change under D_K = 0; a scalar plant whose closed-loop feedthrough D11 + D12 D_K D21 bounds
gamma1 from below once D_K = 0; plants with duplicated or restricted input columns built by
hand, whose separate-input designs must equal shared-input designs on those plants.
"""
import warnings

import control as ct
import numpy as np
import pytest

from paperlib.errors import InfeasibleError
from paperlib.norms import h2_norm, hinf_norm, verify
from paperlib.synthesis import SynthesisOptions, h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi
from test_synthesis import (SGC_B1, SGC_B2, SGC_C1_2, SGC_C1_INF, SGC_C2, SGC_D12_2,
                            SGC_D12_INF, SGC_D21, SGC_H2, SGC_H2_OPT, SGC_HINF, SGC_HINF_OPT,
                            SGC_MIXED, check_design)


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")
        yield


def _d_is_exactly_zero(K: ct.StateSpace) -> bool:
    return bool(np.all(np.asarray(K.D) == 0.0))


# ----------------------------------------------------------------------------- D_K = 0
def test_sgc_h2_strictly_proper_equals_riccati():
    """The Riccati (LQG) H2 controller of SGC Example 7 is strictly proper: the D_K = 0 LMI
    design reaches its norm, and its D is exactly 0."""
    K_ric = ct.h2syn(SGC_H2, 1, 1)
    assert np.max(np.abs(K_ric.D)) < 1e-12
    ref = h2_norm(SGC_H2.lft(K_ric))
    assert ref == pytest.approx(SGC_H2_OPT, rel=1e-3)
    d = h2syn_lmi(SGC_H2, 1, 1, strictly_proper=True)
    check_design(SGC_H2, d)
    assert _d_is_exactly_zero(d.K)
    assert d.info.nh_fixed_zero
    assert d.gamma2 == pytest.approx(ref, rel=5e-3)
    assert d.gamma2_bound >= ref * (1 - 1e-3)


def test_sgc_hinf_strictly_proper_equals_riccati():
    """SGC's H-inf central controller (D11 = 0) is strictly proper: same infimum 9.5081."""
    d = hinfsyn_lmi(SGC_HINF, 1, 1, strictly_proper=True)
    check_design(SGC_HINF, d)
    assert _d_is_exactly_zero(d.K)
    assert d.gamma1 == pytest.approx(SGC_HINF_OPT, rel=5e-3)
    assert d.gamma1_bound >= SGC_HINF_OPT * (1 - 1e-3)


@pytest.mark.parametrize("condition", [True, False])
def test_sgc_mixed_strictly_proper(condition):
    """Mixed design with D_K = 0 (through every stage, with and without conditioning):
    exactly zero D, verified, and not below the free design's optimum."""
    free = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5), condition=condition)
    d = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5), strictly_proper=True,
                      condition=condition)
    check_design(SGC_MIXED, d, nz_inf=2, nz2=3)
    assert _d_is_exactly_zero(d.K)
    idx = lambda x: 0.5 * x.gamma1_bound ** 2 + 0.5 * x.gamma2_bound ** 2   # noqa: E731
    assert idx(d) >= idx(free) * (1 - 2e-3)


#: x' = -x + u, z = [x; 0.5 w + u], y = x + w: with D_K free, u = -0.5 y cancels the
#: feedthrough 0.5 of z_2 (then z = [-1; 0.5] x, x = -0.5 / (s + 1.5) w: gamma1 <= 0.373); with D_K = 0 the
#: closed loop keeps D_cl = [0; 0.5], so gamma1 >= 0.5 whatever the controller.
FEED = ct.ss([[-1.0]], [[0.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]])


def test_strictly_proper_keeps_the_feedthrough_floor():
    free = hinfsyn_lmi(FEED, 1, 1)
    strict = hinfsyn_lmi(FEED, 1, 1, strictly_proper=True)
    check_design(FEED, strict)
    assert free.gamma1 <= 0.38
    assert _d_is_exactly_zero(strict.K)
    assert strict.gamma1 >= 0.5 * (1 - 1e-9)
    assert strict.gamma1_bound >= 0.5 * (1 - 1e-6)
    assert strict.gamma1_bound <= 0.6      # the floor is nearly reached (high-gain loop)


def test_strictly_proper_h2_feedthrough_is_infeasible():
    """D_2c = D11_2 with D_K = 0: an H2 row with a feedthrough is infinite (typed error)."""
    with pytest.raises(InfeasibleError) as exc:
        h2syn_lmi(FEED, 1, 1, strictly_proper=True)
    assert exc.value.status == "h2_infinite"


def test_strictly_proper_option_validated():
    with pytest.raises(ValueError, match="strictly_proper"):
        SynthesisOptions(strictly_proper="yes")


# ----------------------------------------------------------------------------- w_inf / w2
def _two_inputs(B1b: np.ndarray, D21b: np.ndarray) -> ct.StateSpace:
    """SGC's mixed plant with a second exogenous input (column 1: B1b, D21b, D11 = 0)."""
    C1 = np.vstack([SGC_C1_INF, SGC_C1_2])
    D12 = np.vstack([SGC_D12_INF, SGC_D12_2])
    nz = C1.shape[0]
    B = np.hstack([SGC_B1, B1b, SGC_B2])
    D = np.block([[np.zeros((nz, 2)), D12], [SGC_D21, D21b, np.zeros((1, 1))]])
    return ct.ss(SGC_A_, B, np.vstack([C1, SGC_C2]), D)


SGC_A_ = np.asarray(SGC_MIXED.A)


def test_separate_inputs_on_duplicated_column_equal_shared_design():
    """w = [w_a, w_b] with identical columns, H-inf from w_a and H2 from w_b: the same
    problem as SGC's shared-w mixed design (the H2 Lyapunov LMI is then kept, not implied)."""
    P = _two_inputs(SGC_B1, SGC_D21)
    shared = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=(0.5, 0.5))
    sep = h2hinfsyn_lmi(P, 1, 1, nz2=3, weights=(0.5, 0.5), w_inf=[0], w2=[1])
    # the optimum (certificate, before the 0.2 % conditioning relaxation) is the same problem's
    assert sep.info.certificate.primal == pytest.approx(shared.info.certificate.primal, rel=1e-3)
    assert sep.info.nh_fixed_zero == shared.info.nh_fixed_zero   # D_2c = 0 forces Nh = 0
    # achieved norms computed per channel on its own columns, independently
    cl = P.lft(sep.K)
    g1 = hinf_norm(ct.ss(cl.A, np.asarray(cl.B)[:, [0]], np.asarray(cl.C)[:2],
                         np.asarray(cl.D)[:2, [0]]))
    g2 = h2_norm(ct.ss(cl.A, np.asarray(cl.B)[:, [1]], np.asarray(cl.C)[2:5],
                       np.asarray(cl.D)[2:5, [1]]))
    assert sep.gamma1 == pytest.approx(g1, rel=1e-6)
    assert sep.gamma2 == pytest.approx(g2, rel=1e-6)


def test_separate_inputs_limits_equal_restricted_single_designs():
    """Distinct columns (w_b drives only the measurement and the first state): with nearly
    all weight on one channel, the mixed bound tends to the single-objective optimum of the
    plant restricted by hand to that channel's rows and columns."""
    B1b, D21b = np.array([[0.5], [0.0], [0.0]]), np.array([[1.0]])
    P = _two_inputs(B1b, D21b)
    u = [2]
    P_inf = P[[0, 1, 5], [0] + u]
    P_2 = P[[2, 3, 4, 5], [1] + u]
    ref1 = hinfsyn_lmi(P_inf, 1, 1).gamma1_bound
    ref2 = h2syn_lmi(P_2, 1, 1).gamma2_bound
    d1 = h2hinfsyn_lmi(P, 1, 1, nz2=3, weights=(1 - 1e-4, 1e-4), w_inf=[0], w2=[1])
    d2 = h2hinfsyn_lmi(P, 1, 1, nz2=3, weights=(1e-4, 1 - 1e-4), w_inf=[0], w2=[1])
    for d in (d1, d2):
        v = verify(P, d.K, nz_inf=2, nz2=3, gamma1_bound=d.gamma1_bound,
                   gamma2_bound=d.gamma2_bound, w_inf=[0], w2=[1])
        assert v.ok and v.stable
        assert v.gamma1 == pytest.approx(d.gamma1, rel=1e-9)
    assert d1.gamma1_bound == pytest.approx(ref1, rel=5e-3)
    # with the weight on gamma2 the common Lyapunov matrix (eq. 33) still has to satisfy
    # the H-inf LMI's w_a part as gamma1 grows (He + Bb_a Bb_a^T < 0), so the restricted H2
    # optimum is only a lower bound; the shared-w design, whose H2 channel sees both
    # columns, is an upper bound
    shared2 = h2hinfsyn_lmi(P, 1, 1, nz2=3, weights=(1e-4, 1 - 1e-4))
    assert ref2 * (1 - 1e-3) <= d2.gamma2_bound <= shared2.gamma2_bound * (1 + 1e-3)
    # the shared-w design on the same plant sees both columns in both channels: not lower
    shared = h2hinfsyn_lmi(P, 1, 1, nz2=3, weights=(1 - 1e-4, 1e-4))
    assert shared.gamma1_bound >= d1.gamma1_bound * (1 - 1e-3)


@pytest.mark.parametrize("kw", [dict(w_inf=[2]), dict(w2=[]), dict(w2=[0, 0]), dict(w_inf="0"),
                                dict(w2=[True])])
def test_channel_columns_validated(kw):
    P = _two_inputs(SGC_B1, SGC_D21)
    name = next(iter(kw))
    with pytest.raises(ValueError, match=name):
        h2hinfsyn_lmi(P, 1, 1, nz2=3, **kw)
