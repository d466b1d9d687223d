"""Section-6 weights: coefficients, closed-form frequency responses, validation, coverage helpers."""
import math

import control
import numpy as np
import pytest

from paperlib import weights as w


def tf_coeffs(sys):
    """(num, den) of a SISO system, normalised so that den is monic."""
    tf = control.tf(sys)
    num = np.trim_zeros(np.asarray(tf.num[0][0], dtype=float), "f")
    den = np.trim_zeros(np.asarray(tf.den[0][0], dtype=float), "f")
    return num / den[0], den / den[0]


def mag(sys, omega):
    return np.abs(w.frequency_response(sys, np.atleast_1d(np.asarray(omega, dtype=float))))


# ---------------------------------------------------------------- coefficients (section 6)
@pytest.mark.parametrize(
    "factory, num, den",
    [
        (w.W_f, [-1.0, 100.0], [1.0, 100.0]),  # (-0.01 s + 1)/(0.01 s + 1)
        (w.T_id, [25.0], [1.0, 10.0, 25.0]),
        (w.S_id, [1.0, 10.0, 0.0], [1.0, 10.0, 25.0]),
        (w.W_r, [-2500.0 / 100, 2500.0], np.polymul([1.0, 100.0], [1.0, 10.0, 25.0])),
        (w.W_s, [0.09, 0.9, 2.25], np.polymul([1.0, 0.01], [1.0, 10.0])),
        (w.W_T, [0.5, 30.0, 432.0], [1.0, 1200.0, 360000.0]),
    ],
    ids=["W_f", "T_id", "S_id", "W_r", "W_s", "W_T"],
)
def test_transfer_function_coefficients(factory, num, den):
    got_num, got_den = tf_coeffs(factory())
    np.testing.assert_allclose(got_den, den, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got_num, num, rtol=1e-12, atol=1e-12)


def test_W_u_is_static_gain():
    sys = w.W_u()
    assert sys.nstates == 0
    assert float(sys.D[0, 0]) == pytest.approx(0.001, rel=1e-15)


@pytest.mark.parametrize("factory", [w.W_f, w.T_id, w.S_id, w.W_r, w.W_u, w.W_s, w.W_T])
def test_named_siso_statespace(factory):
    sys = factory()
    assert isinstance(sys, control.StateSpace)
    assert sys.name == factory.__name__
    assert (sys.ninputs, sys.noutputs) == (1, 1)
    renamed = factory(inputs="a", outputs="b")
    assert renamed.input_labels == ["a"] and renamed.output_labels == ["b"]
    assert "section 6" in factory.__doc__.lower() or "Section 6" in factory.__doc__


def test_default_signal_names_fit_figure_2():
    assert w.W_r().input_labels == ["w_in"] and w.W_r().output_labels == ["r"]
    assert w.W_s().output_labels == ["z_s"]
    assert w.W_u().input_labels == ["u"] and w.W_u().output_labels == ["z_u"]
    assert w.W_T().output_labels == ["z_T"]


# ---------------------------------------------------------------- closed-form responses
def W_T_closed_form(omega):
    s = 1j * np.asarray(omega, dtype=float)
    return np.abs(0.5 * (s**2 + 60 * s + 864) / (s**2 + 1200 * s + 600.0**2))


def test_W_T_magnitude_closed_form():
    omega = np.array([0.0, 600.0, 1e5])
    np.testing.assert_allclose(mag(w.W_T(), omega), W_T_closed_form(omega), rtol=1e-12)
    # DC 0.5 * 864 / 600^2, at 600 rad/s 0.5 |(600j+24)(600j+36)| / |600j+600|^2, -> 0.5
    assert mag(w.W_T(), 0.0)[0] == pytest.approx(0.5 * 864 / 360000, rel=1e-12)
    at600 = 0.5 * math.hypot(600, 24) * math.hypot(600, 36) / (2 * 600.0**2)
    assert mag(w.W_T(), 600.0)[0] == pytest.approx(at600, rel=1e-12)
    assert mag(w.W_T(), 1e5)[0] == pytest.approx(0.5, rel=1e-4)


def test_W_f_is_all_pass():
    omega = np.logspace(-3, 6, 200)
    np.testing.assert_allclose(mag(w.W_f(), omega), 1.0, rtol=1e-12)
    phase = np.angle(w.frequency_response(w.W_f(), [100.0]))[0]
    assert phase == pytest.approx(-math.pi / 2, abs=1e-12)  # -2 atan(0.01 w)


def test_dc_gains():
    assert mag(w.T_id(), 0.0)[0] == pytest.approx(1.0, rel=1e-12)
    assert mag(w.W_r(), 0.0)[0] == pytest.approx(1.0, rel=1e-12)
    assert mag(w.S_id(), 0.0)[0] == pytest.approx(0.0, abs=1e-15)
    assert mag(w.W_s(), 0.0)[0] == pytest.approx(0.09 * 25 / (0.01 * 10), rel=1e-12)  # 22.5
    assert mag(w.W_s(), 1e6)[0] == pytest.approx(0.09, rel=1e-4)


def test_W_s_is_gain_times_inverse_S_id_away_from_the_moved_pole():
    omega = np.logspace(0, 4, 50)  # |s| >> 0.01: (s + 0.01) ~ s
    ratio = mag(w.W_s(), omega) * mag(w.S_id(), omega)
    np.testing.assert_allclose(ratio, 0.09, rtol=0.011)


def test_T_id_plus_S_id_is_one():
    omega = np.logspace(-2, 3, 60)
    total = w.frequency_response(w.T_id(), omega) + w.frequency_response(w.S_id(), omega)
    np.testing.assert_allclose(total, 1.0, rtol=1e-12, atol=1e-12)


def test_parameters_change_the_weights():
    assert mag(w.W_T(gain=1.0), 1e7)[0] == pytest.approx(1.0, rel=1e-4)
    assert mag(w.W_s(gain=1.0, pole=0.1), 0.0)[0] == pytest.approx(25 / (0.1 * 10), rel=1e-12)


# ---------------------------------------------------------------- validation
def test_paper_first_W_s_with_pole_at_zero_is_rejected():
    # (s^2 + 10 s + 25) / (s (s + 10)): the paper's first choice S_id^-1
    with pytest.raises(ValueError, match=r"W_s is not stable"):
        w.W_s(pole=0.0, gain=1.0)
    with pytest.raises(ValueError, match=r"W_s is not stable"):
        w.check_weight(control.tf([1, 10, 25], [1, 10, 0]), "W_s")


def test_improper_weight_is_rejected():
    with pytest.raises(ValueError, match=r"W_bad is not proper"):
        w.check_weight(control.tf([1, 1], [1]), "W_bad")


def test_unstable_statespace_is_rejected():
    with pytest.raises(ValueError, match=r"W_x is not stable"):
        w.check_weight(control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]]), "W_x")


def test_stable_proper_weight_passes():
    sys = control.tf([1, 2], [1, 3])
    assert w.check_weight(sys, "ok") is sys


@pytest.mark.parametrize(
    "call, param",
    [
        (lambda: w.W_f(tau=0.0), "tau"),
        (lambda: w.W_f(tau=float("nan")), "tau"),
        (lambda: w.T_id(wn=-5.0), "wn"),
        (lambda: w.T_id(zeta=float("inf")), "zeta"),
        (lambda: w.W_u(gain=0.0), "gain"),
        (lambda: w.W_s(gain=-0.09), "gain"),
        (lambda: w.W_s(pole=-0.01), "pole"),
        (lambda: w.W_T(gain="0.5"), "gain"),
        (lambda: w.W_T(den=(1200.0, 0.0)), r"den\[1\]"),
        (lambda: w.W_T(num=(-60.0, 864.0)), r"num\[0\]"),
    ],
)
def test_invalid_parameters_name_parameter_and_range(call, param):
    with pytest.raises(ValueError, match=rf"{param} = .* expected a finite real number (>|>=) 0"):
        call()


# ---------------------------------------------------------------- coverage helpers
def test_multiplicative_error_closed_form():
    g_true = control.ss(control.tf([2.0], [1.0, 1.0]), inputs="u", outputs="p_tip")
    g_design = control.ss(control.tf([1.0], [1.0, 1.0]), inputs="u", outputs="p_tip")
    omega = np.array([0.0, 1.0, 10.0])
    np.testing.assert_allclose(w.multiplicative_error(g_true, g_design, omega), 1.0, rtol=1e-12)


def test_weight_coverage_reports_max_and_first_failure():
    omega = np.array([1.0, 10.0, 100.0, 1000.0])
    weight = control.ss(control.tf([0.5], [1.0]))
    cov = w.weight_coverage(np.array([0.1, 0.6, 0.2, 1.0]), weight, omega)
    assert cov.max_ratio == pytest.approx(2.0)
    assert cov.omega_at_max == 1000.0
    assert cov.omega_first_fail == 10.0
    assert not cov.covered
    ok = w.weight_coverage(np.array([0.1, 0.2, 0.3, 0.4]), weight, omega)
    assert ok.covered and math.isnan(ok.omega_first_fail)


def test_weight_coverage_rejects_unsorted_grid():
    with pytest.raises(ValueError, match="strictly increasing"):
        w.weight_coverage(np.ones(3), w.W_T(), np.array([1.0, 3.0, 2.0]))


def test_frequency_grid_contains_refinement_points():
    grid = w.frequency_grid(1.0, 1e4, 100, refine=[1234.5678, 5e5])
    assert 1234.5678 in grid
    assert np.all(np.diff(grid) > 0) and grid[0] == 1.0 and grid[-1] == pytest.approx(1e4)
    assert grid.max() <= 1e4  # 5e5 dropped
    with pytest.raises(ValueError, match="w_max"):
        w.frequency_grid(10.0, 1.0)


def test_critical_frequencies_of_lightly_damped_mode():
    wn, zeta = 50.0, 0.005
    sys = control.ss(control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2]), inputs="u", outputs="p_tip")
    np.testing.assert_allclose(w.critical_frequencies(sys), [wn], rtol=1e-12)
    assert w.critical_frequencies(w.T_id()).size == 0  # real poles only


def test_critical_frequencies_do_not_move_with_round_off():
    """1e-13 relative noise on the beam's A (round-off of another BLAS kernel) leaves the
    refinement centres, and so the grids built on them, bitwise unchanged."""
    from paperlib.plant import Reading, design_beam

    beam = design_beam(Reading())
    ref = w.critical_frequencies(beam)
    assert ref.size >= 2 and np.all(ref == np.array([float(f"{x:.5e}") for x in ref]))
    rng = np.random.default_rng(0)
    for _ in range(5):
        A = np.asarray(beam.A) * (1 + 1e-13 * rng.standard_normal(beam.A.shape))
        noisy = control.ss(A, beam.B, beam.C, beam.D, inputs=beam.input_labels,
                           outputs=beam.output_labels)
        np.testing.assert_array_equal(w.critical_frequencies(noisy), ref)
