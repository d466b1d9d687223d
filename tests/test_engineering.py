"""Tests of paperlib.engineering against closed forms and python-control references."""
from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from paperlib import engineering as eng
from paperlib.errors import VerificationError
from paperlib.norms import hinf_norm


def _random_stable(n: int, seed: int) -> ct.StateSpace:
    rng = np.random.default_rng(seed)
    # real poles spread over three decades, coupled by a random upper bidiagonal part
    A = np.diag(-np.logspace(-1, 2, n)) + 0.3 * rng.standard_normal((n, n)) * np.eye(n, k=1)
    return ct.ss(A, rng.standard_normal((n, 1)), rng.standard_normal((1, n)),
                 rng.standard_normal((1, 1)))


# ----------------------------------------------------------------------------- reduction
def test_hsv_closed_form_first_order():
    # G = b c / (s + a): Wc = b^2 / 2a, Wo = c^2 / 2a, hsv = |b c| / 2a
    hsv = eng.hankel_singular_values(ct.ss([[-3.0]], [[2.0]], [[5.0]], [[0.0]]))
    assert hsv == pytest.approx([10.0 / 6.0], rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_balanced_truncation_within_bound(seed):
    K = _random_stable(8, seed)
    for order in range(1, 8):
        red = eng.balanced_reduction(K, order=order)
        assert red.order == order and red.K.nstates == order
        # the achieved error is computed independently and satisfies 2 sum(tail) bound
        err = hinf_norm(K - red.K)
        assert err == pytest.approx(red.error, rel=1e-6)
        assert err <= 2.0 * red.hsv[order:].sum() * (1 + 1e-6)
        # lower bound of any order-r approximation: sigma_{r+1}
        assert err >= red.hsv[order] * (1 - 1e-6)


def test_reduction_order_from_tolerance_and_plant_check():
    # K with a near pole/zero cancellation reduces to first order
    K = ct.ss(ct.tf([1.0], [1.0, 1.0]) * ct.tf([1.0, 100.0], [1.0, 101.0]))
    red = eng.balanced_reduction(K, rtol=0.05)
    assert red.order == 1 and red.relative_bound <= 0.05
    # plant 1/(s - 1) (unstable), measured y, control u: K must stabilise it
    P = ct.ss([[1.0]], [[0.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    Kneg = -5.0 * K                                   # u = K y, so a negative gain stabilises
    red = eng.balanced_reduction(Kneg, rtol=0.05, P=P)
    assert red.closed_loop_abscissa < 0


def test_reduction_keeps_a_decay_rate():
    """Plant 1/(s + 1), K = -2/(s + 2) (s + 10)/(s + 8): order 1 meets a 5 % bound (2.5 %),
    but its loop decays at 1.381 rad/s against the full loop's 1.456 (eigenvalues of the
    closed loop, computed here independently)."""
    P = ct.ss([[-1.0]], [[0.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    K = ct.ss(ct.tf([-2.0], [1.0, 2.0]) * ct.tf([1.0, 10.0], [1.0, 8.0]))
    assert eng.balanced_reduction(K, rtol=0.05, P=P).order == 1
    red = eng.balanced_reduction(K, rtol=0.05, P=P, decay_rate=1.42)
    full = float(np.max(np.linalg.eigvals(P.lft(K).A).real))
    assert red.order == 2 and red.closed_loop_abscissa == pytest.approx(full, rel=1e-9)
    assert full < -1.42
    with pytest.raises(VerificationError, match="no reduced order"):
        eng.balanced_reduction(K, rtol=0.05, P=P, decay_rate=1.5)
    with pytest.raises(VerificationError, match="decays slower"):
        eng.balanced_reduction(K, order=1, P=P, decay_rate=1.42)
    with pytest.raises(ValueError, match="decay_rate"):
        eng.balanced_reduction(K, rtol=0.05, decay_rate=1.0)
    with pytest.raises(ValueError, match="decay_rate"):
        eng.balanced_reduction(K, rtol=0.05, P=P, decay_rate=-1.0)


def test_reduction_rejects_bad_input():
    with pytest.raises(ValueError, match="asymptotically stable"):
        eng.balanced_reduction(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="order"):
        eng.balanced_reduction(_random_stable(3, 0), order=4)
    with pytest.raises(ValueError, match="rtol"):
        eng.balanced_reduction(_random_stable(3, 0), rtol=0.0)
    with pytest.raises(ValueError, match="continuous-time"):
        eng.balanced_reduction(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))


def test_reduction_fixed_order_that_does_not_stabilise():
    # plant 1/(s - 1): the static part of K alone (order 0 not allowed) -> use a K whose
    # order-1 truncation loses the stabilising gain
    P = ct.ss([[1.0]], [[0.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    K = ct.ss(ct.tf([0.01], [1.0, 1.0]) * ct.tf([-300.0], [1.0, 100.0]))  # gain -0.03 at DC
    with pytest.raises(VerificationError, match="unstable"):
        eng.balanced_reduction(K, order=1, P=P)


# ----------------------------------------------------------------------------- margins
def test_margins_closed_form_third_order():
    # L = k / (s (s+1) (s+2)): phase crossover sqrt(2), GM = 6 / k
    m = eng.loop_margins(ct.tf([4.0], [1.0, 3.0, 2.0, 0.0]))
    assert m.phase_crossover == pytest.approx(math.sqrt(2.0), rel=1e-9)
    assert m.gain_margin == pytest.approx(1.5, rel=1e-9)


def test_margins_integrator_closed_form():
    # L = k / s: crossover k, PM 90 deg, delay margin pi / (2 k), max|S| = 1, no GM
    m = eng.loop_margins(ct.tf([3.0], [1.0, 0.0]))
    assert m.gain_crossover == pytest.approx(3.0, rel=1e-10)
    assert m.phase_margin == pytest.approx(90.0, abs=1e-8)
    assert m.delay_margin == pytest.approx(math.pi / 6.0, rel=1e-9)
    assert m.modulus_margin == pytest.approx(1.0, rel=1e-6)
    assert math.isinf(m.gain_margin)


@pytest.mark.parametrize("num,den", [
    ([50.0, 10.0], [1.0, 6.0, 11.0, 6.0, 0.0]),
    ([2.0], [1.0, 2.0, 3.0, 1.0]),
    ([1.0, 0.5, 400.0], [1.0, 0.4, 402.0, 0.0, 0.0]),   # type 2, lightly damped pair
])
def test_margins_agree_with_python_control(num, den):
    L = ct.tf(num, den)
    # every case is a stable closed loop (margins of an unstable loop mean nothing)
    assert np.all(np.real(ct.feedback(L, 1).poles()) < 0)
    gm, pm, sm, wpc, wgc, _ = ct.stability_margins(L)
    m = eng.loop_margins(L)
    if np.isfinite(gm) and gm > 1:
        assert m.gain_margin == pytest.approx(gm, rel=1e-6)
        assert m.phase_crossover == pytest.approx(wpc, rel=1e-6)
    assert m.phase_margin == pytest.approx(pm, abs=1e-5)
    assert m.gain_crossover == pytest.approx(wgc, rel=1e-6)
    # python-control's stability margin is min |1 + L| on its own grid: an upper bound
    assert m.modulus_margin <= sm * (1 + 1e-9)
    assert m.modulus_margin == pytest.approx(sm, rel=1e-3)


def test_delay_margin_is_destabilising_delay():
    L = ct.tf([50.0, 10.0], [1.0, 6.0, 11.0, 6.0, 0.0])
    m = eng.loop_margins(L)
    # with a delay slightly below the margin the Nyquist point stays off -1 on the crossover
    w = m.crossovers[0]
    Lj = complex(L(1j * w)) * np.exp(-1j * w * m.delay_margin)
    assert Lj == pytest.approx(-1.0, abs=1e-8)


def test_margins_reject_unstable_loop_and_mimo():
    with pytest.raises(ValueError, match="unstable"):
        eng.loop_margins(ct.tf([-1.0], [1.0, 1.0]) * 2.0)
    with pytest.raises(ValueError, match="SISO"):
        eng.loop_margins(ct.rss(2, 2, 1))


# ----------------------------------------------------------------------------- damping
def test_modal_damping_closed_form():
    sys = ct.tf([1.0], [1.0, 0.2, 1.0]) * ct.tf([1.0], [1.0, 4.0])
    modes = eng.modal_damping(sys)
    assert modes[0].frequency == pytest.approx(1.0) and modes[0].damping == pytest.approx(0.1)
    assert modes[1].frequency == pytest.approx(4.0) and modes[1].damping == pytest.approx(1.0)
    assert eng.mode_near(modes, 1.1) == modes[0]
    with pytest.raises(ValueError, match="omega"):
        eng.mode_near(modes, -1.0)


# ----------------------------------------------------------------------------- sampling
def test_zoh_first_order_closed_form():
    a, dt = 3.0, 0.05
    Kd = eng.discretize(ct.tf([a], [1.0, a]), dt, delay_samples=0)
    # ZOH: (1 - e^{-a T}) / (z - e^{-a T})
    p = math.exp(-a * dt)
    z = 0.7 + 0.2j
    assert complex(Kd(z)) == pytest.approx((1 - p) / (z - p), rel=1e-12)
    Kdd = eng.discretize(ct.tf([a], [1.0, a]), dt, delay_samples=1)
    assert Kdd.nstates == 2
    assert complex(Kdd(z)) == pytest.approx((1 - p) / (z - p) / z, rel=1e-12)
    with pytest.raises(ValueError, match="dt"):
        eng.discretize(ct.tf([1.0], [1.0, 1.0]), 0.0)


@pytest.mark.parametrize("k,stable", [(5.0, True), (9.9, True), (10.1, False)])
def test_sampled_integrator_loop_closed_form(k, stable):
    # P = 1/s sampled with ZOH: T / (z - 1); one delay: z^2 - z + k T = 0, stable iff k T < 1
    lp = eng.sampled_loop(ct.tf([1.0], [1.0, 0.0]), k, dt=0.1, delay_samples=1)
    assert lp.stable is stable
    roots = np.roots([1.0, -1.0, k * 0.1])
    assert lp.spectral_radius == pytest.approx(np.max(np.abs(roots)), rel=1e-10)


def test_sampled_loop_steady_state():
    # P = 1 / (s + 1), K = 2 (no delay): closed loop r -> y has DC gain 2/3
    lp = eng.sampled_loop(ct.ss(ct.tf([1.0], [1.0, 1.0])), 2.0, dt=0.01, delay_samples=0)
    assert lp.stable
    resp = ct.forced_response(lp.closed_loop, T=np.arange(3000) * 0.01, U=np.ones(3000))
    assert resp.outputs[1][-1] == pytest.approx(2.0 / 3.0, rel=1e-9)
    assert resp.outputs[0][-1] == pytest.approx(2.0 / 3.0, rel=1e-9)   # u = 2 (1 - y)


# ----------------------------------------------------------------------------- weights
def test_fit_cover_weight_covers_and_is_tight():
    w = np.logspace(-1, 3, 400)
    target = 0.1 * np.abs((1 + 1j * w / 2.0) / (1 + 1j * w / 200.0)) ** 2
    cw = eng.fit_cover_weight(w, target, order=2, margin=1.0)
    mag = np.abs(np.asarray(cw.W(1j * w)).ravel())
    assert np.all(mag >= target * (1 - 1e-9))
    assert cw.max_ratio == pytest.approx(1.0, rel=1e-9)
    # an exactly representable target is recovered closely
    assert np.max(mag / target) < 1.05
    with pytest.raises(ValueError, match="bound"):
        eng.fit_cover_weight(w, -target)


def test_row_gains():
    G = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [2.0]], [[0.0, 0.0], [0.0, 0.0]],
              outputs=["a", "b"])
    g = eng.row_gains(G, [0.0])
    assert g["a"] == pytest.approx([math.sqrt(2.0)])
    assert g["b"] == pytest.approx([2.0 * math.sqrt(2.0)])


def test_fit_cover_weight_with_penalty_and_notch():
    w = np.logspace(-1, 3, 300)
    # an error that dips to 1 at a lightly damped nominal mode (10 rad/s), large above it
    s = 1j * w
    bound = 0.1 * np.abs(1 + s / 5.0) ** 2 * np.abs((s * s + 0.1 * s + 100) / (s * s + 4 * s + 100))
    penalty = np.abs(1.0 / (1 + s / 2.0) ** 2)
    cw = eng.fit_cover_weight(w, bound, order=2, margin=1.0, penalty=penalty, notch=(10.0, 0.005))
    mag = np.abs(np.asarray(cw.W(1j * w)).ravel())
    assert np.all(mag >= bound * (1 - 1e-9))
    assert cw.objective == pytest.approx(np.max(mag * penalty), rel=1e-9)
    assert cw.notch[0] == 10.0 and 0.005 <= cw.notch[2] <= 1.0
    with pytest.raises(ValueError, match="penalty"):
        eng.fit_cover_weight(w, bound, penalty=-penalty)


def test_fit_cover_weight_tie_break_hugs_the_bound():
    """The bound is itself a 2-section lead weight, so W = bound attains the minimax optimum
    max(bound |T|) (W >= bound pointwise); the minimax alone leaves W free where |T| is small
    (measured without the tie-break: up to 4.2x above the bound). With the tie-break the fit
    is the bound to 1 % everywhere and the objective the optimum to 1e-6."""
    w = np.logspace(-1, 3, 400)
    s = 1j * w
    bound = 0.1 * np.abs((1 + s / 2.0) / (1 + s / 200.0)) ** 2
    T = np.abs(1.0 / (1 + s / 5.0 + (s / 5.0) ** 2 / 2))
    cw = eng.fit_cover_weight(w, bound, order=3, margin=1.0, penalty=T)
    mag = np.abs(np.asarray(cw.W(1j * w)).ravel())
    assert np.all(mag >= bound * (1 - 1e-9)) and np.max(mag / bound) < 1.01
    assert cw.objective == pytest.approx(np.max(bound * T), rel=1e-6)


def test_generalized_plant_weight_override():
    from paperlib.plant import Reading, generalized_plant

    W_u = ct.tf([0.001 / 50.0, 0.001], [1.0 / 5000.0, 1.0])
    gp = generalized_plant(Reading(), weights={"W_u": W_u})
    gp0 = generalized_plant(Reading())
    assert gp.P.nstates == gp0.P.nstates + 1
    w = np.array([1.0, 1e4])
    z_u = np.asarray(gp.P["z_u", "u"](1j * w)).ravel()
    assert np.allclose(np.abs(z_u), np.abs(np.asarray(W_u(1j * w)).ravel()), rtol=1e-6)
    with pytest.raises(ValueError, match="'W_r' is not allowed"):
        generalized_plant(Reading(), weights={"W_r": W_u})
    # a replaced W_s (pole moved, notebook 06): open loop, n -> z_s is -sigma_n W_s
    from paperlib import weights as wts
    W_s = wts.W_s(pole=3e-4)
    z_s = np.asarray(generalized_plant(Reading(), weights={"W_s": W_s}).P["z_s", "n"](1j * w))
    assert np.allclose(z_s.ravel(), -np.asarray(W_s(1j * w)).ravel(), rtol=1e-9)
    with pytest.raises(ValueError, match="not stable"):
        generalized_plant(Reading(), weights={"W_T": ct.tf([1.0], [1.0, -1.0])})
