"""Tests of paperlib.simulation: loop wiring, closed-form step metrics, stability handling."""
import math

import control as ct
import numpy as np
import pytest

from paperlib.plant import Reading
from hypothesis import given, settings
from hypothesis import strategies as st

from paperlib.errors import IllConditionedModesError
from paperlib.simulation import (Dipoles, UnstableLoopError, closed_loop_tracking,
                                 dipole_prefilter, modal_step, robustness_table,
                                 settling_times, simulate_step, slow_dipoles, step_metrics)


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


# -- modal expansion, certified settling, dipoles ------------------------------------------
def _slow_tail_loop(c: float = 0.12) -> ct.StateSpace:
    """Step response 1 - exp(-t) + c (exp(-0.01 t) - exp(-0.02 t)): a tail peaking at 69 s."""
    G = ct.tf([1.0], [1.0, 1.0]) + c * (ct.tf([0.02], [1.0, 0.02]) - ct.tf([0.01], [1.0, 0.01]))
    return ct.ss(G)


@settings(max_examples=20, deadline=None)
@given(st.integers(min_value=0, max_value=10_000))
def test_modal_step_matches_forced_response(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    sys = ct.rss(n, 2, 1, strictly_proper=False)
    sys = ct.ss(sys.A, sys.B, sys.C, rng.normal(size=(2, 1)))
    try:
        ms = modal_step(sys, output=1, setpoint=0.7)
    except IllConditionedModesError:
        return      # a nearly defective random A: refused, which is what the check is for
    t = np.linspace(0.0, 10.0 / float(np.min(-ms.poles.real)), 2001)
    ref = ct.forced_response(sys, T=t, U=np.full(t.size, 0.7)).outputs[1]
    np.testing.assert_allclose(ms(t), ref, atol=1e-7 * (1 + np.max(np.abs(ref))))
    assert ms.steady == pytest.approx(0.7 * float(np.real(sys.dcgain()[1, 0])), rel=1e-9)


def test_modal_step_refuses_a_defective_loop():
    # a Jordan block: the eigenvector basis is singular, the amplitudes cancel at 1e15
    with pytest.raises(IllConditionedModesError, match="off by"):
        modal_step(ct.ss([[-1.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]]),
                   output=0)


def test_modal_step_errors():
    with pytest.raises(UnstableLoopError):
        modal_step(ct.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]]), output=0)
    with pytest.raises(ValueError, match="one input"):
        modal_step(ct.rss(2, 1, 2), output=0)
    with pytest.raises(ValueError, match="output = 'q'"):
        modal_step(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), output="q")
    with pytest.raises(ValueError, match="setpoint"):
        modal_step(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), output=0, setpoint=0.0)


def test_settling_first_order_closed_form():
    # y = 1 - exp(-t/tau): inside band b from t = tau ln(1/b); the grid time is the next step
    tau, dt = 0.3, 1e-3
    ms = modal_step(ct.ss([[-1 / tau]], [[1 / tau]], [[1.0]], [[0.0]]), output=0)
    for s in settling_times(ms, (0.02, 0.01, 0.001), dt=dt):
        exact = tau * math.log(1 / s.band)
        assert exact <= s.time <= exact + dt + 1e-12
        assert s.certified_after == pytest.approx(exact, rel=1e-8)


def test_settling_finds_a_tail_after_a_short_horizon():
    # the fixed-horizon metric settles at 3.9 s over 5 s; the tail leaves the 2 % band later
    cl = _slow_tail_loop()
    t, y = np.linspace(0, 5, 5001), None
    y = ct.forced_response(cl, T=t, U=np.ones_like(t)).outputs
    assert step_metrics(t, y, y, y)["settling_time"] < 4.0
    s = settling_times(modal_step(cl, output=0), (0.02,), dt=1e-2)[0]
    # brute force: the same response sampled to 2000 s (the tail is below 1e-8 there)
    tb = np.arange(0, 2000, 1e-2)
    yb = 1 - np.exp(-tb) + 0.12 * (np.exp(-0.01 * tb) - np.exp(-0.02 * tb))
    last = tb[np.flatnonzero(np.abs(yb - 1) > 0.02)[-1]]
    assert last > 150.0 and s.time == pytest.approx(last + 1e-2, abs=1e-6)
    assert s.certified_after >= s.time


def test_settling_steady_state_outside_the_band():
    ms = modal_step(ct.ss([[-1.0]], [[0.9]], [[1.0]], [[0.0]]), output=0)   # y(inf) = 0.9
    s = settling_times(ms, (0.02, 0.2))
    assert s[0].time == math.inf and s[1].time < math.inf


def test_settling_errors():
    ms = modal_step(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), output=0)
    with pytest.raises(ValueError, match="band = 0.0"):
        settling_times(ms, (0.0,))
    with pytest.raises(ValueError, match="dt = -1"):
        settling_times(ms, dt=-1.0)
    with pytest.raises(ValueError, match="too small"):
        settling_times(modal_step(_slow_tail_loop(), output=0), (0.001,), dt=1e-7)


def test_dipole_prefilter_cancels_the_slow_dipole():
    cl = _slow_tail_loop()
    dp = slow_dipoles(cl, output=0, w_max=0.1)
    assert dp.poles.size == 2 and np.all(np.abs(dp.poles - dp.zeros) < 0.02)
    F = dipole_prefilter(dp)
    assert float(np.real(F.dcgain())) == pytest.approx(1.0, rel=1e-12)
    tt = np.linspace(0.0, 500.0, 501)
    slow_tail = modal_step(cl, output=0).slow_part(tt, 0.1)
    np.testing.assert_allclose(slow_tail, 0.12 * (np.exp(-0.01 * tt) - np.exp(-0.02 * tt)),
                               atol=1e-12)
    filtered = modal_step(ct.ss(ct.series(F, cl)), output=0)
    slow = np.abs(filtered.poles) < 0.1
    # the slow modes are still states of the series connection but no longer reach y
    assert np.max(np.abs(filtered.amplitudes[slow])) < 1e-9
    assert settling_times(filtered, (0.02,))[0].time < 4.0


def test_dipole_prefilter_errors():
    with pytest.raises(ValueError, match="empty"):
        dipole_prefilter(Dipoles(np.zeros(0), np.zeros(0), np.zeros(0)))
    with pytest.raises(ValueError, match="open left half plane"):
        dipole_prefilter(Dipoles(np.array([-0.01]), np.array([0.01]), np.array([1.0])))
    with pytest.raises(ValueError, match="conjugation"):
        dipole_prefilter(Dipoles(np.array([-0.01 + 0.001j]), np.array([-0.02 + 0.001j]),
                                 np.array([1.0])))
    with pytest.raises(ValueError, match="w_max"):
        slow_dipoles(_slow_tail_loop(), output=0, w_max=0.0)
