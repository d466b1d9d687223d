"""1-DOF loop functions against closed forms (paperlib.loops)."""
import control
import numpy as np
import pytest

from paperlib.loops import sensitivities
from paperlib.plant import Reading, design_beam, generalized_plant


OMEGA = np.logspace(-2, 3, 301)


def test_integrator_with_gain_closed_form():
    # P = 1/s, K = k: L = k/s, S = s/(s+k), KS = k s/(s+k), T = k/(s+k)
    k = 3.0
    res = sensitivities(control.ss(control.tf([1.0], [1.0, 0.0])), control.ss([], [], [], [[k]]),
                        OMEGA)
    jw = 1j * OMEGA
    np.testing.assert_allclose(res["S"], np.abs(jw / (jw + k)), rtol=1e-12)
    np.testing.assert_allclose(res["KS"], np.abs(k * jw / (jw + k)), rtol=1e-12)
    np.testing.assert_allclose(res["T"], np.abs(k / (jw + k)), rtol=1e-12)
    np.testing.assert_array_equal(res["omega"], OMEGA)


def test_sign_convention_negative_feedback():
    # P = 1/(s+1), K = k (u = K e): S(0) = 1/(1+k) (negative feedback), not 1/(1-k)
    k = 4.0
    res = sensitivities(control.tf([1.0], [1.0, 1.0]), control.tf([k], [1.0]), [0.0])
    assert res["S"][0] == pytest.approx(1.0 / (1.0 + k), rel=1e-12)
    assert res["T"][0] == pytest.approx(k / (1.0 + k), rel=1e-12)
    assert res["KS"][0] == pytest.approx(k / (1.0 + k), rel=1e-12)


def test_pole_on_grid_rejected():
    # rigid-body pole at omega = 0 (state space: python-control returns inf there)
    P = control.ss(control.tf([1.0], [1.0, 0.0]))
    with pytest.raises(ValueError, match="pole on the grid"):
        sensitivities(P, control.ss([], [], [], [[2.0]]), [0.0, 1.0])


def test_matches_generalized_plant_closed_loop():
    # with the beam's u -> p_tip channel: n -> z_s is -W_s S, n -> z_u is -W_u K S,
    # n -> z_T is -W_T T (measured error, default reading) for any controller
    gp = generalized_plant(Reading())
    K = control.ss(control.tf([50.0, 10.0], [1.0, 100.0]), inputs="y", outputs="u")
    cl = gp.closed_loop(K, which="P_hinf")
    omega = np.logspace(-1, 3, 41)
    res = sensitivities(gp.beam, K, omega)
    for z, W, key in (("z_s", "W_s", "S"), ("z_u", "W_u", "KS"), ("z_T", "W_T", "T")):
        g = np.abs(np.asarray(cl[z, "n"](1j * omega)).reshape(-1))
        w = np.abs(np.asarray(gp.weights[W](1j * omega)).reshape(-1))
        np.testing.assert_allclose(g, w * res[key], rtol=1e-8)
    # the beam itself (design_beam) is accepted as well
    np.testing.assert_allclose(sensitivities(design_beam(Reading()), K, omega)["S"], res["S"])


def test_rejects_multi_loop():
    K2 = control.ss([], [], [], [[1.0, 1.0]])
    with pytest.raises(ValueError, match="SISO"):
        sensitivities(control.tf([1.0], [1.0, 1.0]), K2, OMEGA)
    with pytest.raises(TypeError):
        sensitivities(np.eye(1), control.tf([1.0], [1.0]), OMEGA)
