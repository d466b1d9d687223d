"""Flexible cantilever beam on a translating base: Xie & Yao, section 2, eq. (1)-(17), Table 1.

The beam is clamped onto a base of mass ``M`` that translates (coordinate ``y``) under the
force ``u``; a payload ``m`` sits at the free tip. The elastic deflection is expanded in the
modes of the *clamped-mass* problem, eq. (4)-(6) (base held fixed, tip mass kept),
``w(x, t) = sum_j phi_j(x) q_j(t)`` (eq. 9), which gives the rigid + flexible model of
eq. (16)-(17).

Characteristic equation
-----------------------
With ``s = x / L`` and ``phi(x) = cosh(b s) - cos(b s) - sigma (sinh(b s) - sin(b s))`` the
clamped conditions (5) hold identically. For ``w = phi(x) e^{i omega t}`` the tip conditions (6)
are ``phi''(L) = 0`` and ``EI phi'''(L) = -m omega^2 phi(L)``. The first gives
``sigma = (cosh b + cos b) / (sinh b + sin b)``. In the second, ``phi'''`` carries ``(b / L)^3``
while ``omega^2 = EI b^4 / (rho L^4)``, so dividing by ``EI (b / L)^3`` leaves the mass ratio
``mu = m / (rho L)`` multiplied by ``b``. Multiplying by ``sinh b + sin b`` and using
``cosh^2 - sinh^2 = 1`` yields the *corrected* equation

    1 + cos(b) cosh(b) + mu * b * (cos(b) sinh(b) - sin(b) cosh(b)) = 0,

whereas the paper prints it without the factor ``b`` (``form="printed"``); that equation does
not follow from eq. (6). For ``m = 0`` both reduce to the cantilever equation
``1 + cos b cosh b = 0`` (roots 1.8751, 4.6941, 7.8548, ...).

Numerics
--------
The hyperbolic functions are never differenced directly: ``cosh z - sigma sinh z`` is evaluated
as ``exp(-z) + (1 - sigma) sinh z`` with ``1 - sigma`` computed in closed form, so mode shapes
stay accurate for high modes. The characteristic equations are divided by ``cosh(b)``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from numbers import Real

import control
import numpy as np
from scipy.optimize import brentq

__all__ = [
    "BeamParams",
    "FORMS",
    "ModeShapes",
    "characteristic_roots",
    "clamped_mass_frequencies",
    "mode_shapes",
    "M_rf",
    "modal_model",
    "plant",
]

#: Allowed values of the ``form`` argument: the corrected characteristic equation (derived
#: from eq. 6) or the one printed in the paper after eq. (7).
FORMS: tuple[str, ...] = ("corrected", "printed")

#: Step of the beta grid used to bracket roots of the characteristic equation. Consecutive
#: roots are about pi apart, so 0.01 cannot skip a pair of sign changes.
_BETA_STEP = 0.01

#: Number of Gauss-Legendre nodes for the integrals over [0, L] (normalisation of eq. 7).
#: The integrands are entire functions of bandwidth ~beta_n; 200 nodes give machine precision
#: up to beta ~ 100 (about 30 modes).
_GAUSS_NODES = 200

#: (lower bound, lower inclusive, upper bound, upper inclusive, unit) of each BeamParams field.
_RANGES: dict[str, tuple[float, bool, float, bool, str]] = {
    "E": (0.0, False, math.inf, False, "N/m^2"),
    "h": (0.0, False, math.inf, False, "m"),
    "b": (0.0, False, math.inf, False, "m"),
    "L": (0.0, False, math.inf, False, "m"),
    "rho": (0.0, False, math.inf, False, "kg/m"),
    "M": (0.0, False, math.inf, False, "kg"),
    "m": (0.0, True, math.inf, False, "kg"),
    "zeta": (0.0, True, 1.0, False, "-"),
}


def _range_text(name: str) -> str:
    """Human-readable allowed range of field ``name``, e.g. ``'m >= 0 [kg]'``."""
    lo, lo_incl, hi, hi_incl, unit = _RANGES[name]
    low = f"{lo:g} {'<=' if lo_incl else '<'} {name}"
    if math.isinf(hi):
        text = f"{name} {'>=' if lo_incl else '>'} {lo:g}"
    else:
        text = f"{low} {'<=' if hi_incl else '<'} {hi:g}"
    return f"{text} [{unit}]"


def _check_field(name: str, value: object) -> None:
    """Raise if ``value`` is not a finite real number inside the range of field ``name``."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise TypeError(
            f"BeamParams.{name} = {value!r} is not a real number: "
            f"expected a finite float with {_range_text(name)}"
        )
    lo, lo_incl, hi, hi_incl, _ = _RANGES[name]
    v = float(value)
    ok = math.isfinite(v) and (v >= lo if lo_incl else v > lo) and (v <= hi if hi_incl else v < hi)
    if not ok:
        raise ValueError(
            f"BeamParams.{name} = {value!r} is out of range: allowed {_range_text(name)}"
        )


@dataclass(frozen=True)
class BeamParams:
    """Physical parameters of the beam on a translating base (Table 1 of the paper).

    Parameters
    ----------
    E : float
        Young's modulus [N/m^2] (aluminium, 71.7e9).
    h : float
        Beam thickness [m] (2.3 mm).
    b : float
        Beam width [m] (39.8 mm).
    L : float
        Beam length [m] (300 mm).
    rho : float
        Linear mass density [kg/m] (0.2563).
    M : float
        Base mass [kg] (2.7).
    m : float
        Tip payload mass [kg]. Table 1 gives the range 0 to 0.5 kg; the default is 0 and the
        nominal value is chosen by the caller.
    zeta : float
        Modal damping ratio applied to every clamped-mass mode in eq. (17),
        ``C_ff = diag(2 zeta omega_i)``. Not stated in the paper: 0.005 is a documented default.

    Raises
    ------
    TypeError
        If a field is not a real number (``bool`` and ``str`` are rejected).
    ValueError
        If a field is not finite or out of its range (message names field, value and range).
    """

    E: float = 71.7e9  # Young's modulus [N/m^2]
    h: float = 2.3e-3  # thickness [m]
    b: float = 39.8e-3  # width [m]
    L: float = 0.3  # length [m]
    rho: float = 0.2563  # linear density [kg/m]
    M: float = 2.7  # base mass [kg]
    m: float = 0.0  # tip payload [kg], Table 1 range 0 .. 0.5
    zeta: float = 0.005  # modal damping ratio [-], unstated in the paper

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            _check_field(field.name, getattr(self, field.name))

    @property
    def EI(self) -> float:
        """Flexural rigidity ``E b h^3 / 12`` [N m^2]."""
        return self.E * self.b * self.h**3 / 12.0

    @property
    def mass_ratio(self) -> float:
        """Tip-mass to beam-mass ratio ``m / (rho L)`` [-]."""
        return self.m / (self.rho * self.L)

    @property
    def frequency_scale(self) -> float:
        """``sqrt(EI / (rho L^4))`` [rad/s], so that ``omega_i = frequency_scale * beta_i^2``."""
        return math.sqrt(self.EI / (self.rho * self.L**4))


def _check_form(form: str) -> None:
    if form not in FORMS:
        raise ValueError(f"form = {form!r} is not allowed: expected one of {FORMS}")


def _check_n_modes(n_modes: int) -> None:
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes = {n_modes!r} is not allowed: expected an integer >= 1")


def _char_scaled(beta: np.ndarray, mu: float, form: str) -> np.ndarray:
    """Characteristic function after eq. (7) divided by ``cosh(beta)``.

    ``corrected``: ``1/cosh b + cos b + mu b (cos b tanh b - sin b)``;
    ``printed``:   ``1/cosh b + cos b + mu   (cos b tanh b - sin b)``.
    """
    beta = np.asarray(beta, dtype=float)
    factor = mu * beta if form == "corrected" else mu
    return 1.0 / np.cosh(beta) + np.cos(beta) + factor * (np.cos(beta) * np.tanh(beta) - np.sin(beta))


def characteristic_roots(params: BeamParams, n_modes: int, form: str = "corrected") -> np.ndarray:
    """First ``n_modes`` positive roots ``beta_i`` of the clamped-mass characteristic equation.

    Sign changes are bracketed on a grid of step ``_BETA_STEP`` (the equation divided by
    ``cosh(beta)``), each bracket is refined with :func:`scipy.optimize.brentq`.

    Parameters
    ----------
    params : BeamParams
        Beam parameters; only ``m / (rho L)`` matters.
    n_modes : int
        Number of roots, >= 1.
    form : {"corrected", "printed"}
        Corrected equation derived from eq. (6), or the one printed after eq. (7).

    Returns
    -------
    numpy.ndarray
        Increasing roots, shape ``(n_modes,)``.
    """
    _check_form(form)
    _check_n_modes(n_modes)
    mu = params.mass_ratio
    upper = math.pi * (n_modes + 1)
    while True:
        grid = np.arange(_BETA_STEP, upper + _BETA_STEP, _BETA_STEP)
        f = _char_scaled(grid, mu, form)
        idx = np.nonzero((f[:-1] == 0.0) | (np.sign(f[:-1]) * np.sign(f[1:]) < 0))[0]
        if idx.size >= n_modes:
            break
        upper *= 2.0
    return np.array([_refine_root(grid[i], grid[i + 1], mu, form) for i in idx[:n_modes]])


def _refine_root(lo: float, hi: float, mu: float, form: str) -> float:
    """Root of the scaled characteristic function in ``[lo, hi)`` (``lo`` if it is exact)."""
    if _char_scaled(lo, mu, form) == 0.0:
        return float(lo)
    return float(brentq(lambda beta: float(_char_scaled(beta, mu, form)), lo, hi,
                        xtol=1e-14, rtol=1e-15))


def clamped_mass_frequencies(params: BeamParams, n_modes: int, form: str = "corrected") -> np.ndarray:
    """Natural frequencies of the clamped-mass beam, eq. (4)-(6) [rad/s].

    ``omega_i = sqrt(EI / (rho L^4)) beta_i^2`` (text after eq. 7) with ``beta_i`` from
    :func:`characteristic_roots`.

    Parameters
    ----------
    params : BeamParams
        Beam parameters.
    n_modes : int
        Number of modes, >= 1.
    form : {"corrected", "printed"}
        Which characteristic equation to solve (see module docstring).

    Returns
    -------
    numpy.ndarray
        Increasing frequencies [rad/s], shape ``(n_modes,)``.
    """
    return params.frequency_scale * characteristic_roots(params, n_modes, form) ** 2


def _one_minus_sigma(beta: np.ndarray) -> np.ndarray:
    """``1 - sigma`` with ``sigma = (cosh b + cos b) / (sinh b + sin b)``, free of cancellation."""
    return (np.sin(beta) - np.cos(beta) - np.exp(-beta)) / (np.sinh(beta) + np.sin(beta))


def _shape_unit(z: np.ndarray, one_minus_sigma: np.ndarray, order: int) -> np.ndarray:
    """``d^k/dz^k [cosh z - cos z - sigma (sinh z - sin z)]`` for k = ``order`` in 0..4.

    Uses ``H0 = cosh z - sigma sinh z = e^-z + (1 - sigma) sinh z``,
    ``H1 = sinh z - sigma cosh z = -e^-z + (1 - sigma) cosh z`` and the trigonometric parts
    ``T0 = -cos z + sigma sin z``, ``T1 = sin z + sigma cos z``.
    """
    sigma = 1.0 - one_minus_sigma
    h0 = np.exp(-z) + one_minus_sigma * np.sinh(z)
    h1 = -np.exp(-z) + one_minus_sigma * np.cosh(z)
    t0 = -np.cos(z) + sigma * np.sin(z)
    t1 = np.sin(z) + sigma * np.cos(z)
    return {0: h0 + t0, 1: h1 + t1, 2: h0 - t0, 3: h1 - t1, 4: h0 + t0}[order]


@dataclass(frozen=True)
class ModeShapes:
    """Mass-normalised clamped-mass mode shapes, eq. (7).

    ``phi_j(x) = C_j [cosh(beta_j x/L) - cos(beta_j x/L) - sigma_j (sinh(beta_j x/L) - sin(beta_j x/L))]``
    with ``sigma_j = (cosh beta_j + cos beta_j) / (sinh beta_j + sin beta_j)`` (from
    ``phi''(L) = 0``) and ``C_j`` such that ``int rho phi_j^2 dx + m phi_j(L)^2 = 1``.

    Attributes
    ----------
    L : float
        Beam length [m].
    beta : numpy.ndarray
        Roots ``beta_j`` of the characteristic equation.
    sigma : numpy.ndarray
        Shape coefficients ``sigma_j``.
    scale : numpy.ndarray
        Normalisation constants ``C_j`` [kg^-1/2].
    omega : numpy.ndarray
        Natural frequencies ``omega_j`` [rad/s].
    """

    L: float
    beta: np.ndarray
    sigma: np.ndarray
    scale: np.ndarray
    omega: np.ndarray

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return int(self.beta.size)

    def derivative(self, x: np.ndarray, order: int = 0) -> np.ndarray:
        """``d^k phi_j / dx^k`` at positions ``x`` [m], shape ``(n_modes, *x.shape)``.

        Parameters
        ----------
        x : array_like
            Positions along the beam, ``0 <= x <= L``.
        order : int
            Derivative order ``k`` in 0..4.
        """
        if order not in (0, 1, 2, 3, 4):
            raise ValueError(f"order = {order!r} is not allowed: expected 0, 1, 2, 3 or 4")
        x = np.asarray(x, dtype=float)
        shape = (-1,) + (1,) * x.ndim
        beta = self.beta.reshape(shape)
        z = beta * x / self.L
        unit = _shape_unit(z, _one_minus_sigma(beta), order)
        return self.scale.reshape(shape) * (beta / self.L) ** order * unit

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """``phi_j(x)``, shape ``(n_modes, *x.shape)``."""
        return self.derivative(x, 0)

    def d2(self, x: np.ndarray) -> np.ndarray:
        """Curvature ``phi_j''(x)`` [1/(m kg^1/2)]."""
        return self.derivative(x, 2)

    def d3(self, x: np.ndarray) -> np.ndarray:
        """``phi_j'''(x)`` (shear)."""
        return self.derivative(x, 3)

    @property
    def tip(self) -> np.ndarray:
        """Tip values ``phi_j(L)``, shape ``(n_modes,)``."""
        return self.derivative(np.array(self.L), 0)

    def integral(self) -> np.ndarray:
        """``int_0^L phi_j(x) dx`` in closed form, shape ``(n_modes,)``.

        ``(L / beta) [sinh b - sigma cosh b - sin b - sigma cos b + 2 sigma]``.
        """
        b, oms = self.beta, _one_minus_sigma(self.beta)
        sigma = 1.0 - oms
        h1 = -np.exp(-b) + oms * np.cosh(b)
        return self.scale * self.L / b * (h1 - np.sin(b) - sigma * np.cos(b) + 2.0 * sigma)


def _gauss(L: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on ``[0, L]``."""
    t, w = np.polynomial.legendre.leggauss(_GAUSS_NODES)
    return 0.5 * L * (t + 1.0), 0.5 * L * w


def mode_shapes(params: BeamParams, n_modes: int, form: str = "corrected") -> ModeShapes:
    """Clamped-mass mode shapes normalised as in eq. (7).

    Parameters
    ----------
    params : BeamParams
        Beam parameters.
    n_modes : int
        Number of modes, >= 1.
    form : {"corrected", "printed"}
        Characteristic equation for ``beta_j``. With ``"printed"`` and ``m > 0`` the shapes do
        not satisfy the tip shear condition of eq. (6) and are not mutually orthogonal; they
        are still normalised by the diagonal of eq. (7).

    Returns
    -------
    ModeShapes
    """
    beta = characteristic_roots(params, n_modes, form)
    unit = ModeShapes(L=params.L, beta=beta, sigma=1.0 - _one_minus_sigma(beta),
                      scale=np.ones_like(beta), omega=params.frequency_scale * beta**2)
    x, w = _gauss(params.L)
    norm2 = params.rho * (unit(x) ** 2) @ w + params.m * unit.tip**2
    shapes = dataclasses.replace(unit, scale=1.0 / np.sqrt(norm2))
    for array in (shapes.beta, shapes.sigma, shapes.scale, shapes.omega):
        array.setflags(write=False)  # the dataclass is frozen: so are its arrays
    return shapes


def M_rf(params: BeamParams, n_modes: int, form: str = "corrected") -> np.ndarray:
    """Rigid-flexible coupling ``[M_rf]_j = rho int_0^L phi_j dx + m phi_j(L)``, eq. (16).

    Returns
    -------
    numpy.ndarray
        Shape ``(n_modes,)`` [kg^1/2].
    """
    shapes = mode_shapes(params, n_modes, form)
    return params.rho * shapes.integral() + params.m * shapes.tip


def modal_model(params: BeamParams, n_modes: int = 2,
                form: str = "corrected") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness matrices of eq. (16)-(17).

    Generalized coordinates ``q = [y, q_1, ..., q_n]``:
    ``M = [[M + m + rho L, M_rf], [M_rf^T, I]]``, ``C = blkdiag(0, diag(2 zeta omega_i))``,
    ``K = blkdiag(0, diag(omega_i^2))``.

    Parameters
    ----------
    params : BeamParams
        Beam parameters.
    n_modes : int
        Number ``n`` of flexible modes kept (the paper uses 2).
    form : {"corrected", "printed"}
        Characteristic equation for the clamped-mass frequencies.

    Returns
    -------
    M, C, K : numpy.ndarray
        ``(n+1, n+1)`` matrices.
    """
    shapes = mode_shapes(params, n_modes, form)
    coupling = params.rho * shapes.integral() + params.m * shapes.tip
    mass = np.eye(n_modes + 1)
    mass[0, 0] = params.M + params.m + params.rho * params.L
    mass[0, 1:] = coupling
    mass[1:, 0] = coupling
    damping = np.diag(np.concatenate(([0.0], 2.0 * params.zeta * shapes.omega)))
    stiffness = np.diag(np.concatenate(([0.0], shapes.omega**2)))
    return mass, damping, stiffness


def plant(params: BeamParams, n_modes: int = 2, form: str = "corrected") -> control.StateSpace:
    """State-space model of eq. (17) from the base force to the tip and base positions.

    States ``[y, q_1..q_n, y_dot, q_1_dot..q_n_dot]``, input ``u`` [N], outputs
    ``p_tip = y + w(L, t)`` [m] (non-collocated), ``w_tip = sum_j phi_j(L) q_j`` [m] and
    ``y_base = y`` [m] (collocated).

    Note that ``C`` is diagonal in the clamped-mass modes, not in the modes of the free-base
    system, so the damping ratios of the coupled flexible poles are close to, but not exactly,
    ``zeta``.

    Parameters
    ----------
    params : BeamParams
        Beam parameters.
    n_modes : int
        Number of flexible modes.
    form : {"corrected", "printed"}
        Characteristic equation for the clamped-mass frequencies.

    Returns
    -------
    control.StateSpace
        System named ``'beam'`` with ``2 (n+1)`` states, 1 input and 3 outputs.
    """
    mass, damping, stiffness = modal_model(params, n_modes, form)
    n = n_modes + 1
    force = np.zeros((n, 1))
    force[0, 0] = 1.0
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    b = np.vstack([np.zeros((n, 1)), np.linalg.solve(mass, force)])
    tip = mode_shapes(params, n_modes, form).tip
    c = np.zeros((3, 2 * n))
    c[0, 0], c[0, 1:n] = 1.0, tip
    c[1, 1:n] = tip
    c[2, 0] = 1.0
    coords = ["y"] + [f"q{j}" for j in range(1, n)]
    return control.ss(a, b, c, np.zeros((3, 1)), inputs=["u"],
                      outputs=["p_tip", "w_tip", "y_base"],
                      states=coords + [f"{s}_dot" for s in coords], name="beam")
