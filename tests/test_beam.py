"""Tests of paperlib.beam (section 2, eq. 1-17, Table 1) against closed-form values and an FEM.

The finite-element reference (:mod:`paperlib.fem`, Hermite cubic elements) is itself checked
here against closed-form facts (cantilever roots, static tip stiffness, total mass), so that
the modal-vs-FEM comparisons are tests that fail if the modal model is wrong; the "printed"
characteristic equation of the paper is shown to fail them.
"""
from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from paperlib.beam import (
    FORMS,
    BeamParams,
    M_rf,
    characteristic_roots,
    clamped_mass_frequencies,
    modal_model,
    mode_shapes,
    plant,
)
from paperlib.fem import fem_frequencies, fem_matrices

#: Roots of the cantilever equation 1 + cos b cosh b = 0 (m = 0), to 8 decimals.
CANTILEVER_ROOTS = np.array([1.87510407, 4.69409113, 7.85475744, 10.99554073])
TIP_MASSES = [0.0, 0.1, 0.25, 0.5]  # Table 1 range of the payload [kg]
#: Required agreement modal vs FEM (the brief's 0.5 %), and what is actually achieved.
REQUIRED_RTOL = 5e-3
ACHIEVED_RTOL = 1e-5


def free_base_frequencies(params: BeamParams, n_modes: int) -> np.ndarray:
    """Undamped eigenfrequencies of the eq. (16) model, rigid-body mode included [rad/s]."""
    mass, _, stiffness = modal_model(params, n_modes)
    eigenvalues = scipy.linalg.eigh(stiffness, mass, eigvals_only=True)
    return np.sqrt(np.clip(eigenvalues, 0.0, None))


# --------------------------------------------------------------------------- BeamParams


def test_defaults_are_table_1():
    p = BeamParams()
    assert (p.E, p.h, p.b, p.L, p.rho, p.M, p.m, p.zeta) == (
        71.7e9, 2.3e-3, 39.8e-3, 0.3, 0.2563, 2.7, 0.0, 0.005)


def test_flexural_rigidity():
    # 71.7e9 * 0.0398 * 0.0023^3 / 12, computed by hand: 2.89337 N m^2
    assert BeamParams().EI == pytest.approx(2.8933734, rel=1e-7)


def test_params_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        BeamParams().m = 0.1  # type: ignore[misc]


FIELDS = ["E", "h", "b", "L", "rho", "M", "m", "zeta"]
OUT_OF_RANGE = {"E": [0.0, -1.0], "h": [0.0, -1e-3], "b": [0.0, -1e-3], "L": [0.0, -0.3],
                "rho": [0.0, -0.1], "M": [0.0, -2.7], "m": [-0.1, -1e-12],
                "zeta": [-0.01, 1.0, 1.5]}


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_rejected(field, value):
    with pytest.raises(ValueError, match=rf"BeamParams\.{field} = .* out of range: allowed"):
        BeamParams(**{field: value})


@pytest.mark.parametrize("field,value",
                         [(f, v) for f, values in OUT_OF_RANGE.items() for v in values])
def test_out_of_range_rejected(field, value):
    with pytest.raises(ValueError, match=rf"BeamParams\.{field} = .* out of range: allowed {field}|"
                                         rf"BeamParams\.{field} = .* out of range: allowed 0 <="):
        BeamParams(**{field: value})


def test_error_message_names_field_value_and_range():
    with pytest.raises(ValueError) as info:
        BeamParams(m=-0.1)
    assert str(info.value) == "BeamParams.m = -0.1 is out of range: allowed m >= 0 [kg]"
    with pytest.raises(ValueError, match=r"allowed 0 <= zeta < 1"):
        BeamParams(zeta=1.0)


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize("value", [True, "1.0", None])
def test_non_numbers_rejected(field, value):
    with pytest.raises(TypeError, match=rf"BeamParams\.{field} = .* not a real number"):
        BeamParams(**{field: value})


def test_boundary_values_accepted():
    BeamParams(m=0.0, zeta=0.0)
    BeamParams(m=0.5, zeta=0.999, M=1, E=70e9)  # ints are numbers too


# ------------------------------------------------------------------- argument validation


@pytest.mark.parametrize("func", [characteristic_roots, clamped_mass_frequencies, mode_shapes,
                                  M_rf, modal_model, plant])
def test_form_validated(func):
    with pytest.raises(ValueError, match=r"form = 'Printed' is not allowed: expected one of"):
        func(BeamParams(), 2, form="Printed")


@pytest.mark.parametrize("func", [characteristic_roots, clamped_mass_frequencies, mode_shapes,
                                  M_rf, modal_model, plant])
@pytest.mark.parametrize("n_modes", [0, -1, 1.5, True, "2", None])
def test_n_modes_validated(func, n_modes):
    with pytest.raises(ValueError, match=r"n_modes = .* expected an integer >= 1"):
        func(BeamParams(), n_modes)


def test_forms():
    assert FORMS == ("corrected", "printed")


# ----------------------------------------------------------------- FEM reference checks


def test_fem_cantilever_roots():
    p = BeamParams()
    beta = np.sqrt(fem_frequencies(p, 4) / p.frequency_scale)
    np.testing.assert_allclose(beta, CANTILEVER_ROOTS, rtol=1e-6)


def test_fem_static_tip_stiffness_and_mass():
    p = BeamParams(m=0.5)
    stiffness, mass = fem_matrices(p, 20, "clamped")
    tip = stiffness.shape[0] - 2
    flexibility = np.linalg.solve(stiffness, np.eye(stiffness.shape[0]))[tip, tip]
    assert 1.0 / flexibility == pytest.approx(3.0 * p.EI / p.L**3, rel=1e-10)
    _, mass_free = fem_matrices(p, 20, "free")
    rigid = np.zeros(mass_free.shape[0])
    rigid[0] = 1.0  # base translation y (its slope is constrained)
    rigid[1::2] = 1.0  # translations of nodes 1..n, slopes zero
    assert rigid @ mass_free @ rigid == pytest.approx(p.M + p.m + p.rho * p.L, rel=1e-12)


def test_fem_free_base_tends_to_clamped_for_heavy_base():
    p = BeamParams(m=0.25, M=1e9)
    np.testing.assert_allclose(fem_frequencies(p, 3, base="free"), fem_frequencies(p, 3),
                               rtol=1e-7)


def test_fem_converged():
    p = BeamParams(m=0.5)
    np.testing.assert_allclose(fem_frequencies(p, 4, 50), fem_frequencies(p, 4, 100), rtol=2e-6)


# ------------------------------------------------------------ characteristic equation


@pytest.mark.parametrize("form", FORMS)
def test_roots_without_tip_mass_are_cantilever_roots(form):
    np.testing.assert_allclose(characteristic_roots(BeamParams(), 4, form), CANTILEVER_ROOTS,
                               atol=5e-9)


def test_exactly_n_roots_increasing():
    for n in (1, 3, 12):
        beta = characteristic_roots(BeamParams(m=0.5), n)
        assert beta.shape == (n,) and np.all(np.diff(beta) > 2.0)


@settings(max_examples=30, deadline=None)
@given(mu=st.floats(0.0, 20.0), form=st.sampled_from(FORMS))
def test_roots_solve_the_equation_and_fall_with_mass(mu, form):
    p = BeamParams(m=mu * 0.2563 * 0.3)
    beta = characteristic_roots(p, 5, form)
    factor = mu * beta if form == "corrected" else mu
    residual = (1 + np.cos(beta) * np.cosh(beta)
                + factor * (np.cos(beta) * np.sinh(beta) - np.sin(beta) * np.cosh(beta)))
    np.testing.assert_allclose(residual / np.cosh(beta), 0.0, atol=1e-10)
    assert np.all(beta[:4] <= CANTILEVER_ROOTS + 1e-8)  # a tip mass lowers every frequency
    assert np.all(beta[1:] > np.pi * np.arange(1, 5))  # one root per interval of length pi


@pytest.mark.parametrize("m", TIP_MASSES)
def test_clamped_mass_frequencies_match_fem(m):
    p = BeamParams(m=m)
    modal, fem = clamped_mass_frequencies(p, 4), fem_frequencies(p, 4)
    error = np.abs(modal / fem - 1.0)
    assert np.all(error < REQUIRED_RTOL)
    assert np.all(error < ACHIEVED_RTOL), error  # actual: <= 2e-6 (FEM discretisation, mode 4)


@pytest.mark.parametrize("m", [0.1, 0.25, 0.5])
def test_printed_equation_disagrees_with_fem(m):
    p = BeamParams(m=m)
    printed, fem = clamped_mass_frequencies(p, 3, "printed"), fem_frequencies(p, 3)
    # actual max errors: 9.2 % (m = 0.1), 4.6 % (0.25), 12.1 % (0.5)
    assert np.max(np.abs(printed / fem - 1.0)) > 0.04


# ------------------------------------------------------------------------ mode shapes


@pytest.mark.parametrize("m", [0.0, 0.1, 0.5])
def test_orthogonality_relations_eq_7(m):
    p, n = BeamParams(m=m), 4
    shapes = mode_shapes(p, n)

    def gram(f):
        """Matrix of int_0^L f_i f_j dx by adaptive quadrature (integrands scaled to O(1))."""
        return np.array([[quad(lambda x: f(x)[i] * f(x)[j], 0.0, p.L, limit=200,
                               epsabs=1e-12)[0] for j in range(n)] for i in range(n)])

    mass = p.rho * gram(shapes) + p.m * np.outer(shapes.tip, shapes.tip)
    np.testing.assert_allclose(mass, np.eye(n), atol=1e-10)
    stiffness = p.EI * gram(lambda x: shapes.d2(x) / shapes.omega)
    np.testing.assert_allclose(stiffness, np.eye(n), atol=1e-9)  # EI int phi_i'' phi_j'' / (w_i w_j)


@pytest.mark.parametrize("m", [0.0, 0.25, 0.5])
def test_mode_shapes_satisfy_eq_4_to_6(m):
    p = BeamParams(m=m)
    s = mode_shapes(p, 6)
    zero, tip = np.array(0.0), np.array(p.L)
    np.testing.assert_allclose(s(zero), 0.0, atol=1e-12)
    np.testing.assert_allclose(s.derivative(zero, 1), 0.0, atol=1e-9)
    scale = np.abs(s.d2(zero))
    np.testing.assert_allclose(s.d2(tip) / scale, 0.0, atol=1e-10)
    shear, inertia = p.EI * s.d3(tip), -p.m * s.omega**2 * s.tip  # eq. (6), w = phi e^{iwt}
    np.testing.assert_allclose(shear - inertia, 0.0, atol=1e-9 * np.max(np.abs(p.EI * s.d3(zero))))
    x = np.linspace(0.0, p.L, 7)
    np.testing.assert_allclose(p.EI * s.derivative(x, 4), p.rho * s.omega[:, None]**2 * s(x),
                               rtol=1e-9, atol=1e-9 * np.max(np.abs(p.rho * s.omega**2)))


def test_printed_shapes_violate_tip_shear_condition():
    p = BeamParams(m=0.25)
    s = mode_shapes(p, 2, "printed")
    shear, inertia = p.EI * s.d3(np.array(p.L)), -p.m * s.omega**2 * s.tip
    assert np.all(np.abs(shear - inertia) > 0.05 * np.abs(inertia))


def test_mode_shape_derivatives_are_consistent():
    s = mode_shapes(BeamParams(m=0.1), 3)
    x, dx = np.linspace(0.01, 0.29, 5), 1e-6
    for k in range(3):
        numeric = (s.derivative(x + dx, k) - s.derivative(x - dx, k)) / (2 * dx)
        np.testing.assert_allclose(numeric, s.derivative(x, k + 1), rtol=1e-6)


def test_mode_shapes_evaluate_arrays_and_high_modes():
    s = mode_shapes(BeamParams(m=0.5), 20)
    values = s(np.zeros((3, 2)))
    assert values.shape == (20, 3, 2)
    assert np.all(np.isfinite(s(np.linspace(0.0, 0.3, 11))))
    with pytest.raises(ValueError, match="order"):
        s.derivative(np.array(0.1), 5)


@pytest.mark.parametrize("m", [0.0, 0.25])
def test_M_rf_eq_16(m):
    p = BeamParams(m=m)
    s = mode_shapes(p, 5)
    expected = [p.rho * quad(lambda x: s(x)[j], 0.0, p.L)[0] + p.m * s.tip[j] for j in range(5)]
    np.testing.assert_allclose(M_rf(p, 5), expected, rtol=1e-10, atol=1e-13)


# ------------------------------------------------------------------------ modal model


def test_modal_model_structure():
    p = BeamParams(m=0.25)
    mass, damping, stiffness = modal_model(p, 3)
    assert mass.shape == damping.shape == stiffness.shape == (4, 4)
    assert mass[0, 0] == pytest.approx(p.M + p.m + p.rho * p.L)
    np.testing.assert_allclose(mass[0, 1:], M_rf(p, 3))
    np.testing.assert_array_equal(mass, mass.T)
    np.testing.assert_array_equal(mass[1:, 1:], np.eye(3))
    omega = clamped_mass_frequencies(p, 3)
    np.testing.assert_allclose(np.diag(stiffness), np.r_[0.0, omega**2])
    np.testing.assert_allclose(np.diag(damping), np.r_[0.0, 2 * p.zeta * omega])
    assert np.all(np.linalg.eigvalsh(mass) > 0)


@pytest.mark.parametrize("m", TIP_MASSES)
def test_free_base_frequencies_match_fem(m):
    p = BeamParams(m=m)
    modal, fem = free_base_frequencies(p, 8), fem_frequencies(p, 2, base="free")
    assert modal[0] == pytest.approx(0.0, abs=1e-6)  # rigid-body mode
    error = np.abs(modal[1:3] / fem - 1.0)
    assert np.all(error < REQUIRED_RTOL)
    assert np.all(error < ACHIEVED_RTOL), error  # actual: <= 6e-8 (n_modes = 8; n_modes = 2 gives <= 1e-6)


@pytest.mark.parametrize("m", TIP_MASSES)
def test_free_base_frequencies_converge_with_n_modes(m):
    p = BeamParams(m=m)
    fem = fem_frequencies(p, 2, base="free")
    floor = 1e-6  # accuracy of the FEM reference itself for these two modes
    previous = np.full(2, np.inf)
    for n in (1, 2, 4, 8):
        flexible = free_base_frequencies(p, n)[1:3]
        bigger = free_base_frequencies(p, 2 * n)[1:1 + flexible.size]
        assert np.all(bigger <= flexible * (1 + 1e-12))  # Rayleigh-Ritz: nested bases, from above
        error = np.abs(flexible / fem[:flexible.size] - 1.0)
        assert np.all(error <= np.maximum(previous[:flexible.size], floor))
        previous[:flexible.size] = error
    assert np.all(previous < 2 * floor)


def test_damping_scales_with_the_clamped_mass_modes():
    p = BeamParams(m=0.25)
    for n in (1, 2):
        with np.errstate(invalid="ignore"):  # zeta of the two rigid-body poles is 0/0
            wn, zeta, _ = control.damp(plant(p, n), doprint=False)
        flexible = wn > 1.0
        wn, zeta = wn[flexible], zeta[flexible]
        order = np.argsort(wn)
        clamped = np.repeat(clamped_mass_frequencies(p, n), 2)
        # C is diagonal in the clamped-mass modes: zeta_eff ~ zeta * omega_free / omega_clamped
        np.testing.assert_allclose(zeta[order] / p.zeta, wn[order] / clamped, rtol=1e-3)


# ----------------------------------------------------------------------------- plant


def test_plant_signals_and_shape():
    sys = plant(BeamParams(), 2)
    assert isinstance(sys, control.StateSpace)
    assert sys.name == "beam"
    assert sys.input_labels == ["u"]
    assert sys.output_labels == ["p_tip", "w_tip", "y_base"]
    assert sys.state_labels == ["y", "q1", "q2", "y_dot", "q1_dot", "q2_dot"]
    np.testing.assert_array_equal(sys.D, 0.0)


@pytest.mark.parametrize("m", [0.0, 0.5])
def test_plant_poles(m):
    p = BeamParams(m=m)
    poles = plant(p, 2).poles()
    rigid = poles[np.abs(poles) < 1e-6]
    assert rigid.size == 2  # double integrator of the rigid-body mode
    flexible = poles[np.abs(poles) >= 1e-6]
    assert flexible.size == 4 and np.all(flexible.real < 0)
    np.testing.assert_allclose(np.sort(np.abs(flexible))[::2], free_base_frequencies(p, 2)[1:],
                               rtol=1e-4)
    assert np.all(-flexible.real / np.abs(flexible) < 1.1 * p.zeta)


def test_output_equations():
    p = BeamParams(m=0.1)
    sys, tip = plant(p, 3), mode_shapes(p, 3).tip
    np.testing.assert_allclose(sys.C[0, :4], np.r_[1.0, tip])
    np.testing.assert_allclose(sys.C[1, :4], np.r_[0.0, tip])
    np.testing.assert_allclose(sys.C[2, :4], [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(sys.C[:, 4:], 0.0)


@pytest.mark.parametrize("m", [0.0, 0.5])
@pytest.mark.parametrize("output", ["p_tip", "y_base"])
def test_low_frequency_is_total_mass(m, output):
    p = BeamParams(m=m)
    sys = plant(p, 2)[output, "u"]
    w = 1e-3
    response = sys(1j * w)
    assert (1j * w) ** 2 * response == pytest.approx(1.0 / (p.M + p.m + p.rho * p.L), rel=1e-6)


def test_non_collocated_tip_output_is_non_minimum_phase():
    p = BeamParams(m=0.25, zeta=0.0)
    sys = plant(p, 2)
    tip_zeros = sys["p_tip", "u"].zeros()
    assert np.sum(tip_zeros.real > 1.0) == 2  # right-half-plane zeros
    np.testing.assert_allclose(np.abs(tip_zeros.imag), 0.0, atol=1e-6)
    base_zeros = sys["y_base", "u"].zeros()
    np.testing.assert_allclose(base_zeros.real, 0.0, atol=1e-6)
    # collocated: the zeros are the clamped-base (clamped-mass) frequencies and interlace
    zeros = np.sort(np.abs(base_zeros.imag))[::2]
    np.testing.assert_allclose(zeros, clamped_mass_frequencies(p, 2), rtol=1e-9)
    poles = free_base_frequencies(p, 2)
    assert poles[0] < zeros[0] < poles[1] < zeros[1] < poles[2]


def test_mode_shape_arrays_are_read_only():
    s = mode_shapes(BeamParams(), 2)
    with pytest.raises(ValueError):
        s.omega[0] = 1.0
