"""Tests of paperlib.sweeps: ordering, parallel == serial, failure recording, refinement."""
from __future__ import annotations

import dataclasses
import math
import os

import control as ct
import numpy as np
import pytest

from paperlib import sweeps
from paperlib.synthesis import InfeasibleError, h2hinfsyn_lmi


def small_plant() -> ct.StateSpace:
    """2-state plant, inputs [w1, w2, u], outputs [z_inf; z_2; y] (one row each)."""
    A = np.array([[0.0, 1.0], [-2.0, -0.5]])
    B1 = np.array([[0.0, 0.0], [1.0, 0.0]])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 1.0]])
    D11 = np.zeros((2, 2))
    D12 = np.array([[0.0], [0.5]])
    C2 = np.array([[1.0, 0.0]])
    D21 = np.array([[0.0, 0.1]])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[D11, D12], [D21, np.zeros((1, 1))]])
    return ct.ss(A, B, C, D, inputs=["w1", "w2", "u"], outputs=["z1", "z2", "y"])


KW = dict(condition=False)
STRIP = ("wall_time", "solve_time")


def _core(p: sweeps.SweepPoint) -> dict:
    d = dataclasses.asdict(p)
    return {k: v for k, v in d.items() if k not in STRIP}


def test_pareto_order_and_parallel_equals_serial():
    P = small_plant()
    a1 = [0.9, 0.1, 0.5, 0.3]
    par = sweeps.pareto_sweep(P, 1, 1, 1, a1, processes=2, **KW)
    ser = sweeps.pareto_sweep(P, 1, 1, 1, a1, processes=1, **KW)
    assert [p.parameter for p in par] == a1
    assert [_core(p) for p in par] == [_core(p) for p in ser]
    for p in par:
        assert p.ok and p.lyapunov_scale == 1.0 and math.isclose(p.alpha1 + p.alpha2, 1.0)
        assert p.index_bound == pytest.approx(p.alpha1 * p.gamma1_bound ** 2
                                              + p.alpha2 * p.gamma2_bound ** 2)
        assert p.index_achieved <= p.index_bound * (1 + 2e-3)
    # the trade-off: more weight on gamma1 gives a smaller gamma1 bound
    by_a1 = sorted(par, key=lambda p: p.parameter)
    assert by_a1[0].gamma1_bound >= by_a1[-1].gamma1_bound


def test_point_matches_direct_design():
    P = small_plant()
    (p,) = sweeps.alpha_sweep(P, 1, 1, 1, [0.7], weights=(0.6, 0.4), processes=1,
                              progress=False, **KW)
    d = h2hinfsyn_lmi(P, 1, 1, 1, weights=(0.6, 0.4), lyapunov_scale=0.7,
                      probe_lyapunov_scale=1.0, **KW)   # the sweep's shared probe
    assert p.parameter == 0.7 and p.lyapunov_scale == 0.7
    assert p.gamma1_bound == d.gamma1_bound and p.gamma2_bound == d.gamma2_bound


@pytest.mark.parametrize("start_method", ["fork", "spawn"])
def test_alpha_sweep_start_methods(start_method):
    P = small_plant()
    alphas = [2.0, 0.5, 1.0]
    par = sweeps.alpha_sweep(P, 1, 1, 1, alphas, processes=2, progress=False,
                             start_method=start_method, **KW)
    ser = sweeps.alpha_sweep(P, 1, 1, 1, alphas, processes=1, progress=False, **KW)
    assert [p.parameter for p in par] == alphas
    assert [_core(p) for p in par] == [_core(p) for p in ser]


def _fake_design(P, nmeas, ncon, nz2, weights, lyapunov_scale, **kw):
    """Closed-form 'design': index minimal at alpha = 0.73; fails for alpha > 5."""
    if lyapunov_scale > 5:
        raise InfeasibleError("fake failure", status="infeasible")
    a = lyapunov_scale
    g1 = 0.2 + 0.1 * (math.log(a) - math.log(0.73)) ** 2
    g2 = 0.3 + 0.1 * (math.log(a) - math.log(0.73)) ** 2

    class D:
        gamma1_bound, gamma2_bound, gamma1, gamma2 = g1, g2, 0.9 * g1, 0.9 * g2
        status, wall_time, solve_time = "optimal", 0.01, 0.005
    return D()


def test_failures_recorded_in_order(monkeypatch):
    monkeypatch.setattr(sweeps, "design_function", _fake_design)
    alphas = [0.5, 6.0, 1.0, 7.0]
    for processes in (1, 2):   # fork workers inherit the patched module attribute
        pts = sweeps.alpha_sweep(None, 1, 1, 1, alphas, processes=processes, progress=False,
                                 start_method="fork")
        assert [p.parameter for p in pts] == alphas
        assert [p.ok for p in pts] == [True, False, True, False]
        bad = sweeps.failed(pts)
        assert all(p.error.startswith("InfeasibleError: fake failure") for p in bad)
        assert all(p.status == "infeasible" and p.index_bound is None and p.gamma1 is None
                   for p in bad)
        assert sweeps.best_point(pts).parameter == 0.5 or sweeps.best_point(pts).parameter == 1.0


def test_refine_finds_minimum(monkeypatch):
    monkeypatch.setattr(sweeps, "design_function", _fake_design)
    best = sweeps.refine_alpha(None, 1, 1, 1, alpha0=0.7, bracket=(0.6, 0.8), tol=1e-4)
    assert best.parameter == pytest.approx(0.73, abs=5e-4)
    assert best.index_bound <= _fake_index(0.7)
    with pytest.raises(ValueError):
        sweeps.refine_alpha(None, 1, 1, 1, alpha0=0.9, bracket=(0.6, 0.8))


def _fake_index(a):
    d = _fake_design(None, 1, 1, 1, (0.6, 0.4), a)
    return 0.6 * d.gamma1_bound ** 2 + 0.4 * d.gamma2_bound ** 2


def test_progress_bar_deterministic(monkeypatch, capsys):
    monkeypatch.setattr(sweeps, "design_function", _fake_design)
    sweeps.alpha_sweep(None, 1, 1, 1, [0.5, 1.0], processes=1, progress=True)
    err1 = capsys.readouterr().err
    sweeps.alpha_sweep(None, 1, 1, 1, [0.5, 1.0], processes=1, progress=True)
    err2 = capsys.readouterr().err
    assert err1 == err2 and "2/2" in err1
    sweeps.alpha_sweep(None, 1, 1, 1, [0.5], processes=1, progress=False)
    assert capsys.readouterr().err == ""


def test_input_validation():
    P = small_plant()
    with pytest.raises(ValueError):
        sweeps.pareto_sweep(P, 1, 1, 1, [1.5], processes=1)
    with pytest.raises(ValueError):
        sweeps.alpha_sweep(P, 1, 1, 1, [0.0], processes=1, progress=False)
    with pytest.raises(ValueError):
        sweeps.alpha_sweep(P, 1, 1, 1, [1.0], processes=0, progress=False)
    with pytest.raises(TypeError):
        sweeps.pareto_sweep(P, 1, 1, 1, [0.5], processes=1, lyapunov_scale=2.0)


def _marking_design(P, nmeas, ncon, nz2, weights, lyapunov_scale, synthesizer=None, **kw):
    """A 'design' whose status names its process and whether its synthesizer was used before."""
    used = getattr(synthesizer, "used_before", False)
    synthesizer.used_before = True

    class D:
        gamma1_bound = gamma2_bound = gamma1 = gamma2 = 0.5
        status = f"{os.getpid()}:{'used' if used else 'fresh'}"
        wall_time, solve_time = 0.01, 0.005
    return D()


def test_every_point_is_designed_by_a_worker_on_its_own_synthesizer(monkeypatch):
    """No point is designed in the parent (its probe would be serial time): each forked
    worker starts from a fresh synthesizer and re-uses it for its later points."""
    monkeypatch.setattr(sweeps, "design_function", _marking_design)
    pts = sweeps.alpha_sweep(None, 1, 1, 1, [0.5, 1.0, 2.0, 4.0, 8.0], processes=2,
                             progress=False, start_method="fork")
    assert [p.parameter for p in pts] == [0.5, 1.0, 2.0, 4.0, 8.0]
    marks = [p.status.split(":") for p in pts]
    assert str(os.getpid()) not in {pid for pid, _ in marks}
    for pid in {pid for pid, _ in marks}:   # per worker, in the order it took its points
        assert [m for q, m in marks if q == pid] == \
            ["fresh"] + ["used"] * (sum(q == pid for q, _ in marks) - 1)


def test_a_worker_that_cannot_start_fails_the_sweep_instead_of_hanging(monkeypatch):
    """multiprocessing respawns a worker whose initializer raises, forever; a plant that the
    workers cannot unpack fails the sweep in the parent, before any worker starts."""
    def broken(packed):
        raise ValueError("cannot unpack")

    monkeypatch.setattr(sweeps, "unpack_statespace", broken)
    started = []
    monkeypatch.setattr(sweeps, "_pool", lambda *a, **k: started.append(a))
    with pytest.raises(RuntimeError, match="a sweep worker could not start"):
        sweeps.alpha_sweep(None, 1, 1, 1, [0.5, 1.0], processes=2, progress=False,
                           start_method="fork")
    assert started == []


def test_a_worker_whose_initializer_fails_raises_in_its_first_task(monkeypatch):
    """The workers' own guard (for failures the parent cannot see first): the initializer
    keeps the error and the first task raises it, instead of multiprocessing respawning the
    worker forever. Called directly, without a pool."""
    monkeypatch.setattr(sweeps, "unpack_statespace", lambda packed: 1 / 0)
    monkeypatch.setattr(sweeps, "_WORKER", {})
    sweeps._init_worker((), 1, 1, 1, {}, None)
    with pytest.raises(RuntimeError, match="a sweep worker could not start"):
        sweeps._worker_task((0.5, 0.6, 0.4, 0.5))
