"""Typed errors shared by the synthesis, verification and simulation code.

The synthesis errors are re-exported by :mod:`paperlib.synthesis`, which is where users
import them from; :class:`UnstableLoopError` by :mod:`paperlib.simulation`.
"""
from __future__ import annotations


class SynthesisError(RuntimeError):
    """Base class of every failure of an LMI synthesis call.

    Parameters
    ----------
    message : str
        Human-readable explanation.
    status : str, optional
        Solver status (cvxpy/Clarabel) or verification stage that failed.

    Attributes
    ----------
    message, status : str
        The explanation without the status suffix (for wrapping errors), and the status.
    """

    def __init__(self, message: str, status: str | None = None):
        super().__init__(message if status is None else f"{message} [status: {status}]")
        self.message = message
        self.status = status


class SolverError(SynthesisError):
    """The SDP solver failed or stopped with an inaccurate answer (status carried)."""


class InfeasibleError(SynthesisError):
    """The LMI problem was declared infeasible (e.g. ``hinf_max`` below the H-inf optimum)."""


class NotStabilizableError(SynthesisError, ValueError):
    """The plant is not stabilizable through u or not detectable through y."""


class VerificationError(SynthesisError):
    """The reconstructed controller failed independent verification.

    Raised when the closed loop is unstable, an achieved norm exceeds the LMI bound by more
    than the allowed tolerance, or the certified gamma1 exceeds ``hinf_max``.
    """


class UnstableLoopError(RuntimeError):
    """A closed loop to be simulated or analysed is not asymptotically stable."""


class IllConditionedModesError(ArithmeticError):
    """A modal decomposition is too ill-conditioned to reproduce the response it expands.

    Raised by :func:`paperlib.simulation.modal_step` when the modal sum misses the known
    initial value or slope of the step response by more than its tolerance (nearly
    defective eigenvalues).
    """
