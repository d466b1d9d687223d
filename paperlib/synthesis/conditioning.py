"""The conditioning stage: a well-centred point near the optimum, from which K is rebuilt.

After the optimum, the objective may rise by ``relax``; within that, the margin t of
[[Y, I], [I, X]] >= t I is maximised with trace(X), trace(Y) <= rho (first with X fixed at
the optimum, :class:`~paperlib.synthesis.lmis._FixedXProblem`, where it applies). Candidates
are tried best first until one verifies (:mod:`paperlib.synthesis.engine`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import SynthesisError
from .lmis import _fixed_x_values, _Structure
from .options import HINF_MIN_RHO_FACTOR, RELAX_LADDER
from .riccati import _central_controller, _RiccatiController
from .solver import _solve_with_retries, _status_check


@dataclass(frozen=True)
class _Candidate:
    """A point to reconstruct: solution (None if the stage gave none) and how it was found."""

    sol: dict | None
    status: str
    iterations: int = 0
    solve_time: float = 0.0
    relax: float = 0.0
    conditioning: str | None = None     # "fixed X", "X and Y", "central", "H2 optimal", None
    rho: float | None = None
    margin: float | None = None
    riccati: _RiccatiController | None = None   # a controller given directly (sol: the level)


def _candidates(owner, sol, status, base, values, optimum, opts, tol_used, attempts):
    """Points to reconstruct, best first.

    First the fixed-X conditioning stage (:func:`_fixed_x_candidate`), where it applies and
    ``opts.condition_fixed_x`` asks for it (off by default).
    Then the stage over X and Y (maximise t with [[Y, I], [I, X]] >= t I, trace(X),
    trace(Y) <= rho, objective <= (1 + relax) * optimum) is tried for relax = ``opts.relax``
    with rho = each factor of ``opts.rho_factors`` times the larger trace of X and Y at the
    optimum (smallest first: a loose bound lets X, Y grow to rho and the solver's relative
    tolerance then loses definiteness), then the optimum itself, then the larger
    relaxations of :data:`RELAX_LADDER` (adaptive relaxation).

    ``owner`` keeps the compiled problems. Yields a :class:`_Candidate` per try; its
    solution is None for a conditioning solve that gave no usable point (its cost still
    counts). Rejections are appended to ``attempts``.
    """
    if not opts.condition:
        yield _Candidate(sol, status)
        return
    cond = owner.problem(_Structure(conditioning=True, **base))
    ladder = [opts.relax] + [r for r in RELAX_LADDER if r > opts.relax]
    scale = max(float(np.trace(sol[k])) for k in ("X", "Y"))
    cond_opts = dataclasses.replace(opts, solver_tol=max(tol_used, opts.condition_tol),
                                    gap_tol=opts.condition_gap_tol)
    yield from _fixed_x_candidate(owner, cond.s, sol, values, optimum, scale, opts, tol_used,
                                  cond_opts, attempts)
    for k, relax in enumerate(ladder):
        for factor in _rho_factors(opts, base):
            rho = factor * max(scale, 1.0)
            values.update(rho=rho, **_relaxed_row(values, optimum * (1.0 + relax)
                                                  + opts.lmi_margin, scale))
            try:
                att = _solve_with_retries(cond, values, cond_opts, "conditioning")
            except SynthesisError as exc:
                attempts.append(f"conditioning at relax {relax:g}, rho {rho:.3g}: {exc.status}")
                continue
            margin = float(cond.v["t"].value)
            if not margin > 0:    # no point with [[Y, I], [I, X]] > 0 inside the trace bounds
                attempts.append(f"conditioning at relax {relax:g}, rho {rho:.3g}: margin "
                                f"{margin:.3g} <= 0")
                yield _Candidate(None, att.result.status, att.iterations, att.solve_time, relax)
                continue
            yield _Candidate(cond.values(), att.result.status, att.iterations, att.solve_time,
                             relax, "X and Y", float(rho), margin)
        if k == 0:
            yield _Candidate(sol, status)


def _riccati_candidates(pl, scaled_pl, spec, opts, exact, h2, status: str
                        ) -> list[_Candidate]:
    """The Riccati controller of a single-channel problem with an exact optimum, as the first
    candidate (``opts.riccati_controller``, with the conditioning stage on); [] otherwise or
    if it cannot be computed.

    H-inf alone: the central controller at ``(1 + opts.relax)`` times the exact optimum
    (``exact``: the certificate's :class:`~paperlib.synthesis.records.ExactOptimum`),
    computed on ``pl`` (:func:`~paperlib.synthesis.riccati._central_controller`). H2 alone:
    ``h2``, the optimal controller found with the exact optimum
    (:class:`~paperlib.synthesis.h2exact._H2Exact`), at that optimum (it is attained). The
    LMI conditioning stage picks, within a relaxed level, the point of largest margin of
    [[Y, I], [I, X]]; that point is not a smooth function of the data where the LMI infimum
    is not attained (on the beam the H-inf design's fastest controller pole moved between
    800 and 1200 rad/s under 1e-10 perturbations), the Riccati controllers are. The
    candidate's ``sol`` carries only the level, in the units of ``scaled_pl`` (the plant
    the design is finished on); ``status`` is the optimisation stage's.
    """
    if exact is None or not opts.condition or not opts.riccati_controller:
        return []
    if spec.nz_inf:
        level, relax = exact.upper * (1.0 + opts.relax), opts.relax
        controller, label, key = _central_controller(pl, spec, level), "central", "mu"
    else:
        if h2 is None:
            return []
        level, relax, controller, label, key = exact.upper, 0.0, h2.controller, "H2 optimal", "nu"
    if controller is None:
        return []
    factor = scaled_pl.level_factor("inf" if spec.nz_inf else "2")
    return [_Candidate({key: np.array(level * factor)}, status, relax=relax,
                       conditioning=label, riccati=controller)]


def _rho_factors(opts, base: dict) -> tuple[float, ...]:
    """The trace-bound factors of the stage over X and Y: ``opts.rho_factors``, for H-inf alone
    without those below :data:`~paperlib.synthesis.options.HINF_MIN_RHO_FACTOR` (unless
    that leaves none)."""
    if base["nz_inf"] and not base["nz2"]:
        kept = tuple(f for f in opts.rho_factors if f >= HINF_MIN_RHO_FACTOR)
        return kept or tuple(opts.rho_factors)
    return tuple(opts.rho_factors)


def _fixed_x_candidate(owner, s, sol, values, optimum, scale, opts, tol_used, cond_opts,
                       attempts):
    """The conditioning stage with X, Nh fixed (:class:`_FixedXProblem`), tried first.

    Only for Kh-eliminated structures without a variable radius; relax = ``opts.relax`` and
    rho = the first of ``opts.rho_factors``, solved once (no retries) at the tolerances of
    the conditioning stage (``cond_opts``); the X-side LMI keeps the margin of the optimum's
    solve (at ``tol_used``). ``s`` is the conditioning structure. Yields nothing if it does
    not apply and a candidate without solution if it gives no usable point; the stage over X and Y
    follows either way.
    """
    if not (opts.condition_fixed_x and s.eliminate_kh and s.nz2):
        return
    fixed_values, fixed = _fixed_x_values(values, sol)
    if fixed_values is None:
        return
    prob = owner.fixed_x_problem(s)
    relax = opts.relax
    rho = opts.rho_factors[0] * max(float(np.trace(sol["Y"])), 1.0)
    vals = dict(values, rho=rho, **fixed_values,
                **_relaxed_row(values, optimum * (1.0 + relax) + opts.lmi_margin, scale))
    vals.update(eps=cond_opts.lmi_margin,
                eps_x=dataclasses.replace(opts, solver_tol=tol_used).lmi_margin)
    label = f"fixed-X conditioning at relax {relax:g}, rho {rho:.3g}"
    res = None
    try:   # one solve, no retries: the stage over X and Y is the fallback
        res = prob.solve(vals, cond_opts)
        _status_check(res.status, cond_opts, "fixed-X conditioning")
    except SynthesisError as exc:
        attempts.append(f"{label}: {exc.status}")
        it, ts = (0, 0.0) if res is None else (res.iterations, res.solve_time)
        yield _Candidate(None, exc.status, it, ts, relax)
        return
    margin = float(prob.v["t"].value)
    if not margin > 0:
        attempts.append(f"{label}: margin {margin:.3g} <= 0")
        yield _Candidate(None, res.status, res.iterations, res.solve_time, relax)
        return
    yield _Candidate(prob.values(sol, fixed), res.status, res.iterations, res.solve_time,
                     relax, "fixed X", float(rho), margin)


def _relaxed_row(values: dict, obj_max: float, scale: float) -> dict[str, float]:
    """Parameters of the conditioning stage's row ``c_mu mu + c_nu nu <= obj_max``, scaled by w.

    Clarabel's feasibility test is relative to the size of the iterate, ||x|| ~ trace(X),
    which on the beam is about 1e4 while the objective is about 1e-2. Unscaled, the row
    was violated: at the 0.2 % relaxation the beam's objective rose 0.38 % (mixed) and
    0.41 % (H-inf) above the optimum, 1.7 % with the trace bounds. Scaled so that its
    entries are as large as trace(X), it holds to the solver tolerance
    (``test_conditioning_stays_within_relaxation``).
    """
    w = max(scale, 1.0) / obj_max
    return dict(obj_max=w * obj_max, cw_mu=w * values["c_mu"], cw_nu=w * values["c_nu"])

