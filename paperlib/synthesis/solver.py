"""Clarabel calls: one solve with its certificate, status checks, retries at looser settings.

A solve goes through cvxpy's documented data path (``get_problem_data`` ->
``solve_via_data`` -> ``unpack_results``) so that Clarabel's own primal and dual objective
and residuals are kept (``Problem.solve`` drops them), and the dual point can be evaluated
on the LMIs without their margins.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from ..errors import InfeasibleError, SolverError
from .options import DUAL_DEFECT_RTOL, RETRY_REGULARIZATION, RETRY_TOLERANCES, SynthesisOptions

#: Parameters of the compiled problems that are LMI margins (zero in the certificate's dual).
MARGIN_PARAMETERS = ("eps", "eps_x")


@dataclass(frozen=True)
class SolveResult:
    """One Clarabel solve of a compiled problem.

    ``primal`` and ``dual`` are the problem's objective at the primal point and the
    Lagrangian value of the margin-free LMIs at the dual point (minimisation problems; None
    for maximisations, whose dual the engine does not use). ``dual_defect`` is
    ``|r' x| / max(|primal|, |dual|, 1)`` with ``r = A' z + c`` the dual point's residual and x
    the primal point (:func:`_dual_defect`; None where ``dual`` is None).
    """

    status: str
    iterations: int
    solve_time: float
    primal: float | None
    dual: float | None
    primal_residual: float
    dual_residual: float
    dual_defect: float | None = None


def _settings(opts: SynthesisOptions) -> dict[str, Any]:
    gap = opts.solver_tol if opts.gap_tol is None else max(opts.gap_tol, opts.solver_tol)
    return dict(tol_gap_abs=gap, tol_gap_rel=gap, tol_feas=opts.solver_tol,
                max_iter=int(opts.max_iter), max_threads=1,
                static_regularization_constant=opts.static_regularization)


def _clarabel_solve(problem: cp.Problem, params: dict, values: dict[str, Any],
                    opts: SynthesisOptions) -> SolveResult:
    """Set the parameter values of a compiled problem and solve it with Clarabel.

    Raises
    ------
    SolverError
        Clarabel raised (status "solver_error").
    """
    for k, val in values.items():
        if k in params:
            params[k].value = val
    settings = _settings(opts)
    try:
        # warm_start=False: a warm start re-used the previous Clarabel solver object
        # (``update``) when the problem had no chordal decomposition, and the result then
        # depended on which problem was solved before (measured on random plants)
        data, chain, inverse = problem.get_problem_data(cp.CLARABEL, solver_opts=settings)
        raw = chain.solve_via_data(problem, data, False, False, settings)
        problem.unpack_results(raw, chain, inverse)
    except cp.error.SolverError as exc:
        raise SolverError("Clarabel stopped with an internal numerical failure",
                          status="solver_error") from exc
    primal = dual = defect = None
    minimise = isinstance(problem.objective, cp.Minimize)
    if minimise and raw.z is not None and problem.value is not None:
        primal = float(problem.value)
        dual = _margin_free_dual(problem, params, values, np.asarray(raw.z), settings)
        defect = _dual_defect(data, np.asarray(raw.x), np.asarray(raw.z), primal, dual)
    return SolveResult(str(problem.status), int(raw.iterations), float(raw.solve_time),
                       primal, dual, float(raw.r_prim), float(raw.r_dual), defect)


def _dual_defect(data: dict, x: np.ndarray, z: np.ndarray, primal: float,
                 dual: float) -> float:
    """``|r' x| / max(|primal|, |dual|, 1)``, ``r = A' z + c``: how far the dual value's claim
    fails at the solver's own primal point (solver units, normalised as Clarabel's gap is).

    For ``min c'x`` s.t. ``b - A x`` in K and z in the dual cone,
    ``c'x = r'x - b'z + z's``, so ``-b'z`` bounds every feasible ``c'x`` from below only
    where ``r'x >= 0`` (exactly for ``r = 0``). Clarabel's ``r`` is small relative to the data,
    but x is as large as trace(X) (1e4-1e5 on the beam), and ``r'x`` can dwarf the gap: on the
    beam's designs it is at most 1.2e-5 of the objective, on COMPleib's FS (H2) 0.08-0.11, and
    that design was 2.65 % above a verified reference, accepted as optimal
    (:data:`~paperlib.synthesis.options.DUAL_DEFECT_RTOL`).
    A small defect is necessary, not sufficient: ``r'x`` is taken at one x only.
    """
    r = data["A"].T @ z + data["c"]
    return float(abs(r @ x) / max(abs(primal), abs(dual), 1.0))


def _margin_free_dual(problem: cp.Problem, params: dict, values: dict, z: np.ndarray,
                      settings: dict) -> float:
    """-b0' z: the Lagrangian dual value at z of the problem with every LMI margin set to 0.

    For ``min c'x`` s.t. ``b - A x`` in the cone K and z in the dual cone with A' z + c = 0,
    ``c'x >= -b' z`` for every feasible x; the margins only enter b, so the same z bounds
    the margin-free optimum by ``-b0' z`` (``b0``: b at zero margins). cvxpy's data carry no
    constant objective offset for these problems (linear objective in the variables).
    """
    margins = {k: values[k] for k in MARGIN_PARAMETERS if k in params and k in values}
    try:
        for k in margins:
            params[k].value = 0.0
        data0, _, _ = problem.get_problem_data(cp.CLARABEL, solver_opts=settings)
    finally:
        for k, v in margins.items():
            params[k].value = v
    return float(-np.dot(data0["b"], z))


def _status_check(status: str, opts: SynthesisOptions, stage: str) -> None:
    if status == cp.OPTIMAL or (status == cp.OPTIMAL_INACCURATE and opts.accept_inaccurate):
        return
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise InfeasibleError(f"the LMIs of the {stage} stage are infeasible", status=status)
    raise SolverError(f"the {stage} stage did not reach an accurate optimum", status=status)


def _defect_check(res: SolveResult, tol: float) -> None:
    """Refuse an optimum whose dual value is contradicted at its own primal point.

    The allowed defect is :data:`~paperlib.synthesis.options.DUAL_DEFECT_RTOL`, or ten times
    the accuracy ``tol`` the solve was accepted at (its tolerance, or its gap tolerance if
    larger) if that is larger: a solve asked for a gap of only 1e-2, as
    :func:`~paperlib.synthesis.options.lmilab_options` does, claims no more.
    Applied to the accepted optimisation solve only, not to each retry: on the benchmark
    library, moving on to looser settings after a large defect returned worse designs
    (COMPleib's NN6 H-inf +2.2 % instead of +1.0 % above its reference).

    Raises
    ------
    SolverError
        ``res.dual_defect`` above the allowed value (status "inconsistent_certificate").
    """
    allowed = max(DUAL_DEFECT_RTOL, 10.0 * tol)
    if res.dual_defect is not None and res.dual_defect > allowed:
        raise SolverError(
            f"the optimisation stage stopped at a point whose certificate is inconsistent: "
            f"the dual residual term r'x is {res.dual_defect:.2g} of the objective (allowed "
            f"{allowed:g}), so its dual value bounds nothing",
            status="inconsistent_certificate")


@dataclass(frozen=True)
class Attempts:
    """The accepted solve of :func:`_solve_with_retries` and the cost of every try."""

    result: SolveResult
    iterations: int
    solve_time: float
    tol: float


def _retry_settings(opts: SynthesisOptions) -> list[tuple[float, float]]:
    """(tolerance, static regularization) pairs tried in order by :func:`_solve_with_retries`.

    First the options' own pair, then every looser tolerance of
    :data:`~paperlib.synthesis.options.RETRY_TOLERANCES` with every regularization of
    :data:`~paperlib.synthesis.options.RETRY_REGULARIZATION`, except a retry whose
    regularization exceeds its tolerance: the regularized KKT system then cannot deliver
    residuals below the tolerance. Measured in a whole ``make reproduce`` (2026-12-17): the
    pair (1e-8, 1e-6) was tried 3 times and never succeeded; it cost 93 iterations in
    notebook 05's alpha search and 200 iterations (14.5 s) in notebook 09, whose solves all
    passed at a later pair.
    """
    tols = [opts.solver_tol] + [t for t in RETRY_TOLERANCES if t > opts.solver_tol]
    regs = [opts.static_regularization] + [r for r in RETRY_REGULARIZATION
                                           if r > opts.static_regularization]
    pairs = [(t, r) for t in tols for r in regs]
    return pairs[:1] + [(t, r) for t, r in pairs[1:] if r <= t]


def _solve_with_retries(prob, values: dict, opts: SynthesisOptions, stage: str) -> Attempts:
    """Solve at ``opts.solver_tol``; on a failed or inaccurate solve retry at looser settings.

    Near the feasibility edge Clarabel may stop with InsufficientProgress. A larger static
    regularization (:data:`~paperlib.synthesis.options.RETRY_REGULARIZATION`) or a looser
    tolerance (with the LMI margin scaled along) often converges; the design is verified
    independently either way, so a looser solve can cost optimality but not correctness.
    The settings are those of :func:`_retry_settings`, in order.

    Raises
    ------
    InfeasibleError
        The solver certified infeasibility.
    SolverError
        Every setting failed (the last error, with its status).
    """
    pairs = _retry_settings(opts)
    iters, t_solve, error = 0, 0.0, None
    for tol, reg in pairs:
        o = dataclasses.replace(opts, solver_tol=tol, static_regularization=reg)
        values["eps"] = o.lmi_margin
        try:
            res = prob.solve(values, o)
            iters, t_solve = iters + res.iterations, t_solve + res.solve_time
            _status_check(res.status, o, stage)
            return Attempts(res, iters, t_solve, tol)
        except InfeasibleError:
            raise
        except SolverError as exc:
            error = exc
    tried = ", ".join(f"({t:g}, {r:g})" for t, r in pairs)
    raise SolverError(f"the {stage} stage failed at all {len(pairs)} solver settings tried "
                      f"((tolerance, regularization): {tried}); the last: {error.message}",
                      status=error.status) from error
