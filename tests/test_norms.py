"""Tests of paperlib.norms: closed forms, an independent Hamiltonian bisection, and verify()."""
from __future__ import annotations

import dataclasses
import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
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
    # next to a pole at -1 it is within round-off of the axis relative to ||A|| (2.2e-14 ||A||).
    assert is_stable(ct.ss(-1e-12, 1, 1, 0))
    assert not is_stable(ct.ss(np.diag([-1.0, -1e-15]), np.ones((2, 1)), np.ones((1, 2)), 0))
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
    ([[-1.0, 1.0], [0.0, -1.0]], [True, True]),             # triangular: the diagonal, exactly
    ([[-1.0, 1.0], [-1e-30, -1.0]], [False, False]),        # no zero: defective, kappa = inf
    ([[1e-3]], [False]),
])
def test_certainly_stable_eigenvalues_closed_cases(A, expected):
    _, stable = norms.certainly_stable_eigenvalues(A)
    assert sorted(stable.tolist()) == sorted(expected)


def test_certainly_stable_eigenvalues_judge_a_cascade_block_by_itself():
    """The beam's generalized plant with W_s's pole at -1e-4, next to the rigid-body double
    pole at 0: taken as one block, that eigenvalue's condition number (3e6) makes its
    round-off bound 7e-4, so it is not certain; W_s is a cascade (exact zeros above its
    block), and in its own 2-state block it is certainly stable."""
    from paperlib import weights as wts
    from paperlib.plant import Reading, generalized_plant

    A = np.asarray(generalized_plant(Reading(), weights={"W_s": wts.W_s(pole=1e-4)}).P.A)
    lam, ok = norms.certainly_stable_eigenvalues(A)
    k = int(np.argmin(np.abs(lam + 1e-4)))
    assert abs(lam[k] + 1e-4) < 1e-12 and bool(ok[k])
    assert ok.sum() == A.shape[0] - 2          # all but the rigid-body double pole
    lam_full, ok_full = norms._block_eigenvalues(A)   # the same matrix as one block
    assert not bool(ok_full[int(np.argmin(np.abs(lam_full + 1e-4)))])


def test_triangular_blocks_partition_the_states_with_zero_blocks_between_them():
    rng = np.random.default_rng(3)
    A = np.zeros((6, 6))
    A[:3, :3], A[3:, 3:] = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    A[3:, :3] = rng.normal(size=(3, 3))       # the first block drives the second only
    blocks = norms._triangular_blocks(A)
    assert sorted(sorted(b.tolist()) for b in blocks) == [[0, 1, 2], [3, 4, 5]]
    lam, _ = norms.certainly_stable_eigenvalues(A)
    assert np.allclose(np.sort_complex(lam), np.sort_complex(np.linalg.eigvals(A)))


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


# ========================================================================================
# issue #10 item 5: thresholds relative to the data, checked against independent methods
# ========================================================================================
# Independent methods (none of them is used by paperlib.norms):
# - bb_hinf: Boyd-Balakrishnan / Bruinsma-Steinbuch level-set iteration on the Hamiltonian,
#   on diagonally balanced data, with sigma_max(G(jw)) by an LU solve of (jwI - A);
# - gramian_h2_modal: the controllability Gramian solved in the eigenvector basis of A
#   (X_ij = -(B~ B~^H)_ij / (l_i + conj l_j)), not Bartels-Stewart;
# - python-control's system_norm (SLICOT AB13DD / AB13BD) only as a third check.
def _balanced_abcd(sys):
    import scipy.linalg as sla

    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (sys.A, sys.B, sys.C, sys.D))
    _, (s, _) = sla.matrix_balance(A, permute=False, separate=True)
    return A / s[:, None] * s[None, :], B / s[:, None], C * s[None, :], D


def _sigma_lu(A, B, C, D, w):
    G = D + C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
    return float(np.linalg.svd(G, compute_uv=False)[0])


def _crossings(A, B, C, D, gamma, imag_tol):
    """w >= 0 with jw an eigenvalue of the Hamiltonian of G / gamma (balanced before eig)."""
    import scipy.linalg as sla

    p, m = D.shape
    Cg, Dg = C / gamma, D / gamma
    Ri = np.linalg.inv(np.eye(m) - Dg.T @ Dg)          # R = gamma^2 I - D'D, scaled by gamma^2
    Ah = A + B @ Ri @ Dg.T @ Cg
    H = np.block([[Ah, B @ Ri @ B.T], [-Cg.T @ (np.eye(p) + Dg @ Ri @ Dg.T) @ Cg, -Ah.T]])
    Hb = sla.matrix_balance(H, permute=False)[0]
    ev = np.linalg.eigvals(Hb)
    near = (np.abs(ev.real) <= imag_tol * np.linalg.norm(Hb, 1)) & (ev.imag >= 0)
    return np.sort(ev.imag[near])


def bb_hinf(sys, rtol=1e-12, imag_tol=1e-8, maxit=100):
    """Independent H-inf norm (stable sys): level gamma = (1 + 2 rtol) lo is above the norm iff
    H(gamma) has no imaginary eigenvalue *that is a crossing*: candidates with a relatively
    small real part are confirmed by sigma_max at them and at the midpoints between them (a
    lightly damped pole's Hamiltonian eigenvalues are near the axis without being crossings)."""
    A, B, C, D = _balanced_abcd(sys)
    poles = np.linalg.eigvals(A)
    start = [0.0, *np.abs(poles.imag), *np.abs(poles)]
    lo = max([np.linalg.norm(D, 2)] + [_sigma_lu(A, B, C, D, w) for w in start])
    for _ in range(maxit):
        g = lo * (1 + 2 * rtol)
        w = _crossings(A, B, C, D, g, imag_tol)
        if w.size == 0:
            return lo
        pts = list(w) + list(0.5 * (w[:-1] + w[1:]))
        pos = w[w > 0]
        pts += list(np.sqrt(pos[:-1] * pos[1:]))
        new = max(_sigma_lu(A, B, C, D, x) for x in pts)
        if new <= g:   # near-axis eigenvalues, but no frequency where sigma_max exceeds g
            return max(lo, new)
        lo = new
    raise AssertionError("Boyd-Balakrishnan iteration did not converge")


def gramian_h2_modal(sys):
    """Independent H2 norm (stable, strictly proper part): Gramian in A's eigenvector basis."""
    import scipy.linalg as sla

    A, B, C, _ = _balanced_abcd(sys)
    lam, V = sla.eig(A)
    Bt = np.linalg.solve(V, B)
    Ct = C @ V
    X = -(Bt @ Bt.conj().T) / (lam[:, None] + lam.conj()[None, :])
    return float(np.sqrt(np.real(np.trace(Ct @ X @ Ct.conj().T))))


def _modal_mode(w, zeta, gain=1.0):
    """gain * w^2 / (s^2 + 2 zeta w s + w^2) as [[-zeta w, w_d], [-w_d, -zeta w]] (real Schur)."""
    wd = w * np.sqrt(1 - zeta**2)
    A = np.array([[-zeta * w, wd], [-wd, -zeta * w]])
    # C (sI - A)^-1 B = w^2 / (s^2 + 2 zeta w s + w^2) with B = [0, w^2 / wd], C = [1, 0]
    return ct.ss(A, [[0.0], [gain * w * w / wd]], [[1.0, 0.0]], 0.0)


def _peak_second_order(zeta):
    return 1.0 / (2 * zeta * np.sqrt(1 - zeta**2))


# -- the measured failures, one named test each ---------------------------------------------
def test_issue10_lightly_damped_1e10_has_finite_hinf_norm_5e9():
    """1/(s^2 + 2e-10 s + 1) was 'unstable' (inf) under the absolute 1e-9 floor; true norm 5e9.
    Companion realization: its computed eigenvalues' real parts are ~1e-7 accurate (eps/zeta),
    so 1e-6 is what the data allows; modal realization: the real Schur form keeps the real
    part, 1e-9."""
    exact = _peak_second_order(1e-10)
    assert is_stable(ct.tf(1, [1, 2e-10, 1]))
    assert hinf_norm(ct.tf(1, [1, 2e-10, 1])) == pytest.approx(exact, rel=1e-6)
    assert hinf_norm(_modal_mode(1.0, 1e-10)) == pytest.approx(exact, rel=1e-9)
    assert bb_hinf(_modal_mode(1.0, 1e-10)) == pytest.approx(exact, rel=1e-9)


def test_issue10_slow_first_order_1e12_has_hinf_norm_1():
    """1/(1e12 s + 1) returned inf (pole -1e-12 under an absolute floor); true norm 1 at w=0."""
    G = ct.tf(1, [1e12, 1])
    assert is_stable(G)
    assert hinf_norm(G) == pytest.approx(1.0, rel=1e-12)
    assert h2_norm(G) == pytest.approx(np.sqrt(1 / 2e12), rel=1e-10)
    assert bb_hinf(ct.ss(G)) == pytest.approx(1.0, rel=1e-12)


def test_issue10_h2_feedthrough_1e12_is_genuine_not_roundoff():
    """D = 1e-12 on 1/(s+1) (gain 1) made h2_norm finite (absolute 1e-9 threshold). Rule now:
    round-off iff max|D| <= D_ROUNDOFF_RTOL (1e-13) x ||C (sI-A)^-1 B||_inf; both sides, and the
    decision follows the units of inputs/outputs and ignores those of time."""
    base = ct.ss(-1.0, 1.0, 1.0, 0.0)
    assert h2_norm(ct.ss(-1.0, 1.0, 1.0, 1e-12)) == float("inf")
    rt = norms.D_ROUNDOFF_RTOL
    for out_scale, time_scale in [(1.0, 1.0), (1e-6, 1.0), (1e6, 1e-6), (1e-3, 1e6)]:
        # out_scale * G(s / time_scale): gain out_scale, H2 norm out_scale sqrt(time_scale / 2)
        a, b, c = -time_scale, time_scale, out_scale
        h2 = out_scale * np.sqrt(time_scale / 2)
        assert h2_norm(ct.ss(a, b, c, 0.5 * rt * out_scale)) == pytest.approx(h2, rel=1e-12)
        assert h2_norm(ct.ss(a, b, c, 2.0 * rt * out_scale)) == float("inf")
        assert h2_norm(ct.ss(a, b, c, 1e-12 * out_scale)) == float("inf")
        assert h2_norm(ct.ss(a, b, c, 1e-12 * out_scale), strictly_proper=True) == pytest.approx(h2, rel=1e-12)
    assert norms.d_roundoff_tolerance(base) == pytest.approx(rt, rel=1e-12)


def _slow_light_mode_system(seed, n=60, fast=10.0, w0=1e-3, zeta=1e-4, ratio=1.001):
    """n random stable states (poles ~fast rad/s) plus a mode at w0 rad/s, damping zeta, whose
    narrow peak is `ratio` x the random part's norm, all mixed by an orthogonal state change."""
    import scipy.linalg as sla

    r = np.random.default_rng(seed)
    A = r.standard_normal((n, n)) / np.sqrt(n)
    A = fast * (A - (np.max(np.linalg.eigvals(A).real) + 0.05) * np.eye(n))
    B, C = fast * r.standard_normal((n, 2)), r.standard_normal((2, n))
    D = 0.1 * r.standard_normal((2, 2))
    k = ratio * bb_hinf(ct.ss(A, B, C, D)) * 2 * zeta      # peak of the mode ~ k / (2 zeta)
    Am = np.array([[0.0, w0], [-w0, -2 * zeta * w0]])
    Q = np.linalg.qr(r.standard_normal((n + 2, n + 2)))[0]
    AA = sla.block_diag(A, Am)
    BB = np.vstack([B, [[0.0, 0.0], [w0 * k, 0.0]]])
    CC = np.hstack([C, [[1.0, 0.0], [0.0, 0.0]]])
    return ct.ss(Q.T @ AA @ Q, Q.T @ BB, CC @ Q, D)


@pytest.mark.parametrize("seed", [2, 5, 0, 1])
def test_issue10_hinf_narrow_low_frequency_peak_on_62_states(seed):
    """AB13DD alone (the former hinf_norm) under-read seed 2 by 6.4e-4 and seed 5 by 1.9e-6:
    its peak frequency is only sqrt(eps) accurate on a peak of relative width 1e-4."""
    G = _slow_light_mode_system(seed)
    ref = bb_hinf(G)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # AB13DD's miss is reported
        assert hinf_norm(G) == pytest.approx(ref, rel=1e-6)


def test_issue10_hinf_narrow_low_frequency_peak_on_141_states():
    G = _slow_light_mode_system(2, n=139)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert hinf_norm(G) == pytest.approx(bb_hinf(G), rel=1e-6)


def _plant_with_mode(zeta, w=1.0):
    """plant_unstable_first_order plus an open-loop mode (w, zeta) driven by w and seen in z_inf;
    u = -3 y puts the first-order pole at -2 and leaves the mode alone."""
    M = _modal_mode(w, zeta)
    A = np.block([[np.ones((1, 1)), np.zeros((1, 2))], [np.zeros((2, 1)), M.A]])
    B = np.block([[np.ones((1, 1)), np.ones((1, 1))], [M.B, np.zeros((2, 1))]])
    C = np.block([[np.ones((1, 1)), M.C], [np.zeros((1, 3))], [np.ones((1, 1)), np.zeros((1, 2))]])
    D = np.array([[0.0, 0.0], [0.0, 0.1], [0.0, 0.0]])
    return ct.ss(A, B, C, D)


@pytest.mark.parametrize("w", [1e-3, 1.0, 1e4])
def test_issue10_verify_rejects_loop_within_relative_margin_of_axis(w):
    """Closed-loop pole -1e-7 w +- j w: stable (is_stable), but within ROBUST_STABILITY_RTOL
    (1e-6) of the axis relative to its frequency, in any time unit: not robustly stable."""
    v = verify(_plant_with_mode(1e-7, w), -3.0, nz_inf=1, nz2=1)
    assert v.stable and v.robustly_stable is False and not v.ok
    assert v.least_damping == pytest.approx(1e-7, rel=1e-6)
    assert "not robustly stable" in v.summary()
    with pytest.raises(VerificationError, match="not robustly stable") as err:
        v.raise_if_failed()
    assert err.value.status == "not robustly stable"
    ok = verify(_plant_with_mode(1e-5, w), -3.0, nz_inf=1, nz2=1)   # other side of the margin
    assert ok.robustly_stable and ok.ok and ok.raise_if_failed() is ok
    assert verify(_plant_with_mode(1e-7, w), -3.0, nz_inf=1, robust_rtol=1e-8).ok


def test_issue10_verify_accepts_stiff_loop_with_slow_real_pole():
    """The margin is per pole: a W_s-like pole at -0.01 next to a controller pole at -1e7
    (|abscissa| / ||A|| = 1e-9, as on the beam loops) is robustly stable."""
    P = ct.ss(np.diag([1.0, -0.01]), [[1.0, 1.0], [1.0, 0.0]], [[1.0, 1.0], [0.0, 0.0], [1.0, 0.0]],
              [[0.0, 0.0], [0.0, 0.1], [0.0, 0.0]])
    K = ct.ss([[-1e7]], [[1e7]], [[-3.0]], [[0.0]])
    v = verify(P, K, nz_inf=1, nz2=1)
    assert v.stable and v.robustly_stable and v.ok
    assert v.fastest_pole > 1e6 and v.spectral_abscissa == pytest.approx(-0.01, rel=1e-6)


@pytest.mark.parametrize("bad", [dict(rtol=-1.0), dict(rtol=np.nan), dict(robust_rtol=-1e-6),
                                 dict(gamma1_bound=-1.0), dict(gamma2_bound=np.nan)])
def test_issue10_verify_bad_tolerances_named(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        verify(plant_unstable_first_order(), -3.0, nz_inf=1, nz2=1, **bad)


@pytest.mark.parametrize("call, name", [
    (lambda: hinf_norm(ct.tf(1, [1, 1]), rtol=0.0), "rtol"),
    (lambda: hinf_norm(ct.tf(1, [1, 1]), rtol=2.0), "rtol"),
    (lambda: h2_norm(ct.tf(1, [1, 1]), d_tol=-1.0), "d_tol"),
    (lambda: is_stable(ct.tf(1, [1, 1]), rtol=np.inf), "rtol"),
    (lambda: is_stable(ct.tf(1, [1, 1]), margin=np.nan), "margin"),
    (lambda: norms.d_roundoff_tolerance(ct.tf(1, [1, 1]), rtol=-1.0), "rtol"),
])
def test_issue10_bad_tolerances_named(call, name):
    with pytest.raises(ValueError, match=name):
        call()


# -- test classes against closed forms and the independent methods ---------------------------
@pytest.mark.parametrize("zeta", [1e-10, 1e-8, 1e-6, 1e-4, 1e-2])
@pytest.mark.parametrize("w", [1e-6, 1.0, 1e6])
def test_lightly_damped_against_closed_form_and_bb(w, zeta):
    G = _modal_mode(w, zeta)
    exact = _peak_second_order(zeta)
    assert hinf_norm(G) == pytest.approx(exact, rel=1e-9)
    assert bb_hinf(G) == pytest.approx(exact, rel=1e-9)
    assert h2_norm(G) == pytest.approx(np.sqrt(w / (4 * zeta)), rel=1e-9)
    assert gramian_h2_modal(G) == pytest.approx(np.sqrt(w / (4 * zeta)), rel=1e-9)
    if zeta >= 1e-6:   # companion form: accuracy ~eps/zeta (1e-6 at zeta 1e-10)
        tf = ct.tf([w * w], [1, 2 * zeta * w, w * w])
        assert hinf_norm(tf) == pytest.approx(exact, rel=1e-8)


@pytest.mark.parametrize("k", [1e-12, 1e-6, 1e6, 1e12])
def test_tiny_and_huge_gain(k):
    G = ct.ss(ct.tf([k * 4.0], [1.0, 0.4, 4.0]))        # w = 2, zeta = 0.1
    assert hinf_norm(G) == pytest.approx(k * _peak_second_order(0.1), rel=1e-9)
    assert h2_norm(G) == pytest.approx(k * np.sqrt(2.0 / 0.4), rel=1e-9)
    assert hinf_norm(G) == pytest.approx(bb_hinf(G), rel=1e-9)
    assert h2_norm(G) == pytest.approx(gramian_h2_modal(G), rel=1e-9)
    assert h2_norm(G) == pytest.approx(ct.system_norm(G, 2), rel=1e-7)   # third check, SLICOT


def test_slow_poles_1e6():
    G1 = ct.ss(ct.tf([1.0], [1e6, 1.0]))
    assert hinf_norm(G1) == pytest.approx(1.0, rel=1e-12)
    assert h2_norm(G1) == pytest.approx(np.sqrt(1 / 2e6), rel=1e-10)
    G2 = ct.ss(ct.tf([1e-12], [1.0, 2 * 0.01 * 1e-6, 1e-12]))   # w = 1e-6, zeta = 0.01
    assert hinf_norm(G2) == pytest.approx(_peak_second_order(0.01), rel=1e-9)
    assert hinf_norm(G2) == pytest.approx(bb_hinf(G2), rel=1e-9)
    assert h2_norm(G2) == pytest.approx(np.sqrt(1e-6 / 0.04), rel=1e-9)
    assert h2_norm(G2) == pytest.approx(gramian_h2_modal(G2), rel=1e-9)


def test_stiff_poles_1e6_and_1e6():
    """k1/(s + 1e-6) + k2/(s + 1e6) (peak at w = 0), and a lightly damped mode at 1e-6 rad/s
    next to a mode at 1e3 rad/s."""
    a, k = np.array([1e-6, 1e6]), np.array([1e-6, 3e6])
    G = ct.ss(np.diag(-a), np.ones((2, 1)), k[None, :], 0.0)
    assert hinf_norm(G) == pytest.approx(np.sum(k / a), rel=1e-12)
    assert bb_hinf(G) == pytest.approx(np.sum(k / a), rel=1e-12)
    exact2 = np.sqrt(sum(k[i] * k[j] / (a[i] + a[j]) for i in range(2) for j in range(2)))
    assert h2_norm(G) == pytest.approx(exact2, rel=1e-9)
    assert gramian_h2_modal(G) == pytest.approx(exact2, rel=1e-9)
    import scipy.linalg as sla

    # a mode at 1e-6 rad/s, damping 1e-3, next to one at 1e3 (next to 1e6 its real part would be
    # 4.5 eps ||A||, within round-off: test_stability_decision_invariant_to_time_and_state_units)
    M1, M2 = _modal_mode(1e-6, 1e-3), _modal_mode(1e3, 0.02)
    Gm = ct.ss(sla.block_diag(M1.A, M2.A), sla.block_diag(M1.B, M2.B), np.hstack([M1.C, 2 * M2.C]),
               np.zeros((1, 2)))
    ref = bb_hinf(Gm)   # the fast mode's DC gain 2 adds in quadrature at the slow resonance
    assert ref == pytest.approx(np.hypot(_peak_second_order(1e-3), 2.0), rel=1e-6)
    assert hinf_norm(Gm) == pytest.approx(ref, rel=1e-9)
    assert h2_norm(Gm) == pytest.approx(gramian_h2_modal(Gm), rel=1e-9)


@pytest.mark.parametrize("n", [30, 60, 100, 141])
def test_high_order_against_bb_and_modal_gramian(n):
    rng = np.random.default_rng(n)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    A -= (np.max(np.linalg.eigvals(A).real) + 0.05) * np.eye(n)
    G = ct.ss(A, rng.standard_normal((n, 3)), rng.standard_normal((2, n)), np.zeros((2, 3)))
    assert hinf_norm(G) == pytest.approx(bb_hinf(G), rel=1e-8)
    assert h2_norm(G) == pytest.approx(gramian_h2_modal(G), rel=1e-8)
    assert h2_norm(G) == pytest.approx(ct.system_norm(G, 2), rel=1e-7)


# -- unit invariance (property tests) --------------------------------------------------------
def _scaled(G, su, sy, sx, c):
    """Inputs x su, outputs x sy, states x diag(sx), time s -> s / c (G_new(s) = sy G(s/c) su)."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    T = np.diag(sx)
    Ti = np.diag(1.0 / sx)
    return ct.ss(c * Ti @ A @ T, c * Ti @ B * su, sy * C @ T, sy * D * su)


_log_scale = st.floats(-6.0, 6.0).map(lambda e: 10.0 ** e)


def _invariance_system(seed, kind):
    rng = np.random.default_rng(seed)
    if kind == "random":
        return random_stable(rng, 6, 2, 2, d=True)
    if kind == "light":
        return _modal_mode(1.0, 10.0 ** rng.uniform(-6, -2), gain=1.0)
    import scipy.linalg as sla
    M1, M2 = _modal_mode(1e-3, 0.01), _modal_mode(1e3, 0.05)    # stiff: 1e-3 and 1e3 rad/s
    return ct.ss(sla.block_diag(M1.A, M2.A, [[-1.0]]), np.vstack([M1.B, M2.B, [[1.0]]]),
                 np.hstack([M1.C, 3 * M2.C, [[0.5]]]), 0.0)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), kind=st.sampled_from(["random", "light", "stiff"]),
       su=_log_scale, sy=_log_scale, c=_log_scale,
       sx=st.lists(st.floats(-6.0, 6.0), min_size=6, max_size=6))
def test_norms_scale_exactly_with_units(seed, kind, su, sy, c, sx):
    """hinf(sy G(s/c) su) = sy su hinf(G), h2 = sy su sqrt(c) h2(G) within 1e-9, for any
    diagonal state scaling 1e-6..1e6; stable/unstable never flips."""
    G = _invariance_system(seed, kind)
    sxv = 10.0 ** np.array(sx[: G.nstates])
    Gs = _scaled(G, su, sy, sxv, c)
    assert is_stable(Gs) and is_stable(G)
    assert hinf_norm(Gs) == pytest.approx(su * sy * hinf_norm(G), rel=1e-9)
    assert h2_norm(Gs, strictly_proper=True) == pytest.approx(
        su * sy * np.sqrt(c) * h2_norm(G, strictly_proper=True), rel=1e-9)
    assert norms.least_damping(Gs) == pytest.approx(norms.least_damping(G), rel=1e-9)


@pytest.mark.parametrize("name, sys, stable", [
    ("double integrator", ct.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0), False),
    ("undamped 700 rad/s", ct.ss([[0, 700.0], [-700.0, 0]], [[0], [1]], [[1, 0]], 0), False),
    ("-1e-15 next to -1", ct.ss(np.diag([-1.0, -1e-15]), np.ones((2, 1)), np.ones((1, 2)), 0), False),
    # mode at 1e-6 rad/s, damping 1e-3, next to -1e6: real part 4.5 eps ||A||, round-off level
    ("light 1e-6 next to -1e6", ct.ss(np.block([[_modal_mode(1e-6, 1e-3).A, np.zeros((2, 1))],
                                                [np.zeros((1, 2)), -1e6 * np.ones((1, 1))]]),
                                      np.ones((3, 1)), np.ones((1, 3)), 0), False),
    ("light 1e-6 next to -1e3", ct.ss(np.block([[_modal_mode(1e-6, 1e-3).A, np.zeros((2, 1))],
                                                [np.zeros((1, 2)), -1e3 * np.ones((1, 1))]]),
                                      np.ones((3, 1)), np.ones((1, 3)), 0), True),
    ("+1e-9 unstable", ct.ss(np.diag([-1.0, 1e-9]), np.ones((2, 1)), np.ones((1, 2)), 0), False),
    ("damping 1e-10", _modal_mode(1.0, 1e-10), True),
    ("slow 1e-12 alone", ct.ss(-1e-12, 1.0, 1.0, 0.0), True),
    ("-1e-9 next to -1", ct.ss(np.diag([-1.0, -1e-9]), np.ones((2, 1)), np.ones((1, 2)), 0), True),
])
@pytest.mark.parametrize("c", [1e-6, 1e-3, 1.0, 1e3, 1e6])
def test_stability_decision_invariant_to_time_and_state_units(name, sys, stable, c):
    n = sys.nstates
    Gs = _scaled(sys, 1e3, 1e-3, np.logspace(-6, 6, n), c)
    assert is_stable(Gs) is stable and is_stable(sys) is stable
    assert (hinf_norm(Gs) < np.inf) is stable


# ---------------------------------------------------------------------------------------------
# frequency_response: Schur form + vectorised back substitution
# ---------------------------------------------------------------------------------------------
def test_frequency_response_partial_fractions_of_a_stiff_block_diagonal_system():
    """Poles from 1e-3 to 1e5 rad/s, two lightly damped pairs and a double integrator: the
    response equals the sum of its partial fractions, evaluated term by term, to 1e-11
    (at the 1e-4-damped resonance an eigenvalue error of eps |lambda| alone is 2e-12)."""
    poles = [-1e-3, -2.0, -1e5]
    pairs = [(1e-4, 36.4), (5e-3, 588.0)]         # (damping, natural frequency)
    blocks, Bs, Cs = [], [], []
    for p in poles:
        blocks.append(np.array([[p]]))
        Bs.append([[1.0]])
        Cs.append([[abs(p) ** 0.5]])
    for z, wn in pairs:
        wd = wn * np.sqrt(1 - z * z)
        blocks.append(np.array([[-z * wn, wd], [-wd, -z * wn]]))
        Bs.append([[0.0], [1.0]])
        Cs.append([[1.0, 0.0]])
    blocks.append(np.array([[0.0, 1.0], [0.0, 0.0]]))       # 1/s^2
    Bs.append([[0.0], [1.0]])
    Cs.append([[1.0, 0.0]])
    A = sla.block_diag(*blocks)
    B, C = np.vstack(Bs), np.hstack(Cs)
    G = ct.ss(A, B, C, [[0.5]])
    w = np.concatenate([np.logspace(-4, 6, 301), [36.4 * np.sqrt(1 - 2e-8), 588.0]])
    s = 1j * w
    exact = 0.5 + sum(abs(p) ** 0.5 / (s - p) for p in poles) + 1.0 / s ** 2
    for z, wn in pairs:
        wd = wn * np.sqrt(1 - z * z)
        # factored: (s + z wn)^2 + wd^2 cancels to eps / z at the resonance
        exact = exact + wd / ((s + z * wn - 1j * wd) * (s + z * wn + 1j * wd))
    got = norms.frequency_response(G, w)
    assert got.shape == (w.size, 1, 1)
    np.testing.assert_allclose(got[:, 0, 0], exact, rtol=1e-11)


def test_frequency_response_matches_python_control_on_random_mimo_systems():
    rng = np.random.default_rng(3)
    for n, ny, nu in ((1, 1, 1), (5, 2, 3), (12, 3, 2)):
        G = ct.rss(n, ny, nu, strictly_proper=False)
        G = ct.ss(G.A, G.B, G.C, rng.standard_normal((ny, nu)))
        w = np.logspace(-2, 3, 57)
        ref = np.moveaxis(np.asarray(G(1j * w, squeeze=False)), -1, 0)
        np.testing.assert_allclose(norms.frequency_response(G, w), ref, rtol=1e-8, atol=1e-12)


def test_frequency_response_static_gain_transfer_function_and_bad_input():
    static = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[1.0, -2.0]])
    np.testing.assert_array_equal(norms.frequency_response(static, [0.0, 5.0]),
                                  [[[1.0, -2.0]], [[1.0, -2.0]]])
    tf = ct.tf([1.0], [1.0, 1.0])
    assert norms.frequency_response(tf, [1.0])[0, 0, 0] == pytest.approx(0.5 - 0.5j, rel=1e-14)
    with pytest.raises(ValueError, match="omega must be a 1-D array"):
        norms.frequency_response(tf, [[1.0]])
    with pytest.raises(ValueError, match="omega must be a 1-D array"):
        norms.frequency_response(tf, [np.nan])
    with pytest.raises(ValueError, match="continuous-time"):
        norms.frequency_response(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1), [1.0])


def test_transmission_zeros_polished_to_the_closed_form():
    """Known zeros (two lightly damped pairs) of a badly scaled realization: the polished
    zeros match them to 1e-10 relative and never move further than the pencil's."""
    import control as ct_

    from paperlib.norms import transmission_zeros

    zeros = [complex(-0.005 * w, w * np.sqrt(1 - 0.005**2)) for w in (5000.0, 9000.0)]
    zeros = zeros + [z.conjugate() for z in zeros]
    poles = [-1e3, -3e3, -1e4, -2e4, -3e4]
    G = ct_.ss(ct_.zpk(zeros, poles, 1e10))
    T = np.diag(np.logspace(-4, 4, G.nstates))
    bad = ct_.ss(np.linalg.solve(T, G.A @ T), np.linalg.solve(T, G.B), G.C @ T, G.D)
    got = transmission_zeros(bad)
    raw = np.asarray(bad.zeros())
    for z in zeros:
        i = int(np.argmin(np.abs(got - z)))
        assert abs(got[i] - z) <= 1e-10 * abs(z)
        assert abs(got[i] - z) <= abs(raw[int(np.argmin(np.abs(raw - z)))] - z) + 1e-12 * abs(z)


def test_transmission_zeros_of_the_beam_do_not_move_with_round_off():
    import control as ct_

    from paperlib.beam import BeamParams, plant
    from paperlib.norms import transmission_zeros

    sub = plant(BeamParams(m=0.0, zeta=0.005), n_modes=10)["p_tip", "u"]
    ref = transmission_zeros(sub)
    rng = np.random.default_rng(1)
    A = np.asarray(sub.A) * (1 + 1e-15 * rng.standard_normal(sub.A.shape))
    noisy = transmission_zeros(ct_.ss(A, sub.B, sub.C, sub.D))
    moved = [np.min(np.abs(noisy - z)) / abs(z) for z in ref]
    assert ref.size == noisy.size and max(moved) < 1e-11, max(moved)
    # the pencil zeros alone move by about 1e-5 here (what the polishing is for)
    raw0, raw1 = np.asarray(sub.zeros()), np.asarray(ct_.ss(A, sub.B, sub.C, sub.D).zeros())
    assert max(np.min(np.abs(raw1 - z)) / abs(z) for z in raw0) > 1e-9
    with pytest.raises(ValueError, match="SISO"):
        transmission_zeros(ct_.rss(2, 2, 1))
