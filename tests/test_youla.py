"""Youla-Kucera designs and the frequency-domain lower bound (paperlib.synthesis.youla).

Independent references: the SGC 1997 Example 7 optima (H-inf 9.5081, H2 7.7484, published
and reproduced by the engine), the engine's own single-objective designs, the H2 optimum of
the Wiener-Hopf lower bound (exact for H2 alone), and the closed loops of the returned
controllers evaluated by python-control.
"""
from __future__ import annotations

import warnings

import control as ct
import numpy as np
import pytest

from paperlib.errors import InfeasibleError, NotStabilizableError
from paperlib.norms import hinf_norm, is_stable, verify
from paperlib.plant import Reading, generalized_plant
from paperlib.synthesis import h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi
from paperlib.synthesis.youla import (YoulaBasis, basis_response, central_controller,
                                      log_spaced_poles, mixed_lower_bound, orthonormal_basis,
                                      youla_h2hinf)
from test_synthesis import SGC_H2, SGC_H2_OPT, SGC_HINF, SGC_HINF_OPT, SGC_MIXED

#: Basis of the SGC tests: 8 orthonormal functions with poles log-spaced over 0.1..100 rad/s
#: (the plant's poles are at 0.1-5 rad/s). Measured: H-inf 9.5357 (BRL and sampled),
#: 0.29 % above the optimum 9.5081; H2 7.748351, the optimum itself.
SGC_BASIS = orthonormal_basis(log_spaced_poles(8, 0.1, 100.0))
#: Convergence target of the issue: the Youla optima within 0.5 % of the engine's.
CONVERGENCE_RTOL = 5e-3


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_basis_is_orthonormal_and_response_matches_realization():
    b = orthonormal_basis([0.5, 2.0, 2.0, 30.0])
    assert np.allclose(b.A + b.A.T, -b.B @ b.B.T)          # controllability Gramian = I
    w = np.array([0.0, 0.3, 7.0, 1e3])
    direct = np.array([np.linalg.solve(1j * x * np.eye(4) - b.A, b.B)[:, 0] for x in w])
    assert np.allclose(basis_response(b, w), direct, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("method", ["brl", "sampled"])
def test_sgc_hinf_converges_to_engine_optimum(method):
    d = youla_h2hinf(SGC_HINF, 1, 1, 0, SGC_BASIS, weights=(1.0, 0.0), hinf_method=method)
    engine = hinfsyn_lmi(SGC_HINF, 1, 1)
    assert d.gamma1 == pytest.approx(SGC_HINF_OPT, rel=CONVERGENCE_RTOL)
    assert d.gamma1 == pytest.approx(engine.gamma1_bound, rel=CONVERGENCE_RTOL)
    lb = mixed_lower_bound(SGC_HINF, 1, 1, 0, (1.0, 0.0), design=d, grid_exponent=12)
    assert np.sqrt(lb.guarded) <= SGC_HINF_OPT * (1 + 1e-4) <= d.gamma1


def test_sgc_h2_reaches_optimum_and_lower_bound():
    d = youla_h2hinf(SGC_H2, 1, 1, 3, SGC_BASIS, weights=(0.0, 1.0))
    engine = h2syn_lmi(SGC_H2, 1, 1)
    assert d.gamma2 == pytest.approx(SGC_H2_OPT, rel=1e-4)
    assert d.gamma2 == pytest.approx(engine.gamma2_bound, rel=CONVERGENCE_RTOL)
    lb = mixed_lower_bound(SGC_H2, 1, 1, 3, (0.0, 1.0), grid_exponent=12)
    assert lb.guarded <= lb.value <= d.index * (1 + 1e-9)
    assert np.sqrt(lb.value) == pytest.approx(SGC_H2_OPT, rel=1e-4)
    assert lb.grid_change < 1e-6


@pytest.mark.parametrize("alpha1", [0.3, 0.6, 0.9])
def test_sgc_mixed_bracket(alpha1):
    """The lower bound is below every achieved index (Youla's and the common-Lyapunov
    engine's), and the Youla design is below the engine's common-Lyapunov bound. (On SGC the
    Youla index converges slowly with real basis poles: at alpha1 = 0.3, 132.0 with 8
    functions and 124.3 with 16, against the engine's achieved 119.1 and the bound 111.8.)"""
    w = (alpha1, 1 - alpha1)
    d = youla_h2hinf(SGC_MIXED, 1, 1, 3, SGC_BASIS, weights=w, hinf_method="sampled")
    lb = mixed_lower_bound(SGC_MIXED, 1, 1, 3, w, design=d, grid_exponent=12)
    common = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=w)
    common_achieved = w[0] * common.gamma1 ** 2 + w[1] * common.gamma2 ** 2
    common_bound = w[0] * common.gamma1_bound ** 2 + w[1] * common.gamma2_bound ** 2
    assert lb.guarded <= d.index                         # upper bound never below the lower
    assert lb.guarded <= common_achieved
    assert d.index <= common_bound
    assert lb.grid_change < 1e-3


def test_reconstructed_controller_achieves_levels():
    d = youla_h2hinf(SGC_MIXED, 1, 1, 3, SGC_BASIS, weights=(0.6, 0.4))
    assert d.controller_order <= 3 + SGC_BASIS.size
    cl = SGC_MIXED.lft(d.K)
    assert np.all(np.real(ct.poles(cl)) < 0)
    v = verify(SGC_MIXED, d.K, nz_inf=2, nz2=3, gamma1_bound=d.gamma1_bound,
               gamma2_bound=d.gamma2_bound, rtol=1e-4)
    assert v.ok
    z1 = ct.ss(cl.A, cl.B, cl.C[:2], cl.D[:2])
    assert hinf_norm(z1) <= d.gamma1_bound * (1 + 1e-4)
    assert d.index <= d.index_bound * (1 + 2e-4)


def test_beam_central_controller_needs_input_noise():
    gp = generalized_plant(Reading())
    cc = central_controller(gp.P, gp.nmeas, gp.ncon)
    loop = gp.P.lft(cc.J.lft(ct.ss([], [], [], [[0.0]])))
    assert is_stable(loop)
    with pytest.raises(NotStabilizableError):
        central_controller(gp.P, gp.nmeas, gp.ncon, input_noise=0.0)


def test_beam_youla_between_lower_bound_and_common_lyapunov():
    gp = generalized_plant(Reading())
    b = orthonormal_basis(log_spaced_poles(6, 1e-3, 1e3))
    d = youla_h2hinf(gp.P, gp.nmeas, gp.ncon, gp.nz2, b, weights=(0.6, 0.4),
                     h2_strictly_proper=gp.h2_strictly_proper, hinf_method="sampled",
                     samples_per_decade=8)
    lb = mixed_lower_bound(gp.P, gp.nmeas, gp.ncon, gp.nz2, (0.6, 0.4),
                           gp.h2_strictly_proper, design=d, grid_exponent=14)
    assert lb.guarded <= lb.extrapolated <= lb.value
    assert lb.guarded <= d.index
    assert d.index < 0.02646        # the common-Lyapunov index bound of the engine


@pytest.mark.parametrize("kwargs, name", [
    (dict(weights=(-0.1, 1.1)), "weights"),
    (dict(weights=(0.0, 0.0)), "weights"),
    (dict(nz2=9), "nz2"),
    (dict(hinf_method="grid"), "hinf_method"),
    (dict(samples_per_decade=1, hinf_method="sampled"), "samples_per_decade"),
    (dict(input_noise=-1.0), "input_noise"),
])
def test_bad_input_names_parameter(kwargs, name):
    args = dict(P=SGC_MIXED, nmeas=1, ncon=1, nz2=3, basis=SGC_BASIS)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        youla_h2hinf(**args)


def test_bad_basis_and_bound_arguments():
    with pytest.raises(ValueError, match=r"poles\[1\]"):
        orthonormal_basis([1.0, -2.0])
    with pytest.raises(ValueError, match="nmeas"):
        youla_h2hinf(SGC_MIXED, 2, 1, 3, SGC_BASIS)
    with pytest.raises(TypeError, match="basis"):
        youla_h2hinf(SGC_MIXED, 1, 1, 3, [1.0, 2.0])
    with pytest.raises(ValueError, match="grid_exponent"):
        mixed_lower_bound(SGC_MIXED, 1, 1, 3, grid_exponent=30)
    with pytest.raises(ValueError, match="low"):
        log_spaced_poles(3, 10.0, 1.0)
    assert isinstance(SGC_BASIS, YoulaBasis)


def test_h2_feedthrough_that_no_controller_cancels_is_infeasible():
    P = ct.ss(SGC_H2.A, SGC_H2.B, SGC_H2.C, SGC_H2.D + np.vstack([[[0.5, 0.0]], np.zeros((3, 2))]))
    with pytest.raises(InfeasibleError):
        youla_h2hinf(P, 1, 1, 3, SGC_BASIS, weights=(0.0, 1.0))


@pytest.mark.parametrize("method", ["brl", "sampled"])
def test_constrained_form(method):
    """min gamma2 s.t. gamma1 <= c: the constraint holds, gamma2 is not below the H2
    optimum, and a looser c gives a lower gamma2 (a larger feasible set, same basis)."""
    out = []
    for c in (11.0, 14.0):
        d = youla_h2hinf(SGC_MIXED, 1, 1, 3, SGC_BASIS, hinf_max=c, hinf_method=method)
        assert d.gamma1 <= c * (1 + 1e-4)
        assert d.gamma2 >= SGC_H2_OPT * (1 - 1e-4)
        assert d.weights == (0.0, 1.0) and d.index == pytest.approx(d.gamma2 ** 2)
        out.append(d.gamma2)
    assert out[1] <= out[0] * (1 + 1e-4)
    with pytest.raises(ValueError, match="hinf_max"):
        youla_h2hinf(SGC_MIXED, 1, 1, 3, SGC_BASIS, hinf_max=-1.0)


def test_youla_sweep_on_two_workers_equals_the_serial_sweep():
    from paperlib.sweeps import youla_sweep
    poles = tuple(log_spaced_poles(4, 0.1, 100.0))
    kw = dict(hinf_method="sampled")
    par = youla_sweep(SGC_MIXED, 1, 1, 3, [0.3, 0.7], poles, processes=2, **kw)
    ser = youla_sweep(SGC_MIXED, 1, 1, 3, [0.3, 0.7], poles, processes=1, **kw)
    assert [p.alpha1 for p in par] == [0.3, 0.7]
    assert [(p.gamma1, p.gamma2, p.index) for p in par] == \
        [(p.gamma1, p.gamma2, p.index) for p in ser]
    assert all(p.index is not None for p in par)


def test_started_youla_sweep_beside_main_process_work_equals_the_serial_sweep():
    """start_youla_sweep runs on the pool while the caller designs (notebook 08's layout):
    the same points as the serial sweep, in input order, and the same design in the caller."""
    from paperlib.sweeps import start_youla_sweep, youla_sweep
    poles = tuple(log_spaced_poles(4, 0.1, 100.0))
    kw = dict(hinf_method="sampled")
    pending = start_youla_sweep(SGC_MIXED, 1, 1, 3, [0.7, 0.3], poles, processes=2, **kw)
    beside = youla_h2hinf(SGC_MIXED, 1, 1, 3, orthonormal_basis(poles), weights=(0.5, 0.5),
                          **kw)
    par = pending.result()
    assert pending.result() is par            # a second call returns the same points
    ser = youla_sweep(SGC_MIXED, 1, 1, 3, [0.7, 0.3], poles, processes=1, **kw)
    alone = youla_h2hinf(SGC_MIXED, 1, 1, 3, orthonormal_basis(poles), weights=(0.5, 0.5),
                         **kw)
    assert [p.alpha1 for p in par] == [0.7, 0.3]
    assert [(p.gamma1, p.gamma2, p.index) for p in par] == \
        [(p.gamma1, p.gamma2, p.index) for p in ser]
    assert (beside.gamma1, beside.gamma2) == (alone.gamma1, alone.gamma2)


@pytest.mark.parametrize("kwargs, name", [(dict(alpha1_values=[0.5, 1.5]), "alpha1"),
                                          (dict(processes=0), "processes")])
def test_started_youla_sweep_rejects_bad_input_before_any_work(kwargs, name):
    from paperlib.sweeps import start_youla_sweep
    args = dict(alpha1_values=[0.5], processes=2) | kwargs
    with pytest.raises(ValueError, match=name):
        start_youla_sweep(SGC_MIXED, 1, 1, 3, poles=(1.0,), **args)
