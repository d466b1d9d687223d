"""Scaling from a probe solve: z rescaled so the levels are O(1), X and Y balanced.

The probe is the LMI problem itself solved loosely; its levels and Lyapunov variables give a
uniform z factor and a state transformation (:func:`_lyapunov_transform`). Both are kept by
the :class:`~paperlib.synthesis.engine.Synthesizer` that ran the probe.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import InfeasibleError, SolverError, SynthesisError
from .lmis import _Structure, _values
from .options import (LEVEL_RANGE, PROBE_OPTIONS, PROBE_TOL, PROBE_WEIGHTS, PROBE_Z_FACTORS,
                      XB_COND_MAX, SynthesisOptions)
from .preprocess import _Plant, _Spec, _state_transformed, _with_probe_scaling
from .solver import _solve_with_retries


def _level_rescaled(pl: _Plant, sol: dict[str, np.ndarray]) -> _Plant | None:
    """Plant with z scaled so that the larger scaled level is 1, or None if it is O(1).

    With levels of 1e4 (gamma ~ 100) the Lyapunov variables reach 1e6 and the solver's
    relative feasibility tolerance lets [[Y, I], [I, X]] lose definiteness (measured on random
    plants: every candidate then failed verification); scaling all of z by one factor keeps
    the ratio of the two objectives and the optimal controller.
    """
    level = max(float(sol.get("mu", 0.0)), float(sol.get("nu", 0.0)))
    if level <= 0 or LEVEL_RANGE[0] <= level <= LEVEL_RANGE[1]:
        return None
    return dataclasses.replace(pl, zs=float(pl.zs / np.sqrt(level)))


def _lyapunov_transform(sol: dict[str, np.ndarray]) -> np.ndarray | None:
    """State transformation x = T x' balancing X and Y, or None if they are well conditioned.

    Under x = T x' the variables become X' = T^T X T and Y' = T^-1 Y T^-T. With Y = R R^T and
    R^T X R = U S^2 U^T, T = R U S^-1/2 gives X' = Y' = S (the balancing of Gramians, applied
    to the LMI's Lyapunov variables). On unstable random plants the optimum had X up to 1e6
    with Y down to 1e-4; the solver's relative tolerance then lost [[Y, I], [I, X]] > 0 and
    every reconstructed controller failed verification (28 of 60 random designs); balanced,
    58 of 60 verified.
    """
    X, Y = (sol["X"] + sol["X"].T) / 2, (sol["Y"] + sol["Y"].T) / 2
    n = X.shape[0]
    ev = np.linalg.eigvalsh(np.block([[Y, np.eye(n)], [np.eye(n), X]]))
    if ev[0] > 0 and ev[-1] / ev[0] < XB_COND_MAX:
        return None
    return _balancing(X, Y)


def _balancing(X: np.ndarray, Y: np.ndarray) -> np.ndarray | None:
    """T with T^T X T = T^-1 Y T^-T diagonal (see :func:`_lyapunov_transform`), or None if
    X or Y is not positive definite."""
    ey, Vy = np.linalg.eigh(Y)
    if ey[0] <= 0:
        return None
    R = Vy * np.sqrt(ey)
    ex, U = np.linalg.eigh(R.T @ X @ R)
    if ex[0] <= 0:
        return None
    return R @ U * ex ** -0.25


def _probe_key(pl: _Plant, spec: _Spec, opts: SynthesisOptions) -> bytes:
    parts = [np.ascontiguousarray(getattr(pl, k)).tobytes()
             for k in ("A", "B1", "B2", "C1", "D11", "D12", "C2", "D21", "zc")]
    used = tuple(getattr(opts, k) for k in PROBE_OPTIONS)
    return b"|".join([repr((spec, used, pl.A.shape)).encode()] + parts)


def _scaled_by_probe(owner, pl: _Plant, spec: _Spec, base: dict, opts: SynthesisOptions
                     ) -> tuple[_Plant, int, float]:
    """Level (z) scaling and Lyapunov balancing of the plant, from a loose probe solve.

    ``owner`` is the :class:`~paperlib.synthesis.engine.Synthesizer` that keeps compiled
    problems and probes. The probe is the problem itself solved at
    :data:`~paperlib.synthesis.options.PROBE_TOL`, with the LMI margins of the main solve
    (not ten times the probe's tolerance: a margin of 1e-4 distorted the probe's X, Y where
    the LMIs' natural scale is small, and the balancing taken from them left the optimum of
    COMPleib's ROC2 H-inf problem 14.9 % above its reference, AC7's 3.0 %; with the main
    margin 1.9 % and 2.2 %, and the library's fraction within 0.5 % rose from 95.5 % to
    97.4 %); only its levels and X, Y are used. A probe of a canonical problem (unit
    weights) cached for a whole sweep was tried first: at weights (0.95, 0.05) its balancing left the main solve creeping to the
    iteration limit and the retry returned a point 14 % worse than a known feasible one. The
    result is kept by ``owner`` per (plant, problem, solver options), so a repeated call on
    the same synthesizer gives the same design as a fresh one, and in ``owner.store`` if it
    has one (:class:`~paperlib.synthesis.store.DesignStore`), so the other processes of a run
    (sweep workers, notebooks) read it instead of solving it again. A sweep over the Lyapunov scale may share one probe on purpose
    (``probe_lyapunov_scale``). A failed probe leaves the plant as it is (the main solve then
    reports its own failure).
    """
    key = _probe_key(pl, spec, opts)
    if key not in owner.probes and owner.store is not None:
        stored = owner.store.load_probe(key)   # another process of the run computed it
        if stored is not None:
            owner.probes[key] = stored
    if key in owner.probes:
        return _with_probe_scaling(pl, *owner.probes[key]), 0, 0.0
    prob = owner.problem(_Structure(conditioning=False, **base))
    popts = dataclasses.replace(opts, solver_tol=max(PROBE_TOL, opts.solver_tol), gap_tol=None,
                                margin=opts.lmi_margin)
    iters, t_solve, zs, T = 0, 0.0, pl.zs, None
    try:
        for step in ("level", "lyapunov"):
            att, work = None, None
            # before the level step the levels may be far from 1: try smaller objective
            # weights if the first fails (SGC's plant realized from its transfer function:
            # every solve failed at weight 10 and 1 from the unscaled start, 0.1 worked), and
            # smaller z scales if the solver calls the LMIs infeasible (impossible without a
            # cap: the level is free; COMPleib's FS, H-inf level 7.8e4, was "infeasible" in
            # 10 iterations at every weight)
            tries = [(z, w) for z in PROBE_Z_FACTORS for w in PROBE_WEIGHTS]
            for k, (zf, weight) in enumerate(tries if step == "level" else [(1.0, PROBE_WEIGHTS[0])]):
                work = _with_probe_scaling(pl, zs * zf, T)
                try:
                    att = _solve_with_retries(prob, _values(work, spec, popts, weight), popts,
                                              "probe")
                    break
                except (SolverError, InfeasibleError):
                    if step != "level" or k == len(tries) - 1:
                        raise
            iters, t_solve = iters + att.iterations, t_solve + att.solve_time
            zs = work.zs
            sol = prob.values()
            Tn = _lyapunov_transform(sol)
            T = Tn if T is None else (T if Tn is None else T @ Tn)
            new = _level_rescaled(work, sol) if step == "level" else None
            if new is None:
                break
            zs = new.zs
    except SynthesisError:
        if T is None:
            zs = pl.zs
    owner.probes[key] = (zs, T)
    if owner.store is not None:
        owner.store.save_probe(key, (zs, T))
    return _with_probe_scaling(pl, zs, T), iters, t_solve


def _balanced_at(pl: _Plant, sol: dict[str, np.ndarray]) -> _Plant | None:
    """``pl`` in the state coordinates that balance the solution's own X and Y, for the
    optimisation stage's re-solve (:func:`~paperlib.synthesis.engine._resolved`); None if
    X or Y is not positive definite. Unlike the probe's balancing
    (:func:`_lyapunov_transform`) it is applied whatever the conditioning of
    [[Y, I], [I, X]]: on COMPleib's AC7 (H-inf) a re-solve in coordinates with cond(T) = 4
    lowered the optimum by 2 %. The level factor and the recorded
    :class:`~paperlib.synthesis.records.Scaling` stay the probe's.
    """
    X, Y = (sol["X"] + sol["X"].T) / 2, (sol["Y"] + sol["Y"].T) / 2
    T = _balancing(X, Y)
    return None if T is None else _state_transformed(pl, T)
