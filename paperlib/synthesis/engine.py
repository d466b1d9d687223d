"""The driver: a :class:`Synthesizer` owns compiled problems and probes and runs the stages.

Stages, each in its own module: preprocessing (:mod:`.preprocess`), scaling probe
(:mod:`.scaling`), optimisation (:mod:`.lmis`, :mod:`.solver`), conditioning
(:mod:`.conditioning`), reconstruction (:mod:`.reconstruct`) and verification on the
original plant (:func:`paperlib.norms.verify`).
"""
from __future__ import annotations

import dataclasses
import itertools
import time
import warnings
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from ..errors import (InfeasibleError, NotStabilizableError, SolverError, SynthesisError,
                      VerificationError)
from ..norms import h2_norm, hinf_norm, verify
from .conditioning import _candidates, _riccati_candidates
from .h2exact import _H2Exact, _h2_exact
from .lmis import _base_structure, _FixedXProblem, _nh_zero, _Problem, _Structure, _values
from .options import (AXIS_RTOL, CAP_RTOL, DECAY_FLOOR_RTOL, EXACT_CHECK_RTOL, MIN_WEIGHT,
                      RESOLVE_MAX_PASSES, RESOLVE_MIN_GAIN, SynthesisOptions)
from .preprocess import (_as_statespace, _check_stabilizable, _Plant, _prepare, _shifted,
                         _Spec)
from .reconstruct import _exact_d2_zero, _reconstruct, _unscale_controller
from .records import Certificate, Design, ExactOptimum, SynthesisInfo
from .riccati import _exact_level
from .scaling import _balanced_at, _scaled_by_probe
from .solver import Attempts, SolveResult, _defect_check, _solve_with_retries
from .store import DesignStore

__all__ = ["Synthesizer"]

#: Verification statuses after which the design is repeated with a decay-rate floor
#: (:data:`~paperlib.synthesis.options.DECAY_FLOOR_RTOL`).
DECAY_FALLBACK_STATUSES = ("unstable", "not robustly stable")


class Synthesizer:
    """Owner of the compiled LMI problems and of the scaling probes of a series of designs.

    Designs on plants of equal dimensions re-use one compiled cvxpy problem (its data are
    Parameters), and a probe is re-used for an identical (plant, problem, solver options)
    key, so a sweep pays compilation and probe once. Re-use never changes a result: a
    design from a used synthesizer equals the design from a fresh one (tested). The public
    functions (:func:`~paperlib.synthesis.hinfsyn_lmi`, ...) use a fresh synthesizer per
    call unless one is passed as ``synthesizer=``; nothing is kept between calls otherwise.

    ``store`` (a :class:`~paperlib.synthesis.store.DesignStore`) keeps verified designs on
    disk under the hash of their inputs, so a design needed again (by another notebook or
    process of the same run) is read instead of recomputed; the default takes the store
    named by ``$PAPERLIB_DESIGN_STORE`` (set by ``make reproduce`` and ``make test`` to an
    empty folder in ``build/``), or none.

    Examples
    --------
    >>> from paperlib.synthesis import Synthesizer, h2hinfsyn_lmi
    >>> syn = Synthesizer()
    >>> designs = [h2hinfsyn_lmi(P, 1, 1, nz2=2, weights=(a, 1 - a), synthesizer=syn)
    ...            for a in (0.2, 0.5, 0.8)]                              # doctest: +SKIP
    """

    def __init__(self, store: DesignStore | None | str = "environment") -> None:
        if isinstance(store, str):
            if store != "environment":
                raise ValueError(f"store = {store!r} is not allowed: expected a DesignStore, "
                                 "None or 'environment'")
            store = DesignStore.from_environment()
        elif store is not None and not isinstance(store, DesignStore):
            raise TypeError(f"store must be a DesignStore or None, got {type(store).__name__}")
        self.store = store
        self._problems: dict[_Structure, _Problem] = {}
        self._fixed_x: dict[_Structure, _FixedXProblem] = {}
        self.probes: dict[bytes, tuple[float, np.ndarray | None]] = {}

    def problem(self, s: _Structure) -> _Problem:
        """The compiled problem of structure ``s`` (built on first use)."""
        if s not in self._problems:
            self._problems[s] = _Problem(s)
        return self._problems[s]

    def fixed_x_problem(self, s: _Structure) -> _FixedXProblem:
        """The compiled fixed-X conditioning problem of structure ``s``."""
        if s not in self._fixed_x:
            self._fixed_x[s] = _FixedXProblem(s)
        return self._fixed_x[s]

    def design(self, P: Any, nmeas: int, ncon: int, spec: _Spec,
               opts: SynthesisOptions) -> Design:
        """Run every stage for one problem; the public functions build ``spec``.

        Raises
        ------
        InfeasibleError, NotStabilizableError, SolverError, VerificationError
            See :mod:`paperlib.errors`; every error carries the failed stage's status.
        """
        from_tf = isinstance(P, ct.TransferFunction)
        P = _as_statespace(P)
        if self.store is None:
            return self._compute(P, nmeas, ncon, spec, opts, from_tf)
        key = self.store.key(P, nmeas, ncon, (spec, from_tf), opts)
        stored = self.store.load(key)
        if stored is not None:
            return stored
        design = self._compute(P, nmeas, ncon, spec, opts, from_tf)
        self.store.save(key, design)
        return design

    def _compute(self, P: ct.StateSpace, nmeas: int, ncon: int, spec: _Spec,
                 opts: SynthesisOptions, from_tf: bool) -> Design:
        """Every stage of :meth:`design` (no store), with the decay-rate fallback.

        If the last candidate's loop fails verification as unstable or not robustly stable
        (:data:`DECAY_FALLBACK_STATUSES`: the LMI infimum sits at a loop with a pole on the
        imaginary axis), the design is repeated once with a decay-rate floor of
        :data:`~paperlib.synthesis.options.DECAY_FLOOR_RTOL` times the plant's time scale;
        the returned Design states it (``info.decay_rate``).
        """
        t_start = time.perf_counter()
        pl = _prepared(P, nmeas, ncon, spec, opts, from_tf)
        if opts.decay_rate > 0:
            return self._stages(P, nmeas, ncon, _attainable_shift(pl, opts.decay_rate), spec,
                                opts, t_start)
        try:
            return self._stages(P, nmeas, ncon, pl, spec, opts, t_start)
        except VerificationError as exc:
            if exc.status not in DECAY_FALLBACK_STATUSES:
                raise
            return self._with_decay_floor(P, nmeas, ncon, pl, spec, opts, t_start, exc)

    def _with_decay_floor(self, P: ct.StateSpace, nmeas: int, ncon: int, pl: _Plant,
                          spec: _Spec, opts: SynthesisOptions, t_start: float,
                          first: VerificationError) -> Design:
        """The design repeated with the fallback's decay-rate floor after ``first`` failed.

        Raises
        ------
        VerificationError
            With ``first``'s status, if the repeated design fails too (both causes named).
        """
        sigma = DECAY_FLOOR_RTOL * pl.w0
        try:
            design = self._stages(P, nmeas, ncon, _shifted(pl, sigma), spec,
                                  dataclasses.replace(opts, decay_rate=sigma), t_start)
        except SynthesisError as retry:
            raise VerificationError(
                f"{first.message}; the retry with a closed-loop decay-rate floor of "
                f"{sigma:.3g} rad/s failed too ({type(retry).__name__}: {retry.status})",
                status=first.status) from retry
        note = f"without a decay-rate floor: {first.status} (the last candidate's verification)"
        info = dataclasses.replace(design.info, attempts=(note,) + design.info.attempts)
        return dataclasses.replace(design, info=info)

    def _stages(self, P: ct.StateSpace, nmeas: int, ncon: int, pl: _Plant, spec: _Spec,
                opts: SynthesisOptions, t_start: float) -> Design:
        """Probe, optimisation, conditioning, reconstruction and verification of ``pl``."""
        nh_zero, d2_zero = _nh_zero(pl, spec, opts)
        base = _base_structure(pl, spec, opts, nh_zero, d2_zero)
        pspec = spec
        if spec.mixed:
            pspec = dataclasses.replace(spec, alpha=_probe_scale(spec, opts))
        if spec.mu_max is not None:
            # the probe of a capped problem runs without the cap: on SGC's mixed plant the
            # capped probe itself failed (Clarabel error) from the unscaled start
            pspec = dataclasses.replace(pspec, mu_max=None, c_mu=MIN_WEIGHT)
        pbase = _base_structure(pl, pspec, opts, nh_zero, d2_zero)
        unprobed = pl
        pl, it0, ts0 = _scaled_by_probe(self, pl, pspec, pbase, opts)
        prob = self.problem(_Structure(conditioning=False, **base))
        values = _values(pl, spec, opts)
        try:
            att = _solve_with_retries(prob, values, opts, "optimisation")
            _defect_check(att.result, max(att.tol, opts.gap_tol or 0.0))
        except SolverError as exc:
            if spec.mu_max is not None:
                self._check_cap_feasible(P, nmeas, ncon, spec, opts)
            # the plant's own poles: A without the decay-rate shift (time-scaled units)
            unshifted = pl.A - opts.decay_rate / pl.w0 * np.eye(pl.A.shape[0])
            raise SolverError(f"{exc.message}{_axis_hint(unshifted, pl.w0)}",
                              status=exc.status) from exc
        certificate = _certificate(att.result, spec, att.tol, values["objective_unit"])
        iters, t_solve = att.iterations + it0, att.solve_time + ts0
        sol = prob.values()
        certificate, optimum, h2 = _with_exact(certificate, unprobed, spec, opts,
                                               values["objective_unit"], att.result.primal,
                                               sol.get("Nh"))
        attempts: list[str] = []
        best = _Optimum(pl, values, att, sol)
        best, changes = _resolved(prob, best, spec, opts, _passes(spec, base, opts, certificate),
                                  attempts)
        iters += sum(c.iterations for c in changes)
        t_solve += sum(c.solve_time for c in changes)
        if best.att is not att:   # a re-solve went lower
            if not (spec.mixed and opts.condition):   # see _recertified
                pl, values, att, sol = best.pl, best.values, best.att, best.sol
            certificate, optimum = _recertified(best, spec, certificate, optimum)
        certificate = _lowest_dual(certificate, [c.dual for c in changes])
        if spec.mu_max is not None:
            self._check_cap_respected(P, nmeas, ncon, spec, opts, sol, pl)
        error: SynthesisError | None = None
        direct = _riccati_candidates(unprobed, pl, spec, opts, certificate.exact, h2,
                                     att.result.status)
        for cand in itertools.chain(direct, _candidates(self, sol, att.result.status, base,
                                                         values, optimum, opts, att.tol,
                                                         attempts)):
            iters, t_solve = iters + cand.iterations, t_solve + cand.solve_time
            if cand.sol is None:
                continue
            if d2_zero:
                cand = dataclasses.replace(cand, sol=_exact_d2_zero(pl, spec, cand.sol))
            try:
                design = _finish(P, pl, spec, cand, opts, certificate, nh_zero)
            except (VerificationError, SolverError) as exc:
                attempts.append(f"relax {cand.relax:g}: {exc.status}")
                error = exc
                continue
            design = _checked_certificate(design, spec, opts, attempts)
            info = dataclasses.replace(design.info, attempts=tuple(attempts),
                                       resolve_changes=tuple(c.change for c in changes))
            return dataclasses.replace(design, iterations=iters, solve_time=t_solve,
                                       wall_time=time.perf_counter() - t_start, info=info)
        if error is None:
            raise SolverError("no candidate solution could be computed: " + "; ".join(attempts),
                              status="no_candidate")
        raise error

    def _check_cap_respected(self, P, nmeas: int, ncon: int, spec: _Spec,
                             opts: SynthesisOptions, sol: dict, pl: _Plant) -> None:
        """A capped optimum whose level exceeds the cap: the problem is infeasible or the
        solve failed (Clarabel reported "optimal" at gamma1 9.60 for a cap of 8.56 on SGC's
        mixed plant, whose H-inf optimum is 9.51)."""
        g1 = _bound(sol, "mu", spec.nz_inf, pl.level_factor("inf"))
        cap = float(np.sqrt(spec.mu_max))
        if g1 <= cap * (1 + opts.verify_rtol):
            return
        self._check_cap_feasible(P, nmeas, ncon, spec, opts)
        raise SolverError(f"the capped optimisation returned gamma1 {g1:.6g} above hinf_max "
                          f"{cap:.6g}", status="hinf_max_exceeded")

    def _check_cap_feasible(self, P, nmeas: int, ncon: int, spec: _Spec,
                            opts: SynthesisOptions) -> None:
        """After a failed capped solve: InfeasibleError if hinf_max is below the H-inf optimum.

        Near an empty feasible set Clarabel stops with InsufficientProgress instead of an
        infeasibility certificate; the H-inf optimum of the z_inf channel (same plant, no H2
        channel) decides which it is. Returns quietly if the cap is feasible (the caller then
        re-raises the solver failure).
        """
        rows = list(range(spec.nz_inf)) + list(range(P.noutputs - nmeas, P.noutputs))
        hinf = _Spec(nz_inf=spec.nz_inf, nz2=0, c_mu=1.0, c_nu=0.0, w_inf=spec.w_inf)
        try:
            best = self.design(P[rows, :], nmeas, ncon, hinf, opts)
        except SynthesisError:
            return
        cap = float(np.sqrt(spec.mu_max))
        if cap < best.gamma1 * (1 - opts.verify_rtol):
            raise InfeasibleError(f"hinf_max = {cap:.6g} is below the H-inf optimum of the "
                                  f"z_inf channel (achieved {best.gamma1:.6g})",
                                  status="hinf_max_below_optimum")


@dataclass(frozen=True)
class _Optimum:
    """An accepted optimisation solve and the plant coordinates it was solved in."""

    pl: _Plant
    values: dict[str, Any]
    att: Attempts
    sol: dict[str, np.ndarray]

    @property
    def objective(self) -> float:
        """The primal objective in user units."""
        return float(self.att.result.primal) * self.values["objective_unit"]


@dataclass(frozen=True)
class _Resolve:
    """One re-solve of :func:`_resolved`: its relative change of the objective and cost."""

    change: float
    iterations: int
    solve_time: float
    dual: float   # the re-solve's margin-free dual, user units


def _probe_scale(spec: _Spec, opts: SynthesisOptions) -> float:
    """Lyapunov scale of a mixed problem's scaling probe (``probe_lyapunov_scale``; None:
    ``max(alpha, 1)``, where with shared inputs the H2 Lyapunov LMI is implied and Kh
    eliminated)."""
    if opts.probe_lyapunov_scale is not None:
        return float(opts.probe_lyapunov_scale)
    return max(float(spec.alpha), 1.0)


def _passes(spec: _Spec, base: dict[str, Any], opts: SynthesisOptions,
            certificate: Certificate) -> int:
    """Re-solves of the optimisation stage (``SynthesisOptions.resolve_passes``; None: up
    to :data:`~paperlib.synthesis.options.RESOLVE_MAX_PASSES` for one channel without an
    exact optimum, and for a mixed problem that is conditioned or whose H2 Lyapunov LMI is
    explicit)."""
    if opts.resolve_passes is not None:
        return int(opts.resolve_passes)
    wanted = (base["h2_lmi"] or opts.condition) if spec.mixed else certificate.exact is None
    return RESOLVE_MAX_PASSES if wanted else 0


def _resolved(prob: _Problem, best: _Optimum, spec: _Spec, opts: SynthesisOptions,
              passes: int, attempts: list[str]) -> tuple[_Optimum, list[_Resolve]]:
    """The optimum after up to ``passes`` re-solves, each in the coordinates balancing the
    current best X, Y (:func:`~paperlib.synthesis.scaling._balanced_at`).

    Every solve is a feasible point of the same LMIs (a state transformation maps their
    solutions one to one), so the lowest objective is kept. The passes stop after one that
    gains less than :data:`~paperlib.synthesis.options.RESOLVE_MIN_GAIN`, and after a
    failed re-solve (noted in ``attempts``; the best so far stands).
    """
    done: list[_Resolve] = []
    for _ in range(passes):
        work = _balanced_at(best.pl, best.sol)
        if work is None:
            break
        values = _values(work, spec, opts)
        try:
            att = _solve_with_retries(prob, values, opts, "optimisation")
            _defect_check(att.result, max(att.tol, opts.gap_tol or 0.0))
        except (SolverError, InfeasibleError) as exc:
            attempts.append(f"re-solve in rebalanced coordinates: {exc.status}")
            break
        new = _Optimum(work, values, att, prob.values())
        change = new.objective / best.objective - 1.0
        dual = float(att.result.dual) * values["objective_unit"]
        done.append(_Resolve(change, att.iterations, att.solve_time, dual))
        if change < 0:
            best = new
        if change > -RESOLVE_MIN_GAIN:
            break
    return best, done


def _recertified(best: _Optimum, spec: _Spec, certificate: Certificate, optimum: float
                 ) -> tuple[Certificate, float]:
    """The certificate and conditioning reference of a re-solve that went lower: its own
    primal and dual, the exact optimum (if any) kept with its reference objective.

    A single-channel problem is then conditioned and finished in the re-solve's
    coordinates, a mixed problem in the probe's (the first solve's), relaxed from the
    re-solve's lower optimum; without the conditioning stage (``condition=False``) the
    re-solve's optimum itself is finished, in its own coordinates. The re-solve's
    coordinates balance an optimum whose X, Y are nearly singular (cond(I - XY) ~ 1e9) and
    move with round-off, the probe's a loose point of the central path. Measured on the
    beam's scaled design (lyapunov_scale 0.8, 1e-10 perturbations of the plant data, 10
    seeds, ``tests/benchmark_perturbation.py``): conditioned in the re-solve's coordinates
    its bounds moved by 2.2e-5 and its single closed-loop poles by up to 0.14, in the
    probe's by 9.1e-6 and 0.050 (the largest: a controller pole at -1253 rad/s).
    """
    res, unit = best.att.result, best.values["objective_unit"]
    new = dataclasses.replace(_certificate(res, spec, best.att.tol, unit),
                              exact=certificate.exact)
    return new, (optimum if certificate.exact is not None else res.primal)


def _lowest_dual(certificate: Certificate, duals: list[float]) -> Certificate:
    """The certificate with the lowest dual of all solves of the optimisation stage.

    Every solve (first and re-solves) poses the same LMIs in other coordinates, so each dual
    claims a lower bound on one optimum; a claim above another solve's feasible primal is
    false (measured on the beam's mixed problem at lyapunov_scale 0.5 with its own probe:
    the first solve's dual lay 2.5e-3 above the primal a re-solve reached). The lowest is
    kept, and the gap is measured from it.
    """
    low = min([certificate.dual, *duals])
    if low >= certificate.dual:
        return certificate
    return dataclasses.replace(certificate, dual=low, gap=_relative_gap(certificate.primal, low))


def _relative_gap(primal: float, dual: float) -> float:
    """``(primal - dual) / |primal|`` (``/ 1`` at a zero primal): the certificate's gap."""
    return (primal - dual) / (abs(primal) if primal != 0 else 1.0)


def _prepared(P: ct.StateSpace, nmeas: int, ncon: int, spec: _Spec, opts: SynthesisOptions,
              from_tf: bool) -> _Plant:
    """:func:`~paperlib.synthesis.preprocess._prepare`, naming a transfer-function origin.

    Raises
    ------
    NotStabilizableError
        As ``_prepare``; for a plant given as a transfer function the message says that its
        realization failed the test (status "transfer_function_realization").
    """
    try:
        return _prepare(P, nmeas, ncon, spec, opts)
    except NotStabilizableError as exc:
        if not from_tf:
            raise
        raise NotStabilizableError(
            f"{exc} of the plant's realization: it was given as a transfer function and "
            f"its minimal realization ({P.nstates} states) keeps near-cancelling copies "
            f"of its poles that fail the test; pass a StateSpace realization instead",
            status="transfer_function_realization") from exc


def _attainable_shift(pl: _Plant, sigma: float) -> _Plant:
    """:func:`~paperlib.synthesis.preprocess._shifted`, after checking that no mode that u
    cannot move or y cannot see lies at Re s > -sigma (the floor is then unattainable).

    Raises
    ------
    NotStabilizableError
        Naming ``decay_rate`` and the mode (status "decay_rate_unattainable").
    """
    n = pl.A.shape[0]
    try:   # in the user's time unit: pl.A is A / w0 before the probe
        _check_stabilizable(pl.w0 * pl.A + sigma * np.eye(n), pl.B2, pl.C2)
    except NotStabilizableError as exc:
        raise NotStabilizableError(
            f"decay_rate = {sigma:g} rad/s cannot be met: {exc.message} of A + decay_rate I "
            "(the plant's mode at s minus decay_rate); allowed: a decay rate below the decay "
            "of every mode that u cannot move or y cannot see",
            status="decay_rate_unattainable") from exc
    return _shifted(pl, sigma)


def _axis_hint(A: np.ndarray, w0: float) -> str:
    """A sentence naming the plant's poles on the imaginary axis (relative test), or ''.

    Undamped modes (e.g. a beam with zeta = 0) leave the LMIs without a strictly feasible
    neighbourhood of the optimum's closed-loop damping; Clarabel then fails.
    """
    lam = np.linalg.eigvals(A)
    ref = max(float(np.abs(lam).max(initial=0.0)), np.finfo(float).tiny)
    on_axis = lam[(np.abs(lam.real) <= AXIS_RTOL * ref) & (np.abs(lam) > AXIS_RTOL * ref)]
    if on_axis.size == 0:
        return ""
    freqs = sorted({float(f"{abs(w0 * p.imag):.4g}") for p in on_axis})
    poles = ", ".join(f"+-{f:g}j" for f in freqs[:4])
    return (f"; the plant has undamped poles on the imaginary axis (s = {poles}): add "
            f"damping (e.g. a modal damping ratio > 0) or shift them")


def _certificate(res: SolveResult, spec: _Spec, tol: float, unit: float) -> Certificate:
    """The optimisation stage's primal and margin-free dual objective in user units (the
    solver's objective times ``unit``, see :func:`~paperlib.synthesis.lmis._values`)."""
    primal, dual = float(res.primal) * unit, float(res.dual) * unit
    return Certificate(objective=spec.objective, primal=primal, dual=dual,
                       gap=_relative_gap(primal, dual), primal_residual=res.primal_residual,
                       dual_residual=res.dual_residual, dual_defect=float(res.dual_defect),
                       status=res.status, solver_tol=tol)


def _with_exact(certificate: Certificate, pl: _Plant, spec: _Spec, opts: SynthesisOptions,
                unit: float, primal: float, dk: np.ndarray | None
                ) -> tuple[Certificate, float, _H2Exact | None]:
    """The certificate with the exact optimum where it exists, the conditioning stage's
    reference objective in solver units (``unit`` converts to user units): the exact
    bracket's upper end, else the solver's ``primal``; and for H2 alone the exact optimum's
    record with its optimal controller (:func:`~paperlib.synthesis.h2exact._h2_exact`,
    searched from the LMI optimum's D_K ``dk``), else None.

    The optimum is computed on ``pl`` before the probe's Lyapunov balancing
    (:func:`~paperlib.synthesis.riccati._exact_level`): that balancing suits the LMI's
    variables, not the Riccati solutions (on the beam with its inputs scaled by 1e3 it made
    a zero eigenvalue of the control solution come out at -2.5e-6 of its norm, and the
    bisection stopped 0.2 % above the optimum).
    """
    h2 = None if spec.nz_inf else _h2_exact(pl, spec, opts, dk)
    if h2 is not None:
        level, method = (h2.lower, h2.upper), h2.method
    else:
        level = _exact_level(pl, spec, opts, certificate.primal)
        method = "two-Riccati gamma-iteration (regular problem)"
    if level is None:
        return certificate, primal, None
    exact = ExactOptimum(lower=level[0], upper=level[1], method=method)
    return dataclasses.replace(certificate, exact=exact), level[1] / unit, h2


def _bounded_level(design: Design, spec: _Spec, opts: SynthesisOptions) -> float:
    """The verified objective (gamma^2) of the loop a single-channel design's LMIs bound:
    with a decay-rate floor sigma, the verified loop shifted by +sigma (its norms are at
    least the actual loop's, so the actual ones may lie below the problem's optimum);
    without one, the verified level itself."""
    if opts.decay_rate <= 0:
        return (design.gamma1 if spec.nz_inf else design.gamma2) ** 2
    cl = design.closed_loop
    cl = ct.ss(np.asarray(cl.A) + opts.decay_rate * np.eye(cl.nstates), cl.B, cl.C, cl.D)
    with warnings.catch_warnings():   # verification has warned about this loop already
        warnings.simplefilter("ignore", RuntimeWarning)
        if spec.nz_inf:
            return hinf_norm(cl) ** 2
        return h2_norm(cl, strictly_proper=spec.h2_strictly_proper) ** 2


def _checked_certificate(design: Design, spec: _Spec, opts: SynthesisOptions,
                         attempts: list[str]) -> Design:
    """``design`` with its certificate checked against its own verified loop (single-channel
    problems only: there the LMIs are exact, so no controller beats their optimum).

    - An exact optimum whose lower end the loop's level (:func:`_bounded_level`) lies below,
      beyond round-off (:data:`~paperlib.synthesis.options.EXACT_CHECK_RTOL`), means the
      Riccati tests misjudged the problem: it is dropped (noted in ``attempts``) rather than
      passed on as a false certificate.
    - A dual value above the loop's level or the exact optimum's upper end (a level the
      Riccati controller reaches), by more than the same tolerance, is contradicted:
      ``certificate.contradicted_by`` is set to the lower of the two (see
      :class:`~paperlib.synthesis.records.Certificate`).
    """
    if spec.mixed:
        return design
    level = float(_bounded_level(design, spec, opts))
    cert = design.info.certificate
    name = "gamma1" if spec.nz_inf else "gamma2"
    if cert.exact is not None and level < cert.exact.lower * (1 - EXACT_CHECK_RTOL):
        attempts.append(f"exact optimum dropped: the verified loop reaches {name} "
                        f"{np.sqrt(level):.9g}, below its lower end "
                        f"{np.sqrt(cert.exact.lower):.9g}")
        cert = dataclasses.replace(cert, exact=None)
    reached = level if cert.exact is None else min(level, cert.exact.upper)
    if reached < cert.dual * (1 - EXACT_CHECK_RTOL):
        cert = dataclasses.replace(cert, contradicted_by=reached)
    return dataclasses.replace(design, info=dataclasses.replace(design.info, certificate=cert))


def _finish(P, pl: _Plant, spec: _Spec, cand, opts: SynthesisOptions,
            certificate: Certificate, nh_zero: bool) -> Design:
    """Reconstruct, map back and verify one candidate (raises if it fails).

    Raises
    ------
    SolverError
        I - XY singular (no controller can be rebuilt).
    VerificationError
        The closed loop is unstable, an achieved norm exceeds its bound, or the H-inf bound
        exceeds ``hinf_max``.
    """
    n, nw, nu, nz, ny = pl.dims
    sol = cand.sol
    if cand.riccati is not None:     # a controller given directly (Riccati)
        c = cand.riccati
        Ak, Bk, Ck, Dk, cond_xy = c.Ak, c.Bk, c.Ck, c.Dk, c.cond_coupling
    else:
        Ak, Bk, Ck, Dk, cond_xy = _reconstruct(pl, sol)
    Ak, Bk, Ck, Dk = _unscale_controller(pl, Ak, Bk, Ck, Dk)
    Ak = Ak - opts.decay_rate * np.eye(Ak.shape[0])   # K of the shifted plant moved back
    K = ct.ss(Ak, Bk, Ck, Dk, inputs=P.output_labels[nz:], outputs=P.input_labels[nw:], name="K")
    g1b = _bound(sol, "mu", spec.nz_inf, pl.level_factor("inf"))
    g2b = _bound(sol, "nu", spec.nz2, pl.level_factor("2"))
    if spec.mu_max is not None and g1b > np.sqrt(spec.mu_max) * (1 + CAP_RTOL):
        # a loosely converged (conditioning) point may exceed the cap within the solver's
        # feasibility tolerance: it does not certify gamma1 <= hinf_max, try the next one
        raise VerificationError(f"gamma1 bound {g1b:.6g} exceeds hinf_max "
                                f"{np.sqrt(spec.mu_max):.6g}", status="hinf_max_exceeded")
    ver = verify(P, K, nz_inf=spec.nz_inf or None, nz2=spec.nz2 or None, gamma1_bound=g1b,
                 gamma2_bound=g2b, rtol=opts.verify_rtol,
                 h2_strictly_proper=spec.h2_strictly_proper,
                 w_inf=spec.w_inf if spec.nz_inf else None, w2=spec.w2 if spec.nz2 else None)
    ver.raise_if_failed()
    info = SynthesisInfo(
        scaling=pl.scaling, certificate=certificate, nh_fixed_zero=nh_zero,
        conditioning=cand.conditioning, relax_used=cand.relax, rho=cand.rho,
        conditioning_margin=cand.margin, cond_I_minus_XY=cond_xy,
        fastest_controller_pole=float(np.abs(np.linalg.eigvals(Ak)).max(initial=0.0)),
        verification=ver.summary(), decay_rate=float(opts.decay_rate))
    return Design(K=K, closed_loop=ver.closed_loop, gamma1_bound=g1b, gamma2_bound=g2b,
                  gamma1=ver.gamma1, gamma2=ver.gamma2, status=cand.status, iterations=0,
                  solve_time=0.0, wall_time=0.0, info=info)


def _bound(sol: dict[str, np.ndarray], key: str, rows: int, factor: float) -> float | None:
    """User-unit level sqrt(level / factor) of a channel the problem has (else None)."""
    if not rows:
        return None
    return float(np.sqrt(max(float(sol[key]), 0.0) / factor))
