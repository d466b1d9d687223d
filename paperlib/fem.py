"""Independent Euler-Bernoulli finite-element reference for the beam of section 2.

Used to check the modal model of :mod:`paperlib.beam` (eq. 4-17), so it shares nothing with it
but the parameter container: Hermite cubic elements, consistent mass matrix with the linear
density ``rho``, tip point mass ``m`` on the translational dof of the last node.

Two base conditions:

- ``"clamped"``: translation and rotation of node 0 fixed, i.e. the clamped-mass problem of
  eq. (4)-(6);
- ``"free"``: node 0 translates freely and carries the base mass ``M``; its rotation stays
  fixed because the beam is clamped onto the translating base (``w'(0, t) = 0``, eq. 2). This
  is the system of eq. (1)-(3), whose modal approximation is eq. (16). Its first eigenvalue is
  the rigid-body mode at 0.

With cubic Hermite elements the eigenvalue error decays like ``(beta / n_elements)^4``: 50
elements (the default) give relative errors of about 1e-9, 5e-8, 4e-7, 2e-6 on the first four
clamped modes. Beyond about 100 elements rounding (growing like ``eps n_elements^4``) dominates
the first mode, so more elements do not help.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import eigh

from paperlib.beam import BeamParams

__all__ = ["BASES", "DEFAULT_ELEMENTS", "element_matrices", "fem_matrices", "fem_frequencies"]

#: Allowed base conditions.
BASES: tuple[str, ...] = ("clamped", "free")

#: Default number of elements.
DEFAULT_ELEMENTS = 50


def element_matrices(EI: float, rho: float, le: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass matrices of one Hermite beam element.

    Dofs ``[w_1, le w_1', w_2, le w_2']``: the slopes are scaled by the element length so that
    all entries have the same units, which keeps the assembled matrices well conditioned (the
    eigenvalues are unchanged by this diagonal scaling).

    Parameters
    ----------
    EI : float
        Flexural rigidity [N m^2].
    rho : float
        Linear density [kg/m].
    le : float
        Element length [m].

    Returns
    -------
    k, m : numpy.ndarray
        ``(4, 4)`` stiffness [N/m] and mass [kg] matrices.
    """
    k = EI / le**3 * np.array([
        [12.0, 6.0, -12.0, 6.0],
        [6.0, 4.0, -6.0, 2.0],
        [-12.0, -6.0, 12.0, -6.0],
        [6.0, 2.0, -6.0, 4.0],
    ])
    m = rho * le / 420.0 * np.array([
        [156.0, 22.0, 54.0, -13.0],
        [22.0, 4.0, 13.0, -3.0],
        [54.0, 13.0, 156.0, -22.0],
        [-13.0, -3.0, -22.0, 4.0],
    ])
    return k, m


def fem_matrices(params: BeamParams, n_elements: int = DEFAULT_ELEMENTS,
                 base: str = "clamped") -> tuple[np.ndarray, np.ndarray]:
    """Assembled, constrained stiffness and mass matrices.

    Parameters
    ----------
    params : BeamParams
        Beam parameters (``EI``, ``rho``, ``L``, ``m`` and, for ``base="free"``, ``M``).
    n_elements : int
        Number of equal elements, >= 1.
    base : {"clamped", "free"}
        Base condition (see module docstring).

    Returns
    -------
    K, M : numpy.ndarray
        Square matrices over the free dofs; for ``"free"`` the first dof is the base
        translation ``y``, the last-but-one the tip translation in both cases.
    """
    if base not in BASES:
        raise ValueError(f"base = {base!r} is not allowed: expected one of {BASES}")
    if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)) or n_elements < 1:
        raise ValueError(f"n_elements = {n_elements!r} is not allowed: expected an integer >= 1")
    n_dof = 2 * (n_elements + 1)
    k_el, m_el = element_matrices(params.EI, params.rho, params.L / n_elements)
    stiffness = np.zeros((n_dof, n_dof))
    mass = np.zeros((n_dof, n_dof))
    for e in range(n_elements):
        dofs = slice(2 * e, 2 * e + 4)
        stiffness[dofs, dofs] += k_el
        mass[dofs, dofs] += m_el
    mass[n_dof - 2, n_dof - 2] += params.m
    if base == "free":
        mass[0, 0] += params.M
        keep = np.r_[0, 2:n_dof]
    else:
        keep = np.arange(2, n_dof)
    return stiffness[np.ix_(keep, keep)], mass[np.ix_(keep, keep)]


def fem_frequencies(params: BeamParams, n_modes: int, n_elements: int = DEFAULT_ELEMENTS,
                    base: str = "clamped") -> np.ndarray:
    """Lowest flexible natural frequencies [rad/s] from the FEM model.

    Parameters
    ----------
    params : BeamParams
        Beam parameters.
    n_modes : int
        Number of flexible frequencies returned.
    n_elements : int
        Number of elements.
    base : {"clamped", "free"}
        Base condition; for ``"free"`` the rigid-body mode (frequency 0) is dropped.

    Returns
    -------
    numpy.ndarray
        Increasing frequencies, shape ``(n_modes,)``.
    """
    stiffness, mass = fem_matrices(params, n_elements, base)
    skip = 1 if base == "free" else 0
    if n_modes < 1 or n_modes + skip > stiffness.shape[0]:
        raise ValueError(f"n_modes = {n_modes!r} is not allowed: expected 1 <= n_modes <= "
                         f"{stiffness.shape[0] - skip} for {n_elements} elements")
    # Shift-invert: eigenvalues mu = 1 / (omega^2 + shift) of (M, K + shift M). The lowest
    # modes become the largest mu and keep full relative accuracy even though
    # omega_max / omega_1 grows like n_elements^2 (a direct eigh(K, M) loses ~1e-7 there),
    # and K + shift M is positive definite also for the free base.
    shift = params.EI / (params.rho * params.L**4)
    mu = eigh(mass, stiffness + shift * mass, eigvals_only=True)[::-1]
    omega2 = 1.0 / mu[skip:n_modes + skip] - shift
    return np.sqrt(np.clip(omega2, 0.0, None))
