"""Typed records returned by the LMI engine: the design, what the solver certified, how.

Every field is set by the engine; nothing is a free-form dictionary (a misspelt field is an
AttributeError, not a silently missing key).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import control as ct

__all__ = ["Certificate", "Design", "ExactOptimum", "Scaling", "SynthesisInfo", "mixed_index"]


@dataclass(frozen=True)
class Scaling:
    """How the engine normalised the plant before the LMIs (all undone in the result).

    States are ``x = T x'``, time ``s = w0 s'``, inputs ``w = w_scale w'``, ``u = su u'``,
    outputs ``y = sy y'`` and ``z' = z_scale z`` (including the probe's level factor).

    Attributes
    ----------
    states, states_minimal : int
        States of the plant as given and of its minimal realization.
    time_scale : float
        w0 [rad/s].
    w_scale : float
        Uniform scale of the exogenous inputs (the problem is unchanged by it).
    z_scale : float
        Scale of z (all rows alike), including the probe's level factor.
    u_scale, y_scale : tuple of float
        Per-channel scales of u and y.
    balance_range : float or None
        max/min of the diagonal state balancing (``balance=True`` only).
    lyapunov_balanced : bool
        States transformed so that the probe's X and Y are equal and diagonal.
    lyapunov_balance_cond : float or None
        cond(T) of that transformation.
    """

    states: int
    states_minimal: int
    time_scale: float
    w_scale: float
    z_scale: float
    u_scale: tuple[float, ...]
    y_scale: tuple[float, ...]
    balance_range: float | None = None
    lyapunov_balanced: bool = False
    lyapunov_balance_cond: float | None = None


@dataclass(frozen=True)
class ExactOptimum:
    """The LMI optimum bracketed by an exact method, independent of the solver's stopping point.

    Attributes
    ----------
    lower, upper : float
        Objective values (user units, as :attr:`Certificate.primal`): no controller reaches
        ``lower``, and every level above ``upper`` is reachable (for H2, ``upper`` itself is
        attained). Relative width about 2e-10 for the H-inf bracket, 1e-8 to 1e-7 for the
        H2 one with a free D_K (its convexity bracket, :mod:`paperlib.synthesis.h2exact`).
    method : str
        How the bracket was computed.
    """

    lower: float
    upper: float
    method: str


@dataclass(frozen=True)
class Certificate:
    """The optimisation stage's primal and dual objective, in the user's units.

    The objective is ``gamma1^2`` (H-inf), ``gamma2^2`` (H2) or
    ``c1 gamma1^2 + c2 gamma2^2`` (mixed, ``c`` the weights; constrained form: ``gamma2^2``).

    Attributes
    ----------
    objective : str
        Which objective, in words.
    primal : float
        Objective at the solver's primal point (the LMIs with their margins).
    dual : float
        Lagrangian dual value of the LMIs *without* margins at the solver's dual point
        (``-b0' z``, ``b0`` the margin-free constant term). It would bound the LMI optimum
        from below for an exactly dual-feasible point; Clarabel's is feasible only to its
        tolerance, and measured it was *above* an achieved value: by 1.9e-5 (SGC 1997
        H-inf) and 0.3 % on the beam's H-inf problem, whose optimum is not attained (with
        the default reading's decay-rate floor: 0.27 % above the exact optimum, ``exact``),
        and on the beam's mixed problem at lyapunov_scale 0.7 the dual of a solve stopped at
        gap_tol 2e-8 (80 iterations) lay 0.9 % above the primal the default solve reached
        89 iterations later (``tests/benchmark_path_dependence.py``). On COMPleib's AC7
        (H-inf) the dual, as a level gamma, lay 3.4 % above a verified SLICOT controller's
        (1.2 % after the optimisation stage's re-solves, ``SynthesisOptions.resolve_passes``).
        Repairing the dual point (the least-norm correction to exact dual feasibility) does
        not help: the point sits on the boundary of the dual cone (smallest eigenvalue
        ~1e-12) and the correction (~1e-6) leaves the cone, as expected when the primal
        infimum is not attained (no interior dual point exists). So it is the solver's claim, not a
        rigorous certificate; ``gap`` says where the solver stopped, not how far the
        optimum is. Where the optimisation stage was re-solved
        (``SynthesisOptions.resolve_passes``) it is the lowest dual of all its solves (each
        poses the same LMIs in other coordinates): on the beam's mixed problem at
        lyapunov_scale 0.5, probed at its own scale, the first solve's dual lay 2.5e-3 above
        the primal of a re-solve.
    gap : float
        ``(primal - dual) / |primal|``.
    primal_residual, dual_residual : float
        Clarabel's relative primal and dual residuals at the returned point.
    dual_defect : float
        ``|r' x| / max(|primal|, |dual|, 1)`` in solver units, ``r`` the dual point's
        residual, x the primal point: where it is not small against ``gap``, the dual value is not even consistent
        at the solver's own point (:func:`~paperlib.synthesis.solver._dual_defect`; a solve
        above :data:`~paperlib.synthesis.options.DUAL_DEFECT_RTOL` is refused).
    status : str
        Solver status of the optimisation stage.
    solver_tol : float
        Tolerance the optimisation stage was solved to (after retries).
    exact : ExactOptimum or None
        The optimum bracketed by the two-Riccati gamma-iteration
        (:mod:`paperlib.synthesis.riccati`), for H-inf alone on a regular problem (D12 of full
        column rank, D21 of full row rank, the Riccati conditions holding at the solver's
        level), or by the H2 Riccati solution (:mod:`paperlib.synthesis.h2exact`), for H2
        alone on a regular problem with D_K fixed to 0 or scalar; None otherwise. Where it exists it is the certificate: a rigorous lower bound,
        unlike ``dual``, and the conditioning stage's relaxation is measured from its upper
        end, so the returned bound is a property of the problem, not of where the solver
        stopped (on the beam the solver's primal lies 0.27 % above it).
    contradicted_by : float or None
        For H-inf alone and H2 alone (where the LMIs are exact: every stabilising controller
        reaching a level gives them a feasible point there), the lowest level known to be
        reached: the returned controller's verified objective (``gamma^2`` of the loop the
        LMIs bound: with a decay-rate floor, the loop shifted by it) or the upper end of
        ``exact`` (the Riccati controller's level), when it lies below ``dual`` by more than
        :data:`~paperlib.synthesis.options.EXACT_CHECK_RTOL`; None otherwise (and for mixed
        problems, whose common-Lyapunov LMIs a controller can beat). Where it is set, ``dual``
        is contradicted and ``gap`` says nothing about the distance to the optimum (SGC
        1997's H-inf problem: its loop lies above the dual, the exact optimum 1.3e-5 below):
        on the beam's H-inf problem the dual lies 4e-4 above the
        verified level of the shifted loop (0.24 % above the exact optimum); on COMPleib's
        AC12 (H-inf) the dual is 0.097 while the design reaches 0.064 and the library's
        verified reference controller 6.5e-4 (``tests/benchmark_library.py``).
    """

    objective: str
    primal: float
    dual: float
    gap: float
    primal_residual: float
    dual_residual: float
    dual_defect: float
    status: str
    solver_tol: float
    exact: ExactOptimum | None = None
    contradicted_by: float | None = None

    @property
    def lower_bound(self) -> float | None:
        """A rigorous lower bound of the LMI optimum (the exact bracket's), or None."""
        return None if self.exact is None else self.exact.lower


@dataclass(frozen=True)
class SynthesisInfo:
    """How a design was obtained.

    Attributes
    ----------
    scaling : Scaling
    certificate : Certificate
        Primal and dual objective of the optimisation stage.
    nh_fixed_zero : bool
        Nh fixed to 0 (D_cl = 0 on the H2 channel forced by full-rank D12, D21).
    conditioning : str or None
        Conditioning stage that produced the controller: "fixed X", "X and Y", "central"
        (H-inf alone with an exact optimum: the two-Riccati central controller at the relaxed
        exact level), "H2 optimal" (H2 alone with an exact optimum: the optimal controller,
        at that optimum; both ``SynthesisOptions.riccati_controller``), or None for the
        optimum itself.
    relax_used : float
        Relaxation of the objective that stage was allowed (0 for the optimum).
    rho : float or None
        Trace bound of that stage.
    conditioning_margin : float or None
        Its margin t (smallest eigenvalue bound of [[Y, I], [I, X]]).
    cond_I_minus_XY : float or None
        Condition number of I - XY at the reconstructed point (for "central": of
        I - X Y / gamma^2 of the two Riccati solutions; None for "H2 optimal", whose formulas
        invert no such matrix).
    fastest_controller_pole : float
        Largest |pole| of the controller [rad/s].
    verification : str
        :meth:`paperlib.norms.Verification.summary` of the returned design.
    attempts : tuple of str
        Candidates tried before the returned one, and why each was rejected.
    decay_rate : float
        Closed-loop decay-rate floor sigma [rad/s] the design was computed with (every
        closed-loop pole has Re p <= -sigma; 0 for none): the option ``decay_rate``, or the
        engine's fallback after a loop that was not robustly stable
        (:data:`~paperlib.synthesis.options.DECAY_FLOOR_RTOL`).
    resolve_changes : tuple of float
        Relative change of the optimisation stage's objective made by each re-solve in the
        coordinates balancing the previous optimum (``SynthesisOptions.resolve_passes``);
        a negative change was kept, a positive one discarded. Empty: no re-solve.
    """

    scaling: Scaling
    certificate: Certificate
    nh_fixed_zero: bool
    conditioning: str | None
    relax_used: float
    rho: float | None
    conditioning_margin: float | None
    cond_I_minus_XY: float | None
    fastest_controller_pole: float
    verification: str
    attempts: tuple[str, ...] = ()
    decay_rate: float = 0.0
    resolve_changes: tuple[float, ...] = ()


@dataclass(frozen=True)
class Design:
    """A verified controller and what the LMI certified about it.

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y`` (so ``P.lft(K)`` is the closed loop).
    closed_loop : control.StateSpace
        Closed loop w -> z of the original plant.
    gamma1_bound, gamma2_bound : float or None
        H-inf and H2 levels certified by the LMI for this controller (None where not
        applicable); the objective of the optimum itself is in ``info.certificate``.
    gamma1, gamma2 : float or None
        Achieved H-inf norm of the z_inf rows and H2 norm of the z_2 rows, computed from the
        closed loop independently of the LMI (paper Remark 2).
    status : str
        Solver status of the stage that produced the controller.
    iterations : int
        Interior-point iterations, all stages.
    solve_time : float
        Solver time [s], all stages.
    wall_time : float
        Time of the whole call [s].
    info : SynthesisInfo
        Scaling, certificate, conditioning stage, verification summary.
    """

    K: ct.StateSpace
    closed_loop: ct.StateSpace
    gamma1_bound: float | None
    gamma2_bound: float | None
    gamma1: float | None
    gamma2: float | None
    status: str
    iterations: int
    solve_time: float
    wall_time: float
    info: SynthesisInfo = field(repr=False, default=None)

    def summary(self) -> str:
        """One line with bounds and achieved values side by side, and the certificate's gap.

        Examples
        --------
        >>> d.summary()                                        # doctest: +SKIP
        'gamma1: bound 9.51 achieved 9.5 (optimal, gap 1e-08, 40 it, 0.21 s)'
        """
        parts = []
        for label, b, a in (("gamma1", self.gamma1_bound, self.gamma1),
                            ("gamma2", self.gamma2_bound, self.gamma2)):
            if a is not None or b is not None:
                parts.append(f"{label}: bound {_fmt(b)} achieved {_fmt(a)}")
        cert = None if self.info is None else self.info.certificate
        gap = "" if cert is None else f", gap {cert.gap:.1g}"
        if cert is not None and cert.contradicted_by is not None:
            gap += " (dual contradicted by a reached level)"
        return "; ".join(parts) + (f" ({self.status}{gap}, {self.iterations} it, "
                                   f"{self.wall_time:.2f} s)")


def mixed_index(alpha1: float, alpha2: float, gamma1: float, gamma2: float) -> float:
    """The paper's index alpha1 gamma1^2 + alpha2 gamma2^2 (eq. 29/34).

    Examples
    --------
    >>> mixed_index(0.6, 0.4, 0.1, 0.2)
    0.022000000000000006
    """
    return float(alpha1 * gamma1 ** 2 + alpha2 * gamma2 ** 2)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"
