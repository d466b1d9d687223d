"""Verified LMI synthesis: H-inf, H2, mixed H2/H-inf and scaled-Lyapunov output feedback.

Paper sections 4-5 (eq. 25-41). Full-order dynamic output feedback through the change of
variables of Scherer, Gahinet & Chilali (1997), the paper's eq. (35)-(39) (there: R, S, K, L, M,
N; here: Y, X, Kh, Lh, Mh, Nh). Plant (paper eq. 22, python-control naming)::

    xdot = A x + B1 w + B2 u
    z    = C1 x + D11 w + D12 u          z = [z_inf; z_2] for the mixed problem
    y    = C2 x + D21 w                  (D22 = 0 is required)

and controller ``u = K y`` (``P.lft(K)`` is the closed loop w -> z).

Numerics: the plant is reduced to a minimal
realization, time scaled (s = w0 s') and normalised in w, z, u and y (units do not matter); a loose probe solve of the same
problem then gives the levels and the Lyapunov variables X, Y, from which z is rescaled (levels
O(1)) and the states are transformed so that X and Y become equal and diagonal (a balancing
of the LMI's own Lyapunov variables: without it, X ~ 1e6 against Y ~ 1e-4 let the solver's
relative tolerance break [[Y, I], [I, X]] > 0 and the controllers failed verification). Every
strict LMI carries a margin tied to the solver tolerance; after the optimum a conditioning
stage relaxes the objective by ``relax`` and maximises the smallest eigenvalue of
[[Y, I], [I, X]] with the traces of the Lyapunov variables bounded by rho. With an H2
channel it first keeps X (and Nh) at the optimum and moves Y, Mh, Lh and the levels
(:class:`_FixedXProblem`: the margin then needs an n x n cone instead of a 2n x 2n one);
if that gives no verified design, X and Y move together, with rho and relax increased
adaptively when a candidate fails. The controller is reconstructed from a balanced
factorization of I - XY with linear solves and mapped back to the original coordinates.
Wherever Kh enters one LMI only (H-inf alone, H2 alone, and the mixed problem with
lyapunov_scale >= 1, where the H2 Lyapunov LMI is implied), it is eliminated by the
projection lemma: that LMI splits into two of size n + nw + nz instead of one of
2n + nw + nz, and Kh is recovered in closed form afterwards
(measured on the beam: 12-17 ms per interior-point iteration instead of 21-28 ms). Every
returned controller is verified on the *original* plant (:func:`paperlib.norms.verify`):
closed loop stable and achieved norms not above the LMI bounds.

The compiled cvxpy problems take the plant data as Parameters (DPP), so designs on plants of
the same dimensions (sweeps over weights, Lyapunov scale or readings of the paper) re-use
one compiled problem when they share a :class:`Synthesizer`.

Modules, one per stage: :mod:`.options` (options and every tuning constant),
:mod:`.preprocess` (checks and normalisation), :mod:`.lmis` (the LMIs), :mod:`.solver`
(Clarabel, certificate, retries), :mod:`.riccati` (the exact H-inf optimum of regular
problems, which certifies H-inf designs and anchors their conditioning stage),
:mod:`.scaling` (probe), :mod:`.conditioning`,
:mod:`.reconstruct`, :mod:`.engine` (:class:`Synthesizer`, the driver), :mod:`.records`
(:class:`Design`, :class:`SynthesisInfo`, :class:`Certificate`, :class:`Scaling`),
:mod:`.api` (the public functions) and :mod:`.store` (designs on disk, so a run computes
each design once). The engine knows nothing of the paper's plant.
:mod:`.youla` is the other route to the mixed problem (imported on its own): Youla-Kucera
designs around an observer-based central controller with separate Lyapunov matrices per
channel (verified upper bounds of the true optimum that converge with the basis) and the
frequency-domain Lagrange dual on a grid (an estimate of the optimum from below);
:mod:`.multiplier` (imported on its own) turns that dual into a certified lower bound
(a rational multiplier and two Riccati equations).
"""
from __future__ import annotations

from ..errors import (InfeasibleError, NotStabilizableError, SolverError, SynthesisError,
                      VerificationError)
from .api import h2hinfsyn_lmi, h2syn_lmi, hinfsyn_lmi
from .engine import Synthesizer
from .options import SynthesisOptions, lmilab_options
from .records import Certificate, Design, ExactOptimum, Scaling, SynthesisInfo, mixed_index
from .store import DesignStore

__all__ = ["Certificate", "Design", "DesignStore", "ExactOptimum", "Scaling", "SynthesisInfo", "SynthesisOptions",
           "Synthesizer", "hinfsyn_lmi", "h2syn_lmi", "h2hinfsyn_lmi", "lmilab_options",
           "mixed_index", "SynthesisError", "SolverError", "InfeasibleError",
           "NotStabilizableError", "VerificationError"]
