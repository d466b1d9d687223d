"""Parameter sweeps of the mixed H2/H-inf design: Fig. 4 trade-off curve and the alpha search.

Paper sections 5-6:

- :func:`pareto_sweep` -- the trade-off curve of Fig. 4: minimise ``alpha1 gamma1^2 +
  alpha2 gamma2^2`` (eq. 29/34) with one Lyapunov matrix (``P2 = P_inf``, eq. 33) for a list
  of ``alpha1`` (``alpha2 = 1 - alpha1``);
- :func:`alpha_sweep` -- the linear search of section 6 over the Lyapunov scale
  ``P2 = alpha P_inf`` (eq. 40-41) at fixed weights;
- :func:`refine_alpha` -- a bounded scalar minimisation of the index bound around the best grid
  alpha (not in the paper; shows how much the 0.1 grid leaves).

Every point is one verified design (:func:`paperlib.synthesis.h2hinfsyn_lmi`). The points are
computed by a pool of worker processes; each worker keeps its compiled cvxpy problems (the
synthesis module caches them per problem structure), and the results come back in input order,
so a sweep gives the same list whatever the number of processes. A point whose design fails
(:class:`~paperlib.synthesis.SynthesisError`) is kept, with its error and ``None`` numbers; it
is never dropped nor turned into NaN. Warnings raised inside a design (e.g. cvxpy's
"Solution may be inaccurate" before a tolerance retry) are recorded in the point, not printed,
so notebook output stays deterministic.
"""
from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .synthesis import SynthesisError, Synthesizer, h2hinfsyn_lmi, mixed_index
from .synthesis.store import pack_statespace, unpack_statespace

__all__ = ["SweepPoint", "YoulaPoint", "pareto_sweep", "alpha_sweep", "refine_alpha",
           "youla_sweep", "start_youla_sweep", "PendingSweep", "successful",
           "failed", "best_point", "START_METHOD"]

#: Default multiprocessing start method. "fork" (Linux) starts workers without re-importing;
#: measured 27 s against 39 s for "spawn" on a 6-point sweep; both work (spawn: clean interpreters).
START_METHOD = "fork"

#: Environment set for spawned workers: one BLAS/OpenMP thread each (the pool is the
#: parallelism; two multi-threaded workers on two cores would oversubscribe them).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class SweepPoint:
    """One design of a sweep.

    Attributes
    ----------
    parameter : float
        The swept value (``alpha1`` for the Pareto sweep, ``alpha`` for the alpha sweep).
    alpha1, alpha2 : float
        Objective weights of eq. (34).
    lyapunov_scale : float
        ``alpha`` of ``P2 = alpha P_inf`` (1 for eq. 33).
    gamma1_bound, gamma2_bound : float or None
        LMI bounds (what the paper reports, Remark 2); None if the design failed.
    gamma1, gamma2 : float or None
        Achieved H-inf and H2 norms of the same controller.
    index_bound, index_achieved : float or None
        ``alpha1 gamma1^2 + alpha2 gamma2^2`` from the bounds and from the achieved norms.
    status : str
        Solver status, or the failure status.
    wall_time, solve_time : float
        Time of the design call and solver time inside it [s].
    error : str or None
        ``"<ErrorType>: <message>"`` of a failed design, None on success.
    warnings : tuple of str
        Distinct warning messages raised during the design (recorded, not printed).
    """

    parameter: float
    alpha1: float
    alpha2: float
    lyapunov_scale: float
    gamma1_bound: float | None
    gamma2_bound: float | None
    gamma1: float | None
    gamma2: float | None
    index_bound: float | None
    index_achieved: float | None
    status: str
    wall_time: float
    solve_time: float
    error: str | None = None
    warnings: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True if the design succeeded (verified controller)."""
        return self.error is None


def successful(points: Iterable[SweepPoint]) -> list[SweepPoint]:
    """The points whose design succeeded, in order."""
    return [p for p in points if p.ok]


def failed(points: Iterable[SweepPoint]) -> list[SweepPoint]:
    """The points whose design failed, in order."""
    return [p for p in points if not p.ok]


def best_point(points: Iterable[SweepPoint], key: str = "index_bound") -> SweepPoint:
    """Successful point with the smallest ``key`` (first one on ties, i.e. deterministic)."""
    good = successful(points)
    if not good:
        raise ValueError("no successful point to choose from")
    return min(good, key=lambda p: getattr(p, key))


# --------------------------------------------------------------------------------------------
# one point (runs in the workers)
# --------------------------------------------------------------------------------------------
#: The design function; tests replace it (module attribute, looked up at call time).
design_function: Callable[..., Any] = h2hinfsyn_lmi

_WORKER: dict[str, Any] = {}


def _evaluate(P: Any, nmeas: int, ncon: int, nz2: int, parameter: float, a1: float, a2: float,
              alpha: float, kwargs: dict[str, Any], design: Callable[..., Any] | None = None,
              synthesizer: Synthesizer | None = None) -> SweepPoint:
    """One design of a sweep; ``synthesizer`` (one per process) re-uses compiled problems."""
    design = design_function if design is None else design
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            d = design(P, nmeas, ncon, nz2, weights=(a1, a2), lyapunov_scale=alpha,
                       synthesizer=synthesizer, **kwargs)
            error = None
        except SynthesisError as exc:
            d, error = None, f"{type(exc).__name__}: {exc}"
            status = getattr(exc, "status", None) or "error"
    messages = tuple(dict.fromkeys(str(w.message) for w in caught))
    if d is None:
        return SweepPoint(float(parameter), float(a1), float(a2), float(alpha), None, None, None,
                          None, None, None, status, time.perf_counter() - start, 0.0, error,
                          messages)
    g1b, g2b, g1, g2 = (None if v is None else float(v)
                        for v in (d.gamma1_bound, d.gamma2_bound, d.gamma1, d.gamma2))
    ib = None if None in (g1b, g2b) else mixed_index(a1, a2, g1b, g2b)
    ia = None if None in (g1, g2) else mixed_index(a1, a2, g1, g2)
    return SweepPoint(float(parameter), float(a1), float(a2), float(alpha), g1b, g2b, g1, g2,
                      ib, ia, str(d.status), float(d.wall_time), float(d.solve_time), None,
                      messages)


def _pack(P: Any) -> tuple:
    """Picklable form of a plant (:func:`paperlib.synthesis.store.pack_statespace`)."""
    import control as ct

    if isinstance(P, ct.TransferFunction):
        P = ct.ss(P)
    return pack_statespace(P)


def _init_worker(packed: tuple, nmeas: int, ncon: int, nz2: int, kwargs: dict[str, Any],
                 design: Callable[..., Any]) -> None:
    try:
        _WORKER.update(P=unpack_statespace(packed), nmeas=nmeas, ncon=ncon, nz2=nz2,
                       kwargs=kwargs, design=design, synthesizer=Synthesizer())
    except Exception as exc:  # noqa: BLE001 - a failing initializer makes multiprocessing
        _WORKER["init_error"] = exc   # respawn workers forever: the first task raises it


def _check_unpacks(packed: tuple) -> None:
    """Unpack the plant here first, as every worker's initializer will: a plant that cannot be
    unpacked fails the sweep before any worker starts.

    A worker whose initializer fails raises in its first task (:func:`_check_worker`), and
    the pool is then terminated with the exception; that teardown hung once in CI (pytest
    under the two parallel environments of ``.ci/run``, 2026-12-18: the main thread waiting
    on the pool's handler threads, no worker left), so the failure that can be detected
    without a worker is detected here.

    Raises
    ------
    RuntimeError
        "a sweep worker could not start", from the unpacking error.
    """
    try:
        unpack_statespace(packed)
    except Exception as exc:  # noqa: BLE001 - any failure here is the workers' failure too
        raise RuntimeError("a sweep worker could not start") from exc


def _check_worker() -> None:
    """Raise the worker's initialisation error in its first task (then the sweep fails)."""
    if "init_error" in _WORKER:
        raise RuntimeError("a sweep worker could not start") from _WORKER["init_error"]


def _worker_task(task: tuple[float, float, float, float]) -> SweepPoint:
    _check_worker()
    w = _WORKER
    return _evaluate(w["P"], w["nmeas"], w["ncon"], w["nz2"], *task, w["kwargs"], w["design"],
                     w["synthesizer"])


@contextlib.contextmanager
def _environment(env: dict[str, str]) -> Iterator[None]:
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _progress_bar(total: int, desc: str):
    """A deterministic tqdm bar on stderr: no rates or times, one line per update."""
    from tqdm.std import tqdm

    return tqdm(total=total, desc=desc, file=sys.stderr, mininterval=0, miniters=1, ncols=72,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt}", ascii=True)


def _check_processes(processes: object) -> None:
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise ValueError(f"processes = {processes!r} is out of range: allowed integer >= 1")


def _pool(processes: int, n_tasks: int, initializer: Callable[..., None], initargs: tuple,
          start_method: str | None):
    """The sweeps' one worker pool: ``start_method`` (default :data:`START_METHOD`), one
    BLAS thread per worker (:data:`WORKER_ENV` for spawned workers), at most one per task."""
    method = START_METHOD if start_method is None else start_method
    ctx = multiprocessing.get_context(method)
    with _environment(WORKER_ENV if method != "fork" else {}):
        return ctx.Pool(min(processes, n_tasks), initializer=initializer, initargs=initargs)


def _run_tasks(P: Any, nmeas: int, ncon: int, nz2: int,
               tasks: Sequence[tuple[float, float, float, float]], processes: int,
               kwargs: dict[str, Any], progress: bool, desc: str,
               start_method: str | None) -> list[SweepPoint]:
    _check_processes(processes)
    bar = _progress_bar(len(tasks), desc) if progress else None
    out: list[SweepPoint] = []
    try:
        if processes == 1 or len(tasks) <= 1:
            owner = Synthesizer()   # compiled problems and probes shared by this run only
            for task in tasks:
                out.append(_evaluate(P, nmeas, ncon, nz2, *task, kwargs, synthesizer=owner))
                if bar is not None:
                    bar.update(1)
        else:
            # no point is designed here first: each worker compiles its problems and probes
            # on its own, in parallel (the same design: a fresh synthesizer gives the used
            # one's result). Designing one point in the parent for the workers to inherit
            # (until 2026-12-18) made that probe and solve serial. Measured on the beam's
            # 20-point alpha sweep (alpha 0.1:0.5:9.6, shared probe): 8.05 s with the
            # parent's point (1.6 s of it serial) against 12.49 s serial, 1.55x; without it
            # 6.19 s against 11.53 s, 1.86x (the duplicated probe runs on the idle worker)
            packed = _pack(P)
            _check_unpacks(packed)
            pool = _pool(processes, len(tasks), _init_worker,
                         (packed, nmeas, ncon, nz2, kwargs, design_function), start_method)
            with pool:
                # imap keeps input order; chunksize 1 balances designs of unequal cost
                for point in pool.imap(_worker_task, tasks, chunksize=1):
                    out.append(point)
                    if bar is not None:
                        bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return out


def _weights(alpha1: float) -> tuple[float, float]:
    a1 = float(alpha1)
    if not (math.isfinite(a1) and 0.0 <= a1 <= 1.0):
        raise ValueError(f"alpha1 = {alpha1!r} is out of range: allowed [0, 1]")
    return a1, 1.0 - a1


# --------------------------------------------------------------------------------------------
# public sweeps
# --------------------------------------------------------------------------------------------
def pareto_sweep(P: Any, nmeas: int, ncon: int, nz2: int, alpha1_values: Iterable[float],
                 processes: int = 2, progress: bool = False, start_method: str | None = None,
                 **design_kwargs: Any) -> list[SweepPoint]:
    """Trade-off curve of Fig. 4: one design per ``alpha1`` (``alpha2 = 1 - alpha1``), P2 = P_inf.

    Parameters
    ----------
    P, nmeas, ncon, nz2
        Generalized plant in the ``[z_inf; z_2; y]`` layout, as for
        :func:`~paperlib.synthesis.h2hinfsyn_lmi`.
    alpha1_values : iterable of float
        Weights alpha1 in [0, 1].
    processes : int
        Worker processes (1 = serial, in this process).
    progress : bool
        Show a tqdm bar on stderr.
    start_method : str, optional
        Multiprocessing start method; default :data:`START_METHOD`.
    **design_kwargs
        Passed to the design (``h2_strictly_proper``, synthesis options such as ``condition``);
        ``weights`` and ``lyapunov_scale`` are set by the sweep.

    Returns
    -------
    list of SweepPoint
        In the order of ``alpha1_values``; ``parameter`` is alpha1.
    """
    _reject(design_kwargs)
    tasks = []
    for a in alpha1_values:
        a1, a2 = _weights(a)
        tasks.append((a1, a1, a2, 1.0))
    return _run_tasks(P, nmeas, ncon, nz2, tasks, processes, design_kwargs, progress,
                      "pareto", start_method)


SHARED_PROBE = {"probe_lyapunov_scale": 1.0}   # default design option of the alpha search


def alpha_sweep(P: Any, nmeas: int, ncon: int, nz2: int, alphas: Iterable[float],
                weights: tuple[float, float] = (0.6, 0.4), processes: int = 2,
                progress: bool = True, start_method: str | None = None,
                **design_kwargs: Any) -> list[SweepPoint]:
    """Linear search of section 6: one design per Lyapunov scale ``alpha`` (P2 = alpha P_inf).

    Parameters as in :func:`pareto_sweep`; ``weights = (alpha1, alpha2)`` is fixed and
    ``alphas`` are the scales (> 0). Returns the points in the order of ``alphas``;
    ``parameter`` is alpha. Every point takes its scaling probe at alpha = 1
    (``probe_lyapunov_scale``, see :class:`paperlib.synthesis.SynthesisOptions`; pass
    ``probe_lyapunov_scale=None`` for the engine's default, ``max(alpha, 1)``: a probe per
    point above 1).
    """
    _reject(design_kwargs)
    design_kwargs = {**SHARED_PROBE, **design_kwargs}
    a1, a2 = (float(w) for w in weights)
    tasks = []
    for alpha in alphas:
        alpha = float(alpha)
        if not (math.isfinite(alpha) and alpha > 0):
            raise ValueError(f"alpha = {alpha!r} is out of range: allowed finite > 0")
        tasks.append((alpha, a1, a2, alpha))
    return _run_tasks(P, nmeas, ncon, nz2, tasks, processes, design_kwargs, progress,
                      "alpha", start_method)


def refine_alpha(P: Any, nmeas: int, ncon: int, nz2: int, alpha0: float,
                 bracket: tuple[float, float], tol: float = 1e-3,
                 weights: tuple[float, float] = (0.6, 0.4), maxiter: int = 40,
                 **design_kwargs: Any) -> SweepPoint:
    """Local refinement of the alpha search: minimise the index bound over ``bracket``.

    Bounded Brent search (``scipy.optimize.minimize_scalar(method="bounded")``) of
    ``alpha1 gamma1_bound^2 + alpha2 gamma2_bound^2`` over ``alpha`` in ``bracket``, to an
    ``alpha`` tolerance ``tol``. A failed design counts as ``+inf``. ``alpha0`` (the best grid
    value) is evaluated too, so the result is never worse than it. The designs share the
    scaling probe at alpha = 1 as in :func:`alpha_sweep`, so ``alpha0`` reproduces its grid
    point.

    Returns
    -------
    SweepPoint
        The best point evaluated (``parameter`` = alpha); raises ValueError if none succeeded.
    """
    from scipy.optimize import minimize_scalar

    _reject(design_kwargs)
    design_kwargs = {**SHARED_PROBE, **design_kwargs}
    lo, hi = (float(b) for b in bracket)
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"bracket = {bracket!r}: expected 0 < low < high")
    if not lo <= float(alpha0) <= hi:
        raise ValueError(f"alpha0 = {alpha0!r} is outside the bracket {bracket!r}")
    a1, a2 = (float(w) for w in weights)
    seen: dict[float, SweepPoint] = {}
    owner = Synthesizer()

    def point(alpha: float) -> SweepPoint:
        alpha = float(alpha)
        if alpha not in seen:
            seen[alpha] = _evaluate(P, nmeas, ncon, nz2, alpha, a1, a2, alpha, design_kwargs,
                                    synthesizer=owner)
        return seen[alpha]

    def objective(alpha: float) -> float:
        p = point(alpha)
        return math.inf if p.index_bound is None else p.index_bound

    point(alpha0)
    minimize_scalar(objective, bounds=(lo, hi), method="bounded",
                    options={"xatol": float(tol), "maxiter": int(maxiter)})
    return best_point([seen[k] for k in sorted(seen)])


def _reject(kwargs: dict[str, Any]) -> None:
    clash = sorted({"weights", "lyapunov_scale"} & set(kwargs))
    if clash:
        raise TypeError(f"{clash} are set by the sweep and cannot be passed")


# --------------------------------------------------------------------------------------------
# the Youla trade-off curve (issue 15)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class YoulaPoint:
    """One verified Youla design of :func:`youla_sweep` (picklable: no StateSpace).

    Attributes
    ----------
    alpha1, alpha2 : float
        Weights of the index.
    gamma1, gamma2 : float or None
        Achieved H-inf and H2 norms (None for a channel with zero weight, or a failure).
    index, index_bound : float or None
        Achieved index (an upper bound of the true optimum) and the SDP's.
    basis_size, controller_order : int
    wall_time : float
        Time of the design [s].
    error : str or None
        ``"<ErrorType>: <message>"`` of a failed design.
    """

    alpha1: float
    alpha2: float
    gamma1: float | None
    gamma2: float | None
    index: float | None
    index_bound: float | None
    basis_size: int
    controller_order: int
    wall_time: float
    error: str | None = None

    @property
    def ok(self) -> bool:
        """The design succeeded."""
        return self.error is None


def _youla_point(P: Any, nmeas: int, ncon: int, nz2: int, poles: tuple[float, ...],
                 a1: float, kwargs: dict[str, Any]) -> YoulaPoint:
    from .synthesis.youla import orthonormal_basis, youla_h2hinf

    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            d = youla_h2hinf(P, nmeas, ncon, nz2, orthonormal_basis(poles),
                             weights=(a1, 1.0 - a1), **kwargs)
        except SynthesisError as exc:
            return YoulaPoint(a1, 1.0 - a1, None, None, None, None, len(poles), 0,
                              time.perf_counter() - start, f"{type(exc).__name__}: {exc}")
    return YoulaPoint(a1, 1.0 - a1, d.gamma1, d.gamma2, d.index, d.index_bound, len(poles),
                      d.controller_order, d.wall_time)


def _youla_worker(task: float) -> YoulaPoint:
    _check_worker()
    w = _WORKER
    return _youla_point(w["P"], w["nmeas"], w["ncon"], w["nz2"], w["poles"], task,
                        w["kwargs"])


def _init_youla_worker(packed: tuple, nmeas: int, ncon: int, nz2: int, poles: tuple,
                       kwargs: dict[str, Any]) -> None:
    try:
        _WORKER.update(P=unpack_statespace(packed), nmeas=nmeas, ncon=ncon, nz2=nz2,
                       poles=poles, kwargs=kwargs)
    except Exception as exc:  # noqa: BLE001 - see _init_worker
        _WORKER["init_error"] = exc


class PendingSweep:
    """A Youla sweep started by :func:`start_youla_sweep`; :meth:`result` waits for it.

    The points are computed by the sweep's worker pool while the caller goes on (e.g.
    designs of its own in the main process); :meth:`result` returns them in input order
    and closes the pool. With one process (or one point) the sweep is computed when it is
    started and :meth:`result` only returns it.

    Examples
    --------
    >>> pending = start_youla_sweep(gp.P, 1, 1, 2, [0.2, 0.6], poles=(1e-3, 1.0, 1e3))  # doctest: +SKIP
    >>> points = pending.result()                                              # doctest: +SKIP
    """

    def __init__(self, pool: Any = None, async_result: Any = None,
                 points: list[YoulaPoint] | None = None) -> None:
        self._pool, self._async, self._points = pool, async_result, points

    def result(self) -> list[YoulaPoint]:
        """The sweep's points in input order (waits for the workers, then closes the pool).

        Raises
        ------
        Exception
            Whatever a worker raised outside a design (a failed design is a point with its
            error, not an exception).
        """
        if self._points is None:
            try:
                self._points = list(self._async.get())
            finally:
                self._pool.terminate()
                self._pool.join()
                self._pool = self._async = None
        return self._points


def start_youla_sweep(P: Any, nmeas: int, ncon: int, nz2: int, alpha1_values: Iterable[float],
                      poles: Sequence[float], processes: int = 2,
                      start_method: str | None = None, **design_kwargs: Any) -> PendingSweep:
    """Start :func:`youla_sweep` on the worker pool and return at once.

    The caller's own work then runs beside the workers (notebook 08 designs its three
    alpha1 = 0.6 controllers while the curve is computed). Same arguments, checks and
    points as :func:`youla_sweep`, which is ``start_youla_sweep(...).result()``.

    Returns
    -------
    PendingSweep
        Call ``.result()`` for the list of :class:`YoulaPoint`.

    Raises
    ------
    ValueError
        An alpha1 outside [0, 1], or a bad ``processes`` (before any work).

    Examples
    --------
    >>> pending = start_youla_sweep(gp.P, 1, 1, 2, [0.2, 0.6], poles=(1e-3, 1.0, 1e3))  # doctest: +SKIP
    >>> points = pending.result()                                              # doctest: +SKIP
    """
    tasks = [_weights(a)[0] for a in alpha1_values]
    poles = tuple(float(p) for p in poles)
    _check_processes(processes)
    if processes == 1 or len(tasks) <= 1:
        return PendingSweep(points=[_youla_point(P, nmeas, ncon, nz2, poles, a, design_kwargs)
                                    for a in tasks])
    packed = _pack(P)
    _check_unpacks(packed)
    pool = _pool(processes, len(tasks), _init_youla_worker,
                 (packed, nmeas, ncon, nz2, poles, design_kwargs), start_method)
    return PendingSweep(pool, pool.map_async(_youla_worker, tasks, chunksize=1))


def youla_sweep(P: Any, nmeas: int, ncon: int, nz2: int, alpha1_values: Iterable[float],
                poles: Sequence[float], processes: int = 2, start_method: str | None = None,
                **design_kwargs: Any) -> list[YoulaPoint]:
    """The true trade-off curve from above: one Youla design per ``alpha1`` (issue 15).

    Parameters
    ----------
    P, nmeas, ncon, nz2
        As for :func:`paperlib.synthesis.youla.youla_h2hinf`.
    alpha1_values : iterable of float
        Weights alpha1 in [0, 1] (alpha2 = 1 - alpha1).
    poles : sequence of float
        Basis poles [rad/s] (:func:`paperlib.synthesis.youla.orthonormal_basis`).
    processes : int
        Worker processes (1 = serial).
    start_method : str, optional
        Default :data:`START_METHOD`.
    **design_kwargs
        Passed to ``youla_h2hinf`` (``h2_strictly_proper``, ``hinf_method``, ...).

    Returns
    -------
    list of YoulaPoint
        In the order of ``alpha1_values``; failures are kept with their error.

    Raises
    ------
    ValueError
        An alpha1 outside [0, 1], or a bad ``processes``.

    Examples
    --------
    >>> pts = youla_sweep(gp.P, 1, 1, 2, [0.2, 0.6], poles=(1e-3, 1.0, 1e3))  # doctest: +SKIP
    """
    return start_youla_sweep(P, nmeas, ncon, nz2, alpha1_values, poles, processes,
                             start_method, **design_kwargs).result()
