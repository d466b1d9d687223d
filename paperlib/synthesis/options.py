"""Options of the LMI engine and every tuning constant it uses (one place for each).

The constants are module-level names so that a reader sees, next to each value, why it was
chosen; the engine never changes them at run time.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..validate import check_positive as _check_positive

__all__ = ["SynthesisOptions", "lmilab_options"]

# --------------------------------------------------------------------------------------------
# tuning constants (the reason for each value is next to it)
# --------------------------------------------------------------------------------------------
MIN_WEIGHT = 1e-6   # smallest objective weight used for a level variable (see h2hinfsyn_lmi)

#: Relative smallest singular value of [A - lam I, B2] (or [A - lam I; C2]) below which a mode
#: is uncontrollable (unobservable); relative to the block's norm on the balanced data.
PBH_RTOL = 1e-10

#: Tolerance of the minimal realization of a transfer-function plant, relative to the
#: Frobenius norm of [[A, B], [C, D]] of its direct realization (SGC's plant: 6 states
#: reduced to 3 at 1e-12 .. 1e-6 under both OpenBLAS kernels tested, not at the default).
TF_MINREAL_RTOL = 1e-10
TIME_SCALE_RTOL = 1e-6   # poles below this times the fastest count as 0 for the time scale

#: Largest coefficient of the objective as the solver sees it (levels of the normalised
#: problem are O(1) after the probe). Clarabel stops where its residuals, relative to the
#: iterate's size (trace(X) ~ 1e4 on the beam), meet its tolerance; the larger the
#: objective against that, the closer to the LMI infimum it stops. Measured on the beam
#: (H-inf, H2, mixed (0.6, 0.4)) for 0.01 .. 1e4: each decade lowered the optimum
#: (H-inf 0.299 at 0.01, 0.1151 at 10, 0.1148 at 1e4, where a Riccati design on the plant
#: regularized by input noise 1e-4 gives 0.11479); from 30 on the mixed design's
#: conditioning stage failed (fallback to the optimum itself, 3-17 s instead of 1 s).
OBJECTIVE_WEIGHT = 10.0

#: Objective weights tried, in order, by the first probe solve (levels not yet O(1)).
PROBE_WEIGHTS = (OBJECTIVE_WEIGHT, 1.0, 0.1)
#: Factors on the z scale tried, in order, by the first probe solve when the solver fails or
#: calls the (uncapped, hence always feasible) LMIs infeasible.
PROBE_Z_FACTORS = (1.0, 1e-2, 1e-4)

LEVEL_RANGE = (1e-2, 1e2)   # scaled levels mu, nu outside this range trigger a z rescaling
XB_COND_MAX = 1e6   # cond([[Y, I], [I, X]]) above this triggers a Lyapunov balancing

RETRY_TOLERANCES = (1e-6, 1e-5)   # looser Clarabel tolerances tried after a failed solve
RETRY_REGULARIZATION = (1e-6,)    # larger static regularization tried after a failed solve
#: Largest accepted :attr:`~paperlib.synthesis.solver.SolveResult.dual_defect` of the
#: optimisation stage's accepted solve, or ten times that solve's tolerance or gap tolerance
#: if larger (the LMI-Toolbox emulation asks for a gap of 1e-2; its mixed design on the beam
#: has a defect of 5e-3 under the second environment). Above it the design is refused with a SolverError,
#: status "inconsistent_certificate": its dual value bounds nothing). Measured: at most 1.2e-5
#: on the beam's H-inf, H2 and mixed designs (both numerical environments); at most 7.7e-4 on the benchmark library's
#: designs within 0.5 % of their reference (``tests/benchmark_library.py``, last_run.txt);
#: 9.3e-3 and 0.11 on the library's designs that are refused (NN6 H-inf, FS H2), and with the
#: earlier probe (ten times its tolerance as margin) 6e-3 on the high-pass-W_u beam problem
#: whose dual lay 2.2x above a verified design's objective and up to 0.35 on designs 1-55 %
#: above their references (ROC4 H-inf, DLR1 H2). The probes (only X, Y used) are not checked.
DUAL_DEFECT_RTOL = 3e-3
PROBE_TOL = 1e-5                  # tolerance of the scaling probe (only X, Y, levels are used)
PROBE_OPTIONS = ("solver_tol", "margin", "static_regularization", "max_iter",
                 "variable_radius", "strictly_proper", "decay_rate")   # the options a probe solve depends on (its cache key)

AXIS_RTOL = 1e-9   # |Re s| <= AXIS_RTOL * max|s|: a pole named in a solver failure as undamped
CAP_RTOL = 1e-6   # relative excess of the gamma1 bound over hinf_max that is accepted
#: Scale of the H-inf cap row (mu / mu_max) * CAP_ROW_WEIGHT <= CAP_ROW_WEIGHT
#: (see :func:`paperlib.synthesis.lmis._cap_row`).
CAP_ROW_WEIGHT = 1.0
RELAX_LADDER = (1e-2, 3e-2, 1e-1)   # conditioning relaxations tried after a failed verification
#: Smallest trace-bound factor (``SynthesisOptions.rho_factors``) of the conditioning stage
#: for H-inf alone. On the beam the factor 2 is borderline there: its margin t came out
#: between -6e-4 and +2e-4 under 1e-10 perturbations of the data, and where it was positive
#: (4 of 10 seeds) the controller's fastest pole was 6e4-1.2e5 rad/s instead of 800-1200 and
#: the achieved level moved by 2e-4 (``tests/benchmark_perturbation.py``); from 1e2 on, every
#: seed takes the factor 1e2 (margin 4e-3): achieved within 1.7e-5, the unperturbed design
#: unchanged. On the benchmark library's 94 H-inf problems the fraction within 0.5 % stays
#: 78 of 81.
HINF_MIN_RHO_FACTOR = 1e2

#: Decay-rate floor of the engine's fallback, relative to the plant's time scale w0: when
#: the last candidate's closed loop fails verification as unstable or not robustly stable
#: (a pole on or within round-off of the imaginary axis: the LMI infimum sits at a loop
#: with a pole on the axis, e.g. COMPleib's ROC8 and ROC9 H2 problems), the design is
#: repeated with ``decay_rate = DECAY_FLOOR_RTOL * w0``. Measured on ROC8 / ROC9 (H2), LMI
#: optimum (``condition=False``): 1e-4 gave +0.06 % / +0.03 % above the reference, 1e-3
#: gave +0.6 % / +0.3 %; with the default conditioning stage, 1e-4 gives +0.18 % / +0.17 %.
DECAY_FLOOR_RTOL = 1e-4

#: Exact H-inf optimum of regular problems (:mod:`paperlib.synthesis.riccati`): relative width
#: of the bracket, and the relative thresholds of its tests. D12 (D21) counts as
#: full column (row) rank when its smallest singular value exceeds RICCATI_RANK_RTOL times its
#: largest; a Riccati solution is accepted when it is symmetric and its smallest eigenvalue is
#: above -RICCATI_PSD_RTOL times its norm (a mode that w cannot reach gives an exact 0, seen as
#: -8e-10 relative on the beam), its residual is below RICCATI_RESIDUAL_RTOL times its largest
#: term, and its closed loop has every pole at Re p < -RICCATI_STABLE_RTOL max|p|. That last
#: threshold is what refuses a problem that is not regular: on the beam without a decay-rate
#: floor (a double integrator that w cannot reach, an invariant zero of w -> y at s = 0) the
#: filter equation's closed loop had a pair at Re p = +-1.5e-9 max|p| that the solver split
#: either way, and with 1e-10 some levels passed (a false bracket 0.06 % above a verified
#: design); the slowest genuine pole of the beam with its 5e-3 rad/s floor is at -8.3e-6.
RICCATI_RTOL = 1e-10
RICCATI_RANK_RTOL = 1e-8
RICCATI_PSD_RTOL = 1e-8
RICCATI_RESIDUAL_RTOL = 1e-6
RICCATI_STABLE_RTOL = 1e-7
#: Relative step below a failed level at which the two-Riccati search confirms the failure
#: (:func:`paperlib.synthesis.riccati._bracket`): far above round-off, far below the
#: distance between the solver's level and the optimum (0.27 % on the beam).
RICCATI_CONFIRM_STEP = 1e-6
#: A verified achieved gamma1^2 below the exact bracket's lower end by more than this
#: (relative) contradicts the bracket, which is then dropped (the achieved norm is computed
#: to about 1e-9, :func:`paperlib.norms.hinf_norm`); a verified level of a single-channel
#: design below its certificate's dual value by more than this contradicts that dual
#: (``Certificate.contradicted_by``).
EXACT_CHECK_RTOL = 1e-6
#: Relative steps around the minimising scalar D_K of the exact H2 optimum at which its
#: convexity bracket is tried, smallest first (:mod:`paperlib.synthesis.h2exact`): the first
#: at which both neighbours lie above the minimum is taken. The bracket's width grows with
#: the step squared; measured on the beam, 1e-6 gives 1.5e-8 (relative, gamma2^2), and where
#: the evaluation noise (1e-8) defeats it a larger step is taken.
H2_DK_STEPS = (1e-6, 1e-5, 1e-4, 1e-3)

#: Re-solves of the optimisation stage in the coordinates that balance its own optimum
#: (``SynthesisOptions.resolve_passes``): at most RESOLVE_MAX_PASSES by default, stopping
#: after a pass that lowers the objective by less than RESOLVE_MIN_GAIN (relative). Where the
#: LMI infimum is approached only by growing variables, where Clarabel stops depends on the
#: coordinates, and a better-balanced start goes further. Measured on the benchmark library
#: (``tests/benchmark_library.py``, 182 designs, every pass forced): the first re-solve
#: lowered the objective by more than 1e-3 on 15 designs, by more than 1e-4 on 32, and
#: raised it (then discarded) on 56; the second pass still gained 1e-3 on 5. COMPleib's AC7
#: H-inf design came down from +2.2 % to +1.2 % above its reference, ROC2 H-inf from +1.9 %
#: to +0.75 %.
RESOLVE_MAX_PASSES = 3
RESOLVE_MIN_GAIN = 1e-4

FIXED_X_T0 = 0.2   # chord end t0 of the fixed-X margin, as a fraction of the smallest eig of X


@dataclass(frozen=True)
class SynthesisOptions:
    """Numerical options of the LMI engine (all keyword options of the synthesis functions).

    Attributes
    ----------
    solver_tol : float
        Clarabel's ``tol_feas`` and, unless ``gap_tol`` is given, ``tol_gap_abs``/``tol_gap_rel``.
    gap_tol : float or None
        Duality-gap tolerance alone (the LMI Toolbox's "relative accuracy"); None = solver_tol.
    margin : float or None
        Margin of every strict LMI (``F < 0`` is imposed as ``F <= -margin I``).
        None means ``10 * solver_tol``, so a solver-tolerance violation cannot break strictness.
    relax : float
        Conditioning stage: the objective may exceed the optimum by this fraction
        (0.002 = 0.2 %; the H-inf level then rises by at most about 0.1 %).
    condition : bool
        Run the conditioning stage (bounded X, Y, maximal margin of [[Y, I], [I, X]]); with an
        H2 channel and ``condition_fixed_x``, its fixed-X form first.
    condition_tol : float
        Solver tolerance of the conditioning stage. The controller is rebuilt from this
        stage's point, so where the solver stops here is where the controller is: with 1e-6
        and ``condition_gap_tol`` 1e-2 (the defaults until 2026-12) the point was a loose
        centring step, and a 1e-10 relative perturbation of the beam's data moved the mixed
        (0.6, 0.4) design's bounds by 2.6e-3, its achieved norms by 7.9e-4 and notebook 06's
        overshoot by 19 % (decay-rate floor 5e-3 rad/s, 3 seeds,
        ``tests/benchmark_perturbation.py``). Solved to 1e-9 / 1e-8 the same perturbation
        moves them by 2.2e-5 and 2.9e-5, the overshoot by 2.5e-3: the remaining spread is
        the optimum's own (3.4e-5), which the relaxed row passes on. Cost, measured on the
        same designs: 2.1 s instead of 1.7 s per mixed design; the benchmark library keeps
        149 / 156 within 0.5 % (170 s instead of 130 s wall on 2 workers).
    condition_gap_tol : float
        Duality-gap tolerance (absolute and relative, Clarabel stops at the first met) of
        the conditioning stage, whose objective is the margin t. See ``condition_tol``.
    condition_fixed_x : bool
        With an H2 channel, try the conditioning stage with X (and Nh) fixed at the optimum
        first (:class:`_FixedXProblem`: Y, Mh, Lh and the levels move, an n x n margin cone,
        trace(Y) <= the first rho factor times its value at the optimum); if it gives no
        verified design, the stage over X and Y together follows. Kh-eliminated structures
        only (H2 alone, mixed with lyapunov_scale >= 1). Off by default: it fixes X where the
        optimisation stopped, which is not a function of the problem (the optimum has no
        minimizer on the beam, ``tests/benchmark_drift.py``), and at the default
        conditioning tolerances Clarabel failed on it for the beam's mixed design.
    rho_factors : tuple of float
        Conditioning stage bounds ``trace(X), trace(Y) <= rho`` with rho = factor times the
        larger trace of X and Y at the optimum (so the optimum itself satisfies the first
        bound), tried smallest first; for H-inf alone those below
        :data:`HINF_MIN_RHO_FACTOR` are skipped. X and Y are positive definite there, so the bound also
        gives ``X, Y <= rho I``. Two linear constraints instead of two n x n semidefinite
        cones: measured on the beam's mixed design (0.6, 0.4), together with the scaled
        relaxed row of :func:`_relaxed_row`, 21 conditioning iterations at 24.5 ms instead
        of 22 at 28.3 ms, cond(I - XY) 4.4e7 instead of 7.7e7.
    minreal, balance, io_scale : bool
        Plant preprocessing: minimal realization, diagonal (Osborne) state balancing,
        input/output scaling of u and y. Balancing is off by default: on the beam plant built
        from balanced weight realizations (:mod:`paperlib.plant`) it made every solve stop
        "optimal_inaccurate" (measured, see ``tests/benchmark_synthesis.py``); the
        realization the plant is built in matters more than a diagonal rescaling of it.
    time_scale : float or None
        Frequency w0 of the time scaling s = w0 s'; None picks the geometric mean of the
        slowest and fastest nonzero plant poles; 1.0 disables it.
    variable_radius : float or None
        Bound on the Euclidean norm of the decision vector (the LMI Toolbox's feasibility
        radius; None for no bound).
    max_iter : int
        Clarabel iteration limit.
    static_regularization : float
        Clarabel's ``static_regularization_constant`` (Clarabel's default, 1e-8). A failed
        solve is retried with 1e-6 (:data:`RETRY_REGULARIZATION`). Measured on the beam's
        mixed problem: with 1e-6 throughout, the dual residual stalled near 1e-8 and the
        objective crept down for 70-100 iterations, stopping 4-19 % above the optimum that
        1e-8 reaches in about 30 iterations.
    probe_lyapunov_scale : float or None
        Mixed problems only: take the scaling probe (z scaling and Lyapunov balancing) at this
        Lyapunov scale instead of the design's own ``lyapunov_scale``. A sweep over the scale
        then pays one probe per process instead of one per point (probes are cached per
        plant and problem), deterministically. Measured on the beam, weights (0.6, 0.4),
        12 scales in [0.1, 10], ``condition=False``: 12.3 s instead of 21.8 s. None (the
        default): ``max(lyapunov_scale, 1)``. Below 1 the problem's own probe costs three
        times as much per iteration (Kh cannot be eliminated) and balanced worse: measured
        on the beam, weights (0.6, 0.4), with the optimisation stage's re-solves, the
        objective at lyapunov_scale 0.1, 0.2, ..., 0.9 came out 8.7e-6 to 5.2e-4 above the
        one reached from the probe at 1 (up to 2.5e-3 without the re-solves, with a dual
        claiming a gap of 5e-7), at up to 1.8 times the wall time.
    verify_rtol : float
        Allowed relative excess of an achieved norm over its LMI bound (0.001 = 0.1 %).
    accept_inaccurate : bool
        Accept Clarabel's reduced-accuracy ("optimal_inaccurate") answers. Off by default;
        the design is verified either way.
    decay_rate : float
        Closed-loop decay-rate floor sigma [rad/s, in the plant's time unit]: every
        closed-loop pole gets Re p <= -sigma. The LMIs are solved for the plant shifted to
        A + sigma I and the controller is shifted back (A_K - sigma I), so the actual loop
        is the shifted one moved left by sigma; its H-inf norm is at most the shifted loop's
        (maximum modulus on Re s >= 0) and its H2 norm too (the Gramian inequality gains
        -2 sigma P), so the bounds hold for it and are verified on it. 0 (the default):
        no floor, unless the fallback of :data:`DECAY_FLOOR_RTOL` applies.
    riccati_controller : bool
        For a single-channel problem with an exact optimum and the conditioning stage on,
        return the controller the Riccati solutions define instead of the LMI conditioning
        stage's point of largest margin (which stays the fallback if it fails
        verification): for H-inf alone (:mod:`.riccati`) Glover and Doyle's central
        controller at ``(1 + relax)`` times the exact optimum (SLICOT SB10FD,
        ``info.conditioning`` "central"), with the same bound as before; for H2 alone
        (:mod:`.h2exact`) the optimal controller (SLICOT SB10HD, "H2 optimal"), with the
        exact optimum as its bound (``relax_used`` 0: it is attained). Either is a smooth
        function of the data: on the beam, under 1e-10 perturbations, the H-inf design's
        achieved level moves by 3.7e-10, the conditioning stage's by 1.7e-5. Default True.
    resolve_passes : int or None
        Re-solves of the optimisation stage, each in the state coordinates that balance the
        previous optimum's X and Y (:func:`~paperlib.synthesis.scaling._balanced_at`): the
        lower objective is kept (both are feasible points of the same LMIs, and the design
        is verified either way), and the passes stop after one that gains less than
        :data:`RESOLVE_MIN_GAIN`. Each pass's relative change of the objective is recorded
        (``info.resolve_changes``): it measures how far where the solver stopped depends on
        the coordinates. None (the default): up to :data:`RESOLVE_MAX_PASSES` for a
        single-channel problem (H-inf alone or H2 alone) without an exact optimum (an exact
        optimum makes the bound independent of the path), and for a mixed problem that is
        conditioned (``condition``) or whose H2 Lyapunov LMI is explicit
        (``lyapunov_scale`` < 1, or separate input columns per channel); none otherwise.
        On the beam's mixed problem (weights (0.6, 0.4), the probe at
        ``max(lyapunov_scale, 1)``) the first re-solve lowered the objective by 1.8e-3,
        1.7e-4, 7.2e-5, 4.6e-5, 2.0e-5, 6e-6, 6e-6, 1.3e-5 and 1.8e-5 at lyapunov_scale
        0.1, 0.2, ..., 0.9, and by 2.9e-5 at 1. The unconditioned points of the sweeps
        with the LMI implied (112 of 121) are solved once: a re-solve would double their
        cost (measured on one machine: the 100-point alpha search 34 s instead of 19.5 s,
        the Pareto sweep 12 s instead of 8.8 s), and their bounds stay up to 3e-5 above
        the optimum.
    strictly_proper : bool
        Restrict the controller to be strictly proper, D_K = 0 (eq. 24 without the direct
        term). In the change of variables D_K = Nh when D22 = 0 (:mod:`.reconstruct`), so
        every stage (probe, optimisation, both conditioning forms) drops Nh as a variable and
        the reconstruction returns D_K = 0 exactly. With an H2 channel whose D_2c = 0 is
        imposed (Lemma 1, eq. 31), that condition becomes D11_2 = 0 on the H2 columns; a
        plant violating it raises InfeasibleError (status "h2_infinite"). Off by default.
    """

    solver_tol: float = 1e-8
    gap_tol: float | None = None
    margin: float | None = None
    relax: float = 2e-3
    condition: bool = True
    condition_tol: float = 1e-9
    condition_gap_tol: float = 1e-8
    condition_fixed_x: bool = False
    rho_factors: tuple[float, ...] = (2.0, 1e2, 1e4)
    minreal: bool = True
    balance: bool = False
    io_scale: bool = True
    time_scale: float | None = None
    variable_radius: float | None = None
    max_iter: int = 200
    static_regularization: float = 1e-8
    probe_lyapunov_scale: float | None = None
    verify_rtol: float = 1e-3
    accept_inaccurate: bool = False
    strictly_proper: bool = False
    decay_rate: float = 0.0
    resolve_passes: int | None = None
    riccati_controller: bool = True

    def __post_init__(self) -> None:
        _check_positive("solver_tol", self.solver_tol, upper=1.0)
        if self.gap_tol is not None:
            _check_positive("gap_tol", self.gap_tol, upper=1.0)
        if self.margin is not None:
            _check_positive("margin", self.margin, allow_zero=True)
        _check_positive("relax", self.relax, allow_zero=True, upper=1.0)
        _check_positive("condition_gap_tol", self.condition_gap_tol, upper=1.0)
        if not self.rho_factors or any(not np.isfinite(r) or r < 1 for r in self.rho_factors):
            raise ValueError(f"rho_factors = {self.rho_factors!r} is out of range: allowed a "
                             "non-empty tuple of finite values >= 1")
        _check_positive("static_regularization", self.static_regularization, upper=1e-2)
        _check_positive("verify_rtol", self.verify_rtol, allow_zero=True)
        if self.time_scale is not None:
            _check_positive("time_scale", self.time_scale)
        if self.variable_radius is not None:
            _check_positive("variable_radius", self.variable_radius)
        _check_positive("decay_rate", self.decay_rate, allow_zero=True)
        if self.probe_lyapunov_scale is not None:
            _check_positive("probe_lyapunov_scale", self.probe_lyapunov_scale)
        if not isinstance(self.riccati_controller, (bool, np.bool_)):
            raise ValueError(f"riccati_controller = {self.riccati_controller!r} is not allowed: "
                             "expected True or False")
        if not isinstance(self.strictly_proper, (bool, np.bool_)):
            raise ValueError(f"strictly_proper = {self.strictly_proper!r} is not allowed: "
                             "expected True or False")
        if self.resolve_passes is not None and (
                not isinstance(self.resolve_passes, (int, np.integer))
                or isinstance(self.resolve_passes, bool) or not 0 <= self.resolve_passes <= 10):
            raise ValueError(f"resolve_passes = {self.resolve_passes!r} is out of range: "
                             "allowed None or an integer in [0, 10]")
        if not isinstance(self.max_iter, (int, np.integer)) or self.max_iter < 1:
            raise ValueError(f"max_iter = {self.max_iter!r} is out of range: allowed integer >= 1")

    @property
    def lmi_margin(self) -> float:
        """The margin actually used for strict LMIs."""
        return 10.0 * self.solver_tol if self.margin is None else self.margin


def lmilab_options(**overrides: Any) -> SynthesisOptions:
    """Options that emulate the 2005 MATLAB LMI Control Toolbox process (paper ref. [8]).

    The toolbox (``hinfmix``/``mincx``) worked on the raw realization, bounded the decision
    vector by a feasibility radius of 1e8 and stopped at a relative accuracy of 1e-2; it
    returned the LMI bounds, without a conditioning stage and without re-solves.
    """
    base = dict(solver_tol=1e-8, gap_tol=1e-2, condition=False, minreal=False, balance=False,
                io_scale=False, time_scale=1.0, variable_radius=1e8, accept_inaccurate=True,
                resolve_passes=0)
    base.update(overrides)
    return SynthesisOptions(**base)

