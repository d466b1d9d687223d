"""Tests of paperlib.norms: closed forms, an independent Hamiltonian bisection, and verify()."""
from __future__ import annotations

import dataclasses
import warnings

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from paperlib import norms
from paperlib.errors import SynthesisError, VerificationError
from paperlib.norms import (Verification, h2_norm, hinf_norm, is_stable, spectral_abscissa,
                            verify)


# ----------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------
def second_order(w: float, zeta: float) -> ct.StateSpace:
    """w^2 / (s^2 + 2 zeta w s + w^2), modal-like realization (x1 = position, x2 = velocity/w)."""
    A = np.array([[0.0, w], [-w, -2.0 * zeta * w]])
    return ct.ss(A, [[0.0], [w]], [[1.0, 0.0]], 0.0)


def random_stable(rng: np.random.Generator, n: int, m: int, p: int, d: bool = False) -> ct.StateSpace:
    """Random stable system with a shifted A (spectral abscissa <= -0.1)."""
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.1 + rng.uniform(0, 2)) * np.eye(n)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if d else np.zeros((p, m))
    return ct.ss(A, B, C, D)


def hamiltonian_hinf(sys: ct.StateSpace, rtol: float = 1e-9) -> float:
    """Independent H-inf norm by bisection on the Hamiltonian test.

    For stable G = (A, B, C, D) and gamma > sigma_max(D), ||G||inf < gamma iff
    H(gamma) = [[A + B R^-1 D' C, B R^-1 B'], [-C' (I + D R^-1 D') C, -(A + B R^-1 D' C)']]
    with R = gamma^2 I - D' D has no eigenvalue on the imaginary axis. The lower bound is
    refreshed with sigma_max(G(jw)) at the imaginary eigenvalues found (Boyd-Balakrishnan idea),
    which keeps the bisection honest on lightly damped peaks.
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]

    def sigma(w: float) -> float:
        return float(np.linalg.norm(C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D, 2))

    poles = np.linalg.eigvals(A)
    lo = max([np.linalg.norm(D, 2), sigma(0.0)] + [sigma(abs(p.imag)) for p in poles])
    hi = 2.0 * lo + 1.0
    while True:  # grow hi until H(hi) has no imaginary eigenvalues
        if not imaginary_freqs(A, B, C, D, hi).size:
            break
        hi *= 2.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        freqs = imaginary_freqs(A, B, C, D, mid)
        if freqs.size:
            lo = max(mid, max(sigma(w) for w in freqs))
        else:
            hi = mid
    return 0.5 * (lo + hi)


def imaginary_freqs(A, B, C, D, gamma: float) -> np.ndarray:
    """Frequencies w >= 0 with j w an eigenvalue of the Hamiltonian H(gamma)."""
    p, m = D.shape
    R = gamma**2 * np.eye(m) - D.T @ D
    Ri = np.linalg.inv(R)
    Ah = A + B @ Ri @ D.T @ C
    H = np.block([[Ah, B @ Ri @ B.T],
                  [-C.T @ (np.eye(p) + D @ Ri @ D.T) @ C, -Ah.T]])
    ev = np.linalg.eigvals(H)
    tol = 1e-8 * max(1.0, np.linalg.norm(H, 1))
    return np.abs(ev[np.abs(ev.real) < tol].imag)


def grid_hinf(sys: ct.StateSpace, wmin: float, wmax: float, npts: int = 1000) -> float:
    """Peak of sigma_max over a log grid (what NOT to use as an answer)."""
    w = np.logspace(np.log10(wmin), np.log10(wmax), npts)
    resp = sys(1j * w, squeeze=False)  # (p, m, npts)
    return float(max(np.linalg.norm(resp[:, :, k], 2) for k in range(npts)))


# ----------------------------------------------------------------------------------------
# stability
# ----------------------------------------------------------------------------------------
def test_spectral_abscissa_values():
    assert spectral_abscissa(ct.ss(ct.tf(1, [1, 3, 2]))) == pytest.approx(-1.0)
    assert spectral_abscissa(ct.ss(ct.tf(1, [1, -1]))) == pytest.approx(1.0)
    assert spectral_abscissa(norms._static(2.0)) == float("-inf")


def test_double_integrator_and_undamped_mode_not_stable():
    dbl = ct.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0)
    osc = ct.ss([[0, 700.0], [-700.0, 0]], [[0], [1]], [[1, 0]], 0)
    assert not is_stable(dbl)
    assert not is_stable(osc)
    assert hinf_norm(dbl) == float("inf") and h2_norm(dbl) == float("inf")


def test_is_stable_tolerance_and_margin():
    assert is_stable(ct.ss(ct.tf(1, [1, 0.01])))  # the W_s pole of the paper
    # issue #10: thresholds are relative to the data. A lone pole at -1e-12 is 1/(1e12 s + 1)
    # in other time units, hence stable (it was "within round-off" of an absolute 1e-9 floor);
    # next to a pole at -1 it is within round-off of the axis relative to ||A|| (2.2e-13 ||A||).
    assert is_stable(ct.ss(-1e-12, 1, 1, 0))
    assert not is_stable(ct.ss(np.diag([-1.0, -1e-14]), np.ones((2, 1)), np.ones((1, 2)), 0))
    assert is_stable(ct.ss(-1e-12, 1, 1, 0), rtol=0.0)  # bare strict test
    assert not is_stable(ct.ss(1e-14, 1, 1, 0), rtol=0.0)
    fast = ct.ss(ct.tf(1, [1, 3, 2]))
    assert is_stable(fast, margin=0.5) and not is_stable(fast, margin=1.5)
    assert is_stable(norms._static(1.0))


def test_stability_tolerance_is_per_pole():
    """A far pole (-2e9, as in SLICOT's near-optimal H-inf controllers) must not make a
    slow stable pole (-0.7) look unstable; a 800 rad/s companion-form mode gets ~800e-9."""
    G = ct.ss(ct.tf([1], [1, 1.6, 640000.0]))
    assert np.all(norms.stability_tolerance(G) < 1e-9 * 2000)
    wide = ct.ss(np.diag([-2e9, -0.7]), np.ones((2, 1)), np.ones((1, 2)), 0)
    assert is_stable(wide)
    assert not is_stable(ct.ss(np.diag([-2e9, -1e-12]), np.ones((2, 1)), np.ones((1, 2)), 0))


# ----------------------------------------------------------------------------------------
# H-infinity
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("k,a", [(1.0, 1.0), (3.0, 0.01), (-2.0, 1000.0), (1e-3, 5.0)])
def test_hinf_first_order(k, a):
    assert hinf_norm(ct.ss(-a, 1.0, k, 0.0)) == pytest.approx(abs(k) / a, rel=1e-9)


@pytest.mark.parametrize("zeta", [0.5, 0.1, 0.02, 0.005, 0.001])
@pytest.mark.parametrize("w", [1.0, 800.0])
def test_hinf_second_order_closed_form(w, zeta):
    exact = 1.0 / (2 * zeta * np.sqrt(1 - zeta**2))
    assert hinf_norm(second_order(w, zeta)) == pytest.approx(exact, rel=1e-8)
    # also through a TransferFunction (companion realization)
    tf = ct.tf([w * w], [1, 2 * zeta * w, w * w])
    assert hinf_norm(tf) == pytest.approx(exact, rel=1e-8)


def test_hinf_beats_grid_on_lightly_damped_mode():
    G = second_order(800.0, 0.001)
    exact = 1.0 / (2 * 0.001 * np.sqrt(1 - 0.001**2))
    grid = grid_hinf(G, 1.0, 1e4, 1000)
    assert grid < exact * (1 - 1e-3)  # the grid misses the peak
    assert hinf_norm(G) == pytest.approx(exact, rel=1e-6)


def test_hinf_static_and_mimo_diagonal():
    D = np.array([[3.0, 4.0], [0.0, 0.0]])
    assert hinf_norm(norms._static(D)) == pytest.approx(5.0)
    G = ct.ss(np.diag([-1.0, -10.0]), np.eye(2), np.diag([2.0, 50.0]), np.zeros((2, 2)))
    assert hinf_norm(G) == pytest.approx(5.0, rel=1e-9)  # max(2/1, 50/10)
    Gd = ct.ss(np.diag([-1.0, -10.0]), np.eye(2), np.diag([2.0, 5.0]), np.diag([0.0, 3.0]))
    assert hinf_norm(Gd) == pytest.approx(3.5, rel=1e-9)  # channel 2: 5/(s+10)+3, peak at 0


def test_hinf_unstable_is_inf_unlike_system_norm():
    G = ct.ss(ct.tf([1], [1, -1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert np.isfinite(ct.system_norm(G, "inf"))  # the L-inf norm python-control returns
    assert hinf_norm(G) == float("inf")


def test_nonfinite_and_bad_input_rejected():
    bad = ct.ss([[-1.0]], [[np.nan]], [[1.0]], [[0.0]])
    for fn in (hinf_norm, h2_norm, spectral_abscissa, is_stable):
        with pytest.raises(ValueError, match="non-finite"):
            fn(bad)
    with pytest.raises(ValueError, match="continuous"):
        hinf_norm(ct.ss(0.5, 1, 1, 0, dt=0.1))
    with pytest.raises(TypeError):
        hinf_norm(np.eye(2))


@pytest.mark.parametrize("seed", range(8))
def test_hinf_matches_hamiltonian_bisection(seed):
    rng = np.random.default_rng(seed)
    n, m, p = rng.integers(1, 7), rng.integers(1, 4), rng.integers(1, 4)
    G = random_stable(rng, n, m, p, d=bool(seed % 2))
    assert hinf_norm(G) == pytest.approx(hamiltonian_hinf(G), rel=1e-7)


def test_hinf_matches_hamiltonian_on_light_modes():
    """Two lightly damped modes (zeta 0.005 at 150 rad/s, 0.001 at 800 rad/s) plus a rigid-ish pole."""
    A = np.zeros((5, 5))
    A[:2, :2] = second_order(150.0, 0.005).A
    A[2:4, 2:4] = second_order(800.0, 0.001).A
    A[4, 4] = -0.01
    B = np.array([[0.0, 1.0], [150.0, 0.0], [0.0, 0.3], [800.0, 1.0], [1.0, 0.0]])
    C = np.array([[1.0, 0.0, 0.5, 0.0, 0.01], [0.0, 0.2, 1.0, 0.0, 0.0]])
    G = ct.ss(A, B, C, np.zeros((2, 2)))
    assert hinf_norm(G) == pytest.approx(hamiltonian_hinf(G), rel=1e-6)


@pytest.mark.parametrize("sc", [10.0, 1e3, 1e4])
def test_hinf_ill_conditioned_realization(sc):
    """Peak at w = 0: G(0) = sum k_i / a_i, on realizations with cond(T) up to 1e8."""
    G, _ = _rotated_stiff(sc)
    exact = 0.3 / 0.01 + 1.0 / 3.0 + 40.0 / 1000.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert hinf_norm(G) == pytest.approx(exact, rel=1e-5)


def test_hinf_point_evaluation_guard(monkeypatch):
    """If AB13DD under-reports, the point evaluation (a lower bound) is returned with a warning."""
    G = second_order(800.0, 0.001)
    exact = 1.0 / (2 * 0.001 * np.sqrt(1 - 0.001**2))
    monkeypatch.setattr(norms.slycot, "ab13dd", lambda *a, **k: (np.float64(100.0), np.float64(800.0)))
    with pytest.warns(RuntimeWarning, match="AB13DD"):
        value = hinf_norm(G)
    assert 100.0 < value <= exact * (1 + 1e-9)


@settings(max_examples=25, deadline=None)
@given(k=st.floats(0.01, 100.0), a=st.floats(0.01, 1000.0), c=st.floats(0.1, 10.0))
def test_hinf_scaling_properties(k, a, c):
    """||c G|| = |c| ||G|| and the H-inf norm is invariant under time scaling s -> s/c."""
    G = ct.ss(-a, 1.0, k, 0.0)
    assert hinf_norm(c * G) == pytest.approx(c * hinf_norm(G), rel=1e-8)
    Gt = ct.ss(-a * c, c, k, 0.0)  # G(s/c)
    assert hinf_norm(Gt) == pytest.approx(hinf_norm(G), rel=1e-8)


# ----------------------------------------------------------------------------------------
# H2
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("k,a", [(1.0, 1.0), (3.0, 0.01), (-2.0, 1000.0)])
def test_h2_first_order(k, a):
    assert h2_norm(ct.ss(-a, 1.0, k, 0.0)) == pytest.approx(abs(k) / np.sqrt(2 * a), rel=1e-10)


@pytest.mark.parametrize("zeta", [0.7, 0.1, 0.005, 0.001])
@pytest.mark.parametrize("w", [1.0, 800.0])
def test_h2_second_order(w, zeta):
    exact = np.sqrt(w / (4 * zeta))
    assert h2_norm(second_order(w, zeta)) == pytest.approx(exact, rel=1e-9)
    assert h2_norm(ct.tf([w * w], [1, 2 * zeta * w, w * w])) == pytest.approx(exact, rel=1e-9)


@pytest.mark.parametrize("seed", range(10))
def test_h2_matches_python_control_when_d_zero(seed):
    rng = np.random.default_rng(100 + seed)
    G = random_stable(rng, rng.integers(1, 9), rng.integers(1, 4), rng.integers(1, 4))
    assert h2_norm(G) == pytest.approx(ct.system_norm(G, 2), rel=1e-8)


def test_h2_roundoff_d_treated_as_zero():
    G0 = second_order(10.0, 0.2)
    G1 = ct.ss(G0.A, G0.B, G0.C, 1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert ct.system_norm(G1, 2) == float("inf")  # the behaviour being wrapped
    assert h2_norm(G1) == pytest.approx(h2_norm(G0), rel=1e-14)
    assert h2_norm(G1, d_tol=0.0) == float("inf")  # explicit zero tolerance


def test_h2_genuine_d():
    G0 = second_order(10.0, 0.2)
    G = ct.ss(G0.A, G0.B, G0.C, 0.1)
    assert h2_norm(G) == float("inf")
    assert h2_norm(G, strictly_proper=True) == pytest.approx(h2_norm(G0), rel=1e-14)
    assert h2_norm(G, d_tol=0.2) == pytest.approx(h2_norm(G0), rel=1e-14)
    assert h2_norm(norms._static(0.0)) == 0.0
    assert h2_norm(norms._static(1.0)) == float("inf")


def test_h2_unstable_inf():
    assert h2_norm(ct.ss(ct.tf(1, [1, -1]))) == float("inf")
    assert h2_norm(ct.ss(ct.tf(1, [1, -1])), strictly_proper=True) == float("inf")


def test_h2_stiff_diagonal():
    """Poles at 0.01 and 1000 rad/s (ratio 1e5, as in the paper's plant), MIMO diagonal."""
    a = np.array([0.01, 1000.0])
    k = np.array([0.3, 40.0])
    G = ct.ss(np.diag(-a), np.eye(2), np.diag(k), np.zeros((2, 2)))
    exact = np.sqrt(np.sum(k**2 / (2 * a)))
    assert h2_norm(G) == pytest.approx(exact, rel=1e-8)
    # SISO sum k1/(s+a1) + k2/(s+a2): cross terms k_i k_j / (a_i + a_j)
    G1 = ct.ss(np.diag(-a), np.ones((2, 1)), k[None, :], 0.0)
    exact1 = np.sqrt(sum(k[i] * k[j] / (a[i] + a[j]) for i in range(2) for j in range(2)))
    assert h2_norm(G1) == pytest.approx(exact1, rel=1e-8)


def test_h2_stiff_companion_form():
    """1/((s+a)(s+b)) in companion form: ||G||2^2 = 1/(2 a b (a + b))."""
    a, b = 0.01, 1000.0
    G = ct.ss(ct.tf([1.0], np.polymul([1, a], [1, b])))
    assert h2_norm(G) == pytest.approx(np.sqrt(1 / (2 * a * b * (a + b))), rel=1e-8)


def _rotated_stiff(sc: float):
    """Stiff SISO system with B ~ sc and C ~ 1/sc mixed along rotated state directions."""
    a = np.array([0.01, 3.0, 1000.0])
    k = np.array([0.3, 1.0, 40.0])
    Q = np.linalg.qr(np.random.default_rng(7).standard_normal((3, 3)))[0]
    T = np.diag([1.0 / sc, 1.0, sc]) @ Q
    Ti = np.linalg.inv(T)
    G = ct.ss(Ti @ np.diag(-a) @ T, Ti @ np.ones((3, 1)), k[None, :] @ T, 0.0)
    exact = np.sqrt(sum(k[i] * k[j] / (a[i] + a[j]) for i in range(3) for j in range(3)))
    return G, exact


def test_h2_stiff_rotated_mild_scaling_no_warning():
    G, exact = _rotated_stiff(10.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert h2_norm(G) == pytest.approx(exact, rel=1e-8)


@pytest.mark.parametrize("sc", [1e3, 1e4])
def test_h2_ill_conditioned_realization_falls_back_to_slicot(sc):
    """Plain Gramian traces are off by 1e-2 .. 25x here; the fallback warns and stays accurate."""
    G, exact = _rotated_stiff(sc)
    with pytest.warns(RuntimeWarning, match="disagree"):
        value = h2_norm(G)
    assert value == pytest.approx(exact, rel=1e-6)


def test_h2_gramian_disagreement_or_negative_trace_falls_back(monkeypatch):
    G = second_order(1.0, 0.5)
    exact = np.sqrt(1.0 / (4 * 0.5))
    for fake in [(4.0, 4.1), (-1.0, -2.0), (-1e-3, 0.5)]:
        monkeypatch.setattr(norms, "_gramian_traces", lambda A, B, C, f=fake: f)
        with pytest.warns(RuntimeWarning, match="disagree"):
            assert h2_norm(G) == pytest.approx(exact, rel=1e-9)


# ----------------------------------------------------------------------------------------
# verify
# ----------------------------------------------------------------------------------------
def plant_unstable_first_order() -> ct.StateSpace:
    """xdot = x + w + u; z_inf = x, z_2 = 0.1 u, y = x. Inputs [w, u], outputs [z_inf, z_2, y]."""
    return ct.ss([[1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 0.1], [0.0, 0.0]])


def test_verify_static_gain_by_hand():
    # u = -3 y: xdot = -2 x + w, z_inf = x = 1/(s+2) w, z_2 = -0.3 x = -0.3/(s+2) w
    v = verify(plant_unstable_first_order(), -3.0, nz_inf=1, nz2=1)
    assert v.stable and v.ok
    assert v.spectral_abscissa == pytest.approx(-2.0)
    assert v.fastest_pole == pytest.approx(2.0) and v.slowest_pole == pytest.approx(2.0)
    assert v.gamma1 == pytest.approx(0.5, rel=1e-9)
    assert v.gamma2 == pytest.approx(0.3 / 2.0, rel=1e-9)  # 0.3 / sqrt(2 * 2)
    assert v.n_states == 1
    hand = ct.ss([[-2.0]], [[1.0]], [[1.0], [-0.3]], [[0.0], [0.0]])
    for s in (0.0, 1j, 10j):
        np.testing.assert_allclose(v.closed_loop(s), hand(s), atol=1e-12)
    assert v.raise_if_failed() is v


def test_verify_dynamic_controller_by_hand():
    # xk' = -10 xk + y, u = -30 xk: Acl = [[1, -30], [1, -10]], poles -4 and -5,
    # w -> x = (s + 10) / ((s + 4)(s + 5)).
    K = ct.ss([[-10.0]], [[1.0]], [[-30.0]], [[0.0]])
    v = verify(plant_unstable_first_order(), K, nz_inf=1, nz2=1)
    assert v.stable
    assert v.fastest_pole == pytest.approx(5.0) and v.slowest_pole == pytest.approx(4.0)
    z_inf = ct.tf([1.0, 10.0], [1.0, 9.0, 20.0])
    assert v.gamma1 == pytest.approx(hamiltonian_hinf(ct.ss(z_inf)), rel=1e-7)
    # z_2 = 0.1 u = -3 xk, xk = x / (s + 10) -> z_2 = -3 / ((s+4)(s+5)); H2^2 = 9 / (2*9*20)
    assert v.gamma2 == pytest.approx(np.sqrt(9.0 / 360.0), rel=1e-9)


def test_verify_unstable_loop_raises():
    v = verify(plant_unstable_first_order(), -0.5, nz_inf=1, gamma1_bound=10.0)
    assert not v.stable and not v.ok
    assert v.gamma1 == float("inf")
    with pytest.raises(VerificationError, match="unstable") as err:
        v.raise_if_failed()
    assert err.value.status == "unstable"
    assert isinstance(err.value, SynthesisError)


def test_verify_bounds():
    P = plant_unstable_first_order()
    assert verify(P, -3.0, nz_inf=1, nz2=1, gamma1_bound=0.6, gamma2_bound=0.2).ok
    assert verify(P, -3.0, nz_inf=1, gamma1_bound=0.5 * (1 + 1e-4)).ok  # within rtol
    assert verify(P, -3.0, nz_inf=1, gamma1_bound=0.4999).ok  # within rtol=1e-3 slack
    low1 = verify(P, -3.0, nz_inf=1, nz2=1, gamma1_bound=0.45, gamma2_bound=0.2)
    assert not low1.ok and "H-inf" in low1.summary()
    with pytest.raises(VerificationError, match="H-inf norm"):
        low1.raise_if_failed()
    low2 = verify(P, -3.0, nz_inf=1, nz2=1, gamma2_bound=0.1)
    with pytest.raises(VerificationError, match="H2 norm") as err:
        low2.raise_if_failed()
    assert err.value.status == "norm exceeds bound"
    assert not verify(P, -3.0, nz_inf=1, gamma1_bound=0.4999, rtol=1e-6).ok


def test_verify_channel_defaults():
    P = plant_unstable_first_order()
    both = verify(P, -3.0)  # nothing given: both norms on all of z
    assert both.gamma1 == pytest.approx(np.sqrt(1 + 0.09) / 2, rel=1e-9)
    assert both.gamma2 == pytest.approx(np.sqrt(1 + 0.09) / 2, rel=1e-9)
    only_inf = verify(P, -3.0, gamma1_bound=1.0)  # only the H-inf side given: all of z
    assert only_inf.gamma2 is None and only_inf.gamma1 == pytest.approx(both.gamma1)
    only_2 = verify(P, -3.0, nz2=1)
    assert only_2.gamma1 is None and only_2.gamma2 == pytest.approx(0.15)
    assert "not computed" in only_2.summary()
    with pytest.raises(ValueError, match="nz_inf"):
        verify(P, -3.0, nz_inf=3)


def test_verify_h2_feedthrough_option():
    # z_2 = 0.1 u with u = -3 (y + w) has D_cl = -0.3 on the H2 channel: inf unless strictly proper
    P = ct.ss([[1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 0.1], [1.0, 0.0]])
    assert verify(P, -3.0, nz2=1).gamma2 == float("inf")
    v = verify(P, -3.0, nz2=1, h2_strictly_proper=True)
    # closed loop: xdot = -2 x - 2 w, z_2 = -0.3 x - 0.3 w -> strictly proper part 0.6/(s+2)
    assert v.gamma2 == pytest.approx(0.6 / 2.0, rel=1e-9)


def test_verification_is_frozen():
    v = verify(plant_unstable_first_order(), -3.0, nz_inf=1)
    assert isinstance(v, Verification)
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.gamma1 = 0.0  # type: ignore[misc]
    assert "OK" in v.summary() and "slowest" in v.summary()


# -- round-off-aware stability of single eigenvalues (scale invariant) ---------------------
@pytest.mark.parametrize("A, expected", [
    ([[-1e-12]], [True]),                                   # slow: 1/(1e12 s + 1)
    ([[0.0, 1.0], [-1.0, -2e-10]], [True, True]),           # damping 1e-10
    ([[0.0, 1.0], [0.0, 0.0]], [False, False]),             # double integrator
    ([[-1.0, 1.0], [0.0, -1.0]], [False, False]),           # Jordan block: defective, kappa = inf
    ([[1e-3]], [False]),
])
def test_certainly_stable_eigenvalues_closed_cases(A, expected):
    _, stable = norms.certainly_stable_eigenvalues(A)
    assert sorted(stable.tolist()) == sorted(expected)


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 1.0, 1e3, 1e6])
def test_certainly_stable_eigenvalues_invariant_to_time_and_state_units(scale):
    """The beam's generalized plant: A -> scale T^-1 A T (time and state units) keeps the answer."""
    from paperlib.plant import Reading, generalized_plant

    A = np.asarray(generalized_plant(Reading()).P_hinf.A)
    T = np.diag(np.logspace(-3, 3, A.shape[0]))
    lam0, ok0 = norms.certainly_stable_eigenvalues(A)
    lam, ok = norms.certainly_stable_eigenvalues(scale * np.linalg.solve(T, A @ T))
    order0, order = np.argsort(lam0.real / abs(lam0).max()), np.argsort(lam.real / abs(lam).max())
    assert ok0[order0].tolist() == ok[order].tolist()
    assert ok0.sum() == A.shape[0] - 2           # all but the rigid-body double integrator


# -- H-inf / H2 norms on extreme systems against closed forms and a refined frequency search --
def refined_peak_hinf(sys, n_grid=20000):
    """Independent H-inf norm: sigma_max(G(jw)) on a log grid spanning the poles' range
    (three decades beyond each end), then every local maximum refined by a bounded scalar
    search in log w (no SLICOT)."""
    from scipy.optimize import minimize_scalar

    A, B, C, D = (np.asarray(getattr(sys, k), dtype=float) for k in "ABCD")
    n = A.shape[0]

    def sigma(w):
        return np.linalg.norm(D + C @ np.linalg.solve(1j * w * np.eye(n) - A, B), 2)

    mags = np.abs(np.linalg.eigvals(A))
    logw = np.linspace(np.log10(mags.min()) - 3, np.log10(mags.max()) + 3, n_grid)
    vals = np.array([sigma(10.0 ** x) for x in logw])
    best = max(sigma(0.0), vals.max())
    for i in np.flatnonzero((vals[1:-1] >= vals[:-2]) & (vals[1:-1] >= vals[2:])) + 1:
        res = minimize_scalar(lambda x: -sigma(10.0 ** x), bounds=(logw[i - 1], logw[i + 1]),
                              method="bounded", options={"xatol": 1e-12})
        best = max(best, -res.fun)
    return best


EXTREME = {
    # name: (system, closed-form H-inf norm or None, closed-form H2 norm or None)
    # not here: 1/(s^2 + 2e-10 s + 1) and 1/(1e12 s + 1), which is_stable's absolute 1e-9
    # floor still calls unstable (the engine issue): a scale-free test that keeps the
    # engine's nearly coincident slow loop poles stable is not found yet
    "tiny gain 1e-9": (ct.ss(ct.tf([1e-9], [1.0, 2e-3, 1.0])), 1e-9 / (2e-3 * np.sqrt(1 - 1e-6)), 1e-9 * np.sqrt(1 / 4e-3)),
    "huge gain 1e9, pole 1e-3": (ct.ss(ct.tf([1e9], [1.0, 1e-3])), 1e12, 1e9 * np.sqrt(1 / 2e-3)),
    "stiff 1e-3 .. 1e3": (ct.ss(ct.tf([1e3], [1.0, 1e3])) * ct.ss(ct.tf([1e-3], [1.0, 1e-3])), 1.0, None),
}


@pytest.mark.parametrize("name", sorted(EXTREME))
def test_norms_of_extreme_systems_against_closed_forms(name):
    sys, hinf, h2 = EXTREME[name]
    assert norms.hinf_norm(sys) == pytest.approx(hinf, rel=1e-6)
    if h2 is not None:
        assert norms.h2_norm(sys) == pytest.approx(h2, rel=1e-6)


@pytest.mark.parametrize("name", ["tiny gain 1e-9", "huge gain 1e9, pole 1e-3", "stiff 1e-3 .. 1e3"])
def test_hinf_norm_against_a_refined_frequency_search(name):
    sys = EXTREME[name][0]
    assert norms.hinf_norm(sys) == pytest.approx(refined_peak_hinf(sys), rel=1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_hinf_norm_of_high_order_systems_against_a_refined_frequency_search(seed):
    r = np.random.default_rng(seed)
    n = 30
    A = r.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.1) * np.eye(n)   # stable, margin 0.1
    sys = ct.ss(A, r.standard_normal((n, 2)), r.standard_normal((2, n)), r.standard_normal((2, 2)))
    assert norms.hinf_norm(sys) == pytest.approx(refined_peak_hinf(sys), rel=1e-6)
