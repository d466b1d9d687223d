"""The certified lower bound by a rational multiplier (paperlib.synthesis.multiplier).

Independent references: the SGC 1997 Example 7 H2 optimum (7.7484, published), python-control's
``h2syn`` (SLICOT Riccati solver) on a regular plant, the gridded Wiener-Hopf H2 value of the
Youla module (a different computation: spectral factorization on a grid, converging from
above), and the achieved norms of verified controllers (every lower bound must lie below
them). The property test draws random small plants and random multipliers.
"""
from __future__ import annotations

import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from paperlib.errors import NotStabilizableError, SolverError
from paperlib.norms import h2_norm, hinf_norm, is_stable
from paperlib.plant import Reading, generalized_plant
from paperlib.synthesis.multiplier import (certified_lower_bound, multiplier_basis,
                                           multiplier_h2_bound)
from paperlib.synthesis.youla import central_controller, mixed_lower_bound, youla_h2hinf
from test_synthesis import SGC_H2, SGC_H2_OPT, SGC_MIXED
from test_youla import SGC_BASIS


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def _index(P, K, nzi, nz2, weights, W=None):
    """alpha1 ||T_inf||_inf^2 + alpha2 ||T_2 (strictly proper part)||_2^2 of P.lft(K), and
    the same with ||W T_inf||_2^2 in place of ||T_inf||_inf^2."""
    cl = P.lft(K)
    assert is_stable(cl)
    Ti = ct.ss(cl.A, cl.B, cl.C[:nzi], cl.D[:nzi])
    T2 = ct.ss(cl.A, cl.B, cl.C[nzi:nzi + nz2], cl.D[nzi:nzi + nz2])
    h2 = h2_norm(T2, strictly_proper=True) ** 2 if weights[1] else 0.0
    index = weights[0] * hinf_norm(Ti) ** 2 + weights[1] * h2
    if W is None:
        return index, None
    WT = ct.series(Ti, ct.ss(*W, np.zeros((W[2].shape[0], nzi))))
    return index, weights[0] * h2_norm(WT) ** 2 + weights[1] * h2


def test_sgc_h2_optimum():
    b = multiplier_h2_bound(SGC_H2, 1, 1, 3, (0.0, 1.0))
    assert np.sqrt(b.value) == pytest.approx(SGC_H2_OPT, rel=1e-4)
    d = youla_h2hinf(SGC_H2, 1, 1, 3, SGC_BASIS, weights=(0.0, 1.0))
    assert b.value <= d.index * (1 + 1e-9)          # below a verified controller's index
    assert b.residual_control < 1e-10 and b.residual_filter < 1e-10


def test_h2_matches_python_control_on_a_regular_plant():
    """Regular plant (D12 full column rank, D21 full row rank, D11 = 0): python-control's
    h2syn controller's closed-loop H2 norm is the optimum."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4)) - 2.0 * np.eye(4)
    B1, B2 = rng.normal(size=(4, 2)), rng.normal(size=(4, 1))
    C1 = np.vstack([rng.normal(size=(1, 4)), np.zeros((1, 4))])
    C2 = rng.normal(size=(1, 4))
    D = np.block([[np.zeros((2, 2)), np.array([[0.0], [1.0]])],
                  [np.array([[0.0, 1.0]]), np.zeros((1, 1))]])
    P = ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D)
    K = ct.h2syn(P, 1, 1)
    ref = h2_norm(P.lft(K)) ** 2
    b = multiplier_h2_bound(P, 1, 1, 2, (0.0, 1.0))
    assert b.value == pytest.approx(ref, rel=1e-7)
    assert b.value <= ref * (1 + 1e-9)


def test_beam_h2_with_singular_filter_matches_the_gridded_limit():
    """The beam's filter equation is singular (w excites none of its states; rigid-body pair
    at s = 0). The gridded Wiener-Hopf value converges from above like 1/M: every grid is
    above the bound, and its Richardson limit agrees with it."""
    gp = generalized_plant(Reading())
    b = multiplier_h2_bound(gp.P, gp.nmeas, gp.ncon, gp.nz2, (0.0, 1.0), gp.h2_strictly_proper)
    grid = [mixed_lower_bound(gp.P, gp.nmeas, gp.ncon, gp.nz2, (0.0, 1.0), gp.h2_strictly_proper,
                              grid_exponent=k).value for k in (15, 16)]
    assert b.value < grid[1] < grid[0]
    assert 2 * grid[1] - grid[0] == pytest.approx(b.value, rel=5e-5)
    assert b.kept_states < b.states                   # the singular part was split off


@pytest.mark.parametrize("alpha1", [0.3, 0.6, 0.9])
def test_sgc_mixed_certified_bound_below_verified_designs(alpha1):
    from paperlib.synthesis import h2hinfsyn_lmi
    w = (alpha1, 1 - alpha1)
    d = youla_h2hinf(SGC_MIXED, 1, 1, 3, SGC_BASIS, weights=w, hinf_method="sampled")
    lb = certified_lower_bound(SGC_MIXED, 1, 1, 3, w, design=d, iterations=20)
    common = h2hinfsyn_lmi(SGC_MIXED, 1, 1, nz2=3, weights=w)
    assert lb.value <= d.index
    assert lb.value <= _index(SGC_MIXED, common.K, 2, 3, w)[0]
    # any multiplier bound is at least alpha2 times the H2 optimum (the W term is >= 0),
    # and the fitted one adds most of alpha1 gamma1^2 to it
    assert lb.value >= w[1] * SGC_H2_OPT ** 2
    assert lb.value > w[1] * SGC_H2_OPT ** 2 + 0.5 * w[0] * 9.5081 ** 2
    assert lb.multiplier_norm == pytest.approx(1.0, rel=1e-3)


def test_beam_certified_bound_below_youla_design():
    gp = generalized_plant(Reading())
    from paperlib.synthesis.youla import log_spaced_poles, orthonormal_basis
    b = orthonormal_basis(log_spaced_poles(6, 1e-3, 1e3))
    w = (0.6, 0.4)
    cc = central_controller(gp.P, gp.nmeas, gp.ncon)
    d = youla_h2hinf(gp.P, gp.nmeas, gp.ncon, gp.nz2, b, weights=w, central=cc,
                     h2_strictly_proper=gp.h2_strictly_proper, hinf_method="sampled",
                     samples_per_decade=8)
    lb = certified_lower_bound(gp.P, gp.nmeas, gp.ncon, gp.nz2, w, gp.h2_strictly_proper,
                               design=d, central=cc, iterations=15)
    h2 = multiplier_h2_bound(gp.P, gp.nmeas, gp.ncon, gp.nz2, (0.0, 1.0), gp.h2_strictly_proper)
    assert w[1] * h2.value < lb.value <= d.index
    # within 1 % of the gridded dual's Richardson estimate (measured: 0.12 % below it; the
    # dual starts from this 6-function design, 6 % above the index of the 32-function one)
    est = mixed_lower_bound(gp.P, gp.nmeas, gp.ncon, gp.nz2, w, gp.h2_strictly_proper,
                            design=d, grid_exponent=15, central=cc).extrapolated
    assert 0.99 * est < lb.value < est


def _random_plant(seed: int):
    """Random stable-ish plant: 3 states, w of 2, z_inf of 1 row, z_2 of 2 rows (the second
    the control weight: D12 full column rank), one y with D21 full row rank."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(3, 3))
    A = A - (max(np.linalg.eigvals(A).real) + rng.uniform(-0.5, 1.0)) * np.eye(3)
    B1, B2 = rng.normal(size=(3, 2)), rng.normal(size=(3, 1))
    C1 = np.vstack([rng.normal(size=(2, 3)), np.zeros((1, 3))])
    D12 = np.array([[rng.normal()], [rng.normal()], [rng.uniform(0.1, 2.0)]])
    D11 = np.vstack([rng.normal(size=(1, 2)), rng.normal(size=(1, 2)), np.zeros((1, 2))])
    C2, D21 = rng.normal(size=(1, 3)), np.array([[rng.normal(), rng.uniform(0.1, 2.0)]])
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                 np.block([[D11, D12], [D21, np.zeros((1, 1))]]))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), alpha1=st.floats(0.05, 0.95))
def test_random_multiplier_bound_never_exceeds_a_verified_index(seed, alpha1):
    """Weak duality and the infimum, separately: for a random W with ||W||_2 = 1 and a
    stabilizing K (the central controller), index(K) >= alpha1 ||W T_inf||_2^2 + alpha2
    ||T_2||_2^2 >= the bound."""
    P = _random_plant(seed)
    w = (alpha1, 1 - alpha1)
    rng = np.random.default_rng(seed + 1)
    A, B = multiplier_basis([rng.uniform(0.1, 10.0)], [complex(-rng.uniform(0.1, 2.0),
                                                                rng.uniform(0.5, 10.0))])
    C = rng.normal(size=(2, 3))
    G = sla.solve_continuous_lyapunov(A, -B @ B.T)
    BW = B @ rng.normal(size=(1, 1))
    AW, CW = A, C
    GW = sla.solve_continuous_lyapunov(AW, -BW @ BW.T)
    CW = CW / np.sqrt(np.trace(CW @ GW @ CW.T))
    assert G.shape == (3, 3)
    try:
        cc = central_controller(P, 1, 1)
    except NotStabilizableError:
        return
    K = cc.J.lft(ct.ss([], [], [], [[0.0]]))
    K = ct.ss(K.A, K.B, K.C, K.D)
    index, dual = _index(P, K, 1, 2, w, (AW, BW, CW))
    try:
        b = multiplier_h2_bound(P, 1, 1, 2, w, True, (AW, BW, CW))
    except SolverError:
        return
    assert dual <= index * (1 + 1e-9)
    assert b.value <= dual * (1 + 1e-8)


@pytest.mark.parametrize("seed", [1, 2])
def test_random_plant_certified_bound_below_youla(seed):
    P = _random_plant(seed)
    w = (0.5, 0.5)
    d = youla_h2hinf(P, 1, 1, 2, SGC_BASIS, weights=w, h2_strictly_proper=True,
                     hinf_method="sampled")
    lb = certified_lower_bound(P, 1, 1, 2, w, True, design=d, iterations=10)
    assert lb.value <= d.index


@pytest.mark.parametrize("kwargs, name", [
    (dict(weights=(1.0, 0.0)), "weights"),
    (dict(weights=(0.0, 1.0)), "weights"),
    (dict(pairs=-1), "pairs"),
    (dict(pairs=0, reals=0), "pairs"),
    (dict(span=1.5), "span"),
    (dict(grid_exponent=30), "grid_exponent"),
    (dict(band_edge=-1.0), "band_edge"),
])
def test_bad_input_names_parameter(kwargs, name):
    args = dict(P=SGC_MIXED, nmeas=1, ncon=1, nz2=3, weights=(0.5, 0.5))
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        certified_lower_bound(**args)


def test_bad_multiplier_basis_and_singular_problem():
    with pytest.raises(ValueError, match=r"pair_poles\[0\]"):
        multiplier_basis([1.0], [complex(1.0, 2.0)])
    with pytest.raises(ValueError, match=r"real_poles\[0\]"):
        multiplier_basis([-1.0], [])
    with pytest.raises(ValueError, match="weights"):
        multiplier_h2_bound(SGC_MIXED, 1, 1, 3, (1.0, 0.0))
