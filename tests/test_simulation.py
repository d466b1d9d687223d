"""Tests of paperlib.simulation: loop wiring, closed-form step metrics, stability handling."""
import math

import control as ct
import numpy as np
import pytest

from paperlib.plant import Reading
from paperlib.simulation import (UnstableLoopError, closed_loop_tracking, robustness_table,
                                 simulate_step, step_metrics)


def toy_beam():
    """1/(s+1) on all three beam outputs (p_tip, w_tip, y_base)."""
    return ct.ss([[-1.0]], [[1.0]], [[1.0], [0.5], [1.0]], np.zeros((3, 1)), inputs=["u"],
                 outputs=["p_tip", "w_tip", "y_base"], name="beam")


def test_loop_wiring_static_gain():
    cl = closed_loop_tracking(ct.ss([], [], [], [[2.0]]), toy_beam())
    assert cl.input_labels == ["r"] and cl.output_labels == ["u", "w_tip", "p_tip"]
    # T = 2/(s+3): p_tip DC 2/3, u = 2 (1 - 2/3), w_tip = p_tip / 2
    np.testing.assert_allclose(np.asarray(cl.dcgain()).ravel(), [2 / 3, 1 / 3, 2 / 3], rtol=1e-12)
    np.testing.assert_allclose(np.linalg.eigvals(cl.A), [-3.0], rtol=1e-12)


def test_loop_with_reference_filter_multiplies():
    K = ct.ss([], [], [], [[2.0]])
    F = ct.tf([1.0], [0.5, 1.0])
    cl0 = closed_loop_tracking(K, toy_beam())
    cl1 = closed_loop_tracking(K, toy_beam(), reference_filter=F)
    w = np.array([0.1, 1.0, 10.0]) * 1j
    for s in w:
        np.testing.assert_allclose(cl1(s), cl0(s) * F(s), rtol=1e-10)


def test_loop_rejects_bad_beam():
    bad = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["u"], outputs=["y"])
    with pytest.raises(ValueError, match="p_tip"):
        closed_loop_tracking(1.0, bad)


def test_first_order_metrics():
    tau = 0.3
    t = np.linspace(0, 5, 500001)
    y = 1 - np.exp(-t / tau)
    m = step_metrics(t, y, 2 * np.exp(-t / tau), 0.1 * np.sin(t), setpoint=1.0)
    assert m["overshoot"] == 0.0 and m["undershoot"] == 0.0
    assert m["settling_time"] == pytest.approx(tau * math.log(50), abs=2e-5)
    assert m["peak_force"] == pytest.approx(2.0)
    assert m["residual_vibration"] == pytest.approx(0.1 * np.max(np.abs(np.sin(t[t >= 4]))))
    assert m["final_value"] == pytest.approx(1 - math.exp(-5 / tau))


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_second_order_metrics(zeta):
    wn, sp = 4.0, 2.5
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = np.linspace(0, 20, 400001)
    y = sp * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2)
                                             * np.sin(wd * t)))
    m = step_metrics(t, y, np.zeros_like(t), np.zeros_like(t), setpoint=sp)
    assert m["overshoot"] == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)),
                                           rel=1e-6)
    # the envelope bounds the settling time: within one half period before its 2 % crossing
    t_env = -math.log(0.02 * math.sqrt(1 - zeta ** 2)) / (zeta * wn)
    assert t_env - math.pi / wd <= m["settling_time"] <= t_env
    i = np.searchsorted(t, m["settling_time"])
    assert abs(y[i - 1] / sp - 1) > 0.02 and np.all(np.abs(y[i:] / sp - 1) <= 0.02)


def test_not_settled_is_inf():
    t = np.linspace(0, 1, 11)
    assert step_metrics(t, 0.5 * t, t, t)["settling_time"] == math.inf


def test_metrics_validation():
    t = np.linspace(0, 1, 5)
    with pytest.raises(ValueError):
        step_metrics(t, t[:3], t, t)
    with pytest.raises(ValueError):
        step_metrics(t[::-1], t, t, t)
    with pytest.raises(ValueError):
        step_metrics(t, t, t, t, setpoint=0.0)


def test_simulate_step_matches_closed_form():
    t, out = simulate_step(ct.ss([], [], [], [[2.0]]), toy_beam(), t_final=3.0, n=3001)
    np.testing.assert_allclose(out["p_tip"], 2 / 3 * (1 - np.exp(-3 * t)), atol=1e-9)
    np.testing.assert_allclose(out["w_tip"], out["p_tip"] / 2, atol=1e-12)
    np.testing.assert_allclose(out["u"], 2 - 2 * out["p_tip"], atol=1e-9)


def test_simulate_step_raises_on_unstable_loop():
    with pytest.raises(UnstableLoopError, match="unstable"):
        simulate_step(ct.ss([], [], [], [[-5.0]]), toy_beam())


def test_robustness_table_reports_unstable_rows():
    # a static gain leaves the rigid mode of the beam undamped: not stable, reported as such
    rows = robustness_table(ct.ss([], [], [], [[10.0]]), Reading(), masses=(0.0, 0.5),
                            n_modes_truth=4, n=501)
    assert [r["m"] for r in rows] == [0.0, 0.5]
    for r in rows:
        assert r["stable_truth"] is False and math.isnan(r["overshoot"])
        assert r["abscissa_truth"] >= r["abscissa_design"] - 1.0


def test_robustness_table_stable_lead_controller():
    # PD-like lead on the collocated-ish loop with an 8-mode truth: just check stable rows have metrics
    K = ct.ss(ct.tf([20.0, 20.0], [0.05, 1.0]))
    rows = robustness_table(K, Reading(), masses=(0.25,), n_modes_truth=2, n=2001)
    r = rows[0]
    assert r["stable_design"] == r["stable_truth"]
    if r["stable_truth"]:
        assert np.isfinite(r["overshoot"]) and np.isfinite(r["peak_force"])
    with pytest.raises(ValueError):
        robustness_table(K, Reading(), n_modes_truth=1)


def test_step_metrics_band():
    """Settling into a narrower band takes longer; exact for a first-order response."""
    t = np.linspace(0.0, 10.0, 100001)
    y = 1.0 - np.exp(-t)            # enters the band b at t = -ln(b)
    for band in (0.02, 0.01):
        m = step_metrics(t, y, np.zeros_like(t), np.zeros_like(t), band=band)
        assert abs(m["settling_time"] - (-np.log(band))) < 2e-4
    with pytest.raises(ValueError, match="band"):
        step_metrics(t, y, np.zeros_like(t), np.zeros_like(t), band=0.0)
