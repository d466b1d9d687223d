"""The paper's numbers (and a few closed-form ones) with their source and tolerance.

Each entry is a :class:`Reference`. Notebooks compare what they compute against an entry with
:func:`check` (asserts, returns a stable one-line string for ``# NBVAL_CHECK_OUTPUT`` cells) or
:func:`compare` (no assertion; for paper-vs-ours tables where a mismatch is a finding).

Meaning of ``rtol``
-------------------
A computed value ``x`` *agrees* with a reference ``r`` when ``|x - r.value| <= r.rtol * |r.value|``
(for ``value == 0``: ``x == 0``). For numbers printed in the paper ``rtol`` is the print
precision, half a unit of the last printed digit relative to the value (``0.286`` ->
``0.0005 / 0.286 = 1.7e-3``), computed from the printed text by :func:`_printed`: agreement
means "rounds to what the paper prints". Chosen inputs of the paper (alpha_1, the alpha search
grid, the set-point) are exact (``rtol = 1e-12``). Closed-form references carry the precision
of their tabulated digits. Looser reproduction tolerances are the caller's choice, not the registry's.

Weight definitions of section 6 live in :mod:`paperlib.weights`, not here.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from decimal import Decimal
from types import MappingProxyType

__all__ = ["Reference", "REFERENCES", "get", "check", "compare"]


@dataclass(frozen=True)
class Reference:
    """One reference number.

    Attributes
    ----------
    name : str
        Registry key, e.g. ``"mixed.gamma1"``.
    value : float
        The number, in SI units where it has a unit.
    source : str
        Where it comes from (paper section/table/equation, or a textbook).
    rtol : float
        Relative tolerance of agreement (see the module docstring), >= 0.
    unit : str
        Unit of ``value`` (``""`` if dimensionless).
    """

    name: str
    value: float
    source: str
    rtol: float
    unit: str = ""

    def __post_init__(self) -> None:
        if not math.isfinite(self.value):
            raise ValueError(f"Reference {self.name!r}: value must be finite")
        if not (math.isfinite(self.rtol) and self.rtol >= 0.0):
            raise ValueError(f"Reference {self.name!r}: rtol must be finite and >= 0")

    def agrees(self, value: float) -> bool:
        """True iff ``|value - self.value| <= rtol |self.value|``."""
        value = float(value)
        return math.isfinite(value) and abs(value - self.value) <= self.rtol * abs(self.value)

    def rel_error(self, value: float) -> float:
        """``(value - self.value) / |self.value|`` (``nan`` if the reference is 0)."""
        if self.value == 0.0:
            return math.nan
        return (float(value) - self.value) / abs(self.value)


def _printed(name: str, text: str, source: str, unit: str = "", exp10: int = 0) -> Reference:
    """Reference from a number as printed (``"0.286"``, ``"7.76e-2"``); rtol = print precision.

    ``exp10`` converts the printed unit to SI exactly (``-3`` for mm, ``9`` for GPa); it does
    not change rtol.
    """
    dec = Decimal(text)
    half_ulp = Decimal(5).scaleb(dec.as_tuple().exponent - 1)
    rtol = float(half_ulp / abs(dec)) if dec != 0 else 0.0
    return Reference(name, float(dec.scaleb(exp10)), source, rtol, unit)


def _exact(name: str, value: float, source: str, unit: str = "") -> Reference:
    """A chosen input of the paper (a design parameter, not a result): agreement up to 1e-12."""
    return Reference(name, float(value), source, 1e-12, unit)


_S6 = "Xie & Yao 2005, section 6"
_T1 = "Xie & Yao 2005, Table 1"
_BLEVINS = ("clamped-free Euler-Bernoulli beam, roots of 1 + cos b cosh b = 0 "
            "(e.g. Blevins, Formulas for Natural Frequency and Mode Shape, table 8-1)")

_ENTRIES: tuple[Reference, ...] = (
    # --- section 6: single-objective optima
    _printed("h2_alone.gamma2", "0.286", f"{_S6}: optimal H2 norm alone"),
    _printed("hinf_alone.gamma1", "0.219", f"{_S6}: optimal H-inf norm alone"),
    # --- section 6: mixed H2/H-inf with P2 = P_inf, eq. (33)-(34)
    _exact("mixed.alpha1", 0.6, f"{_S6}: weight factor alpha_1 chosen from the tradeoff curve (Fig. 4)"),
    _exact("mixed.alpha2", 0.4, f"{_S6}: weight factor alpha_2 = 1 - alpha_1"),
    _printed("mixed.gamma1", "0.241", f"{_S6}: optimal gamma_1 of (34), P2 = P_inf"),
    _printed("mixed.gamma2", "0.327", f"{_S6}: optimal gamma_2 of (34), P2 = P_inf"),
    _printed("mixed.index", "7.76e-2", f"{_S6}: index alpha_1 gamma_1^2 + alpha_2 gamma_2^2, P2 = P_inf"),
    # --- section 6: scaled Lyapunov matrix P2 = alpha P_inf, eq. (40)-(41)
    _printed("scaled.alpha", "0.7", f"{_S6}: best scaling alpha (linear search 0.1..10, step 0.1)"),
    _printed("scaled.gamma1", "0.247", f"{_S6}: gamma_1 at alpha = 0.7"),
    _printed("scaled.gamma2", "0.305", f"{_S6}: gamma_2 at alpha = 0.7"),
    _printed("scaled.index", "7.37e-2", f"{_S6}: index at alpha = 0.7"),
    _exact("scaled.alpha_min", 0.1, f"{_S6}: start of the alpha search"),
    _exact("scaled.alpha_max", 10.0, f"{_S6}: end of the alpha search"),
    _exact("scaled.alpha_step", 0.1, f"{_S6}: step of the alpha search"),
    # --- section 6: problem set-up
    _exact("model.n_flexible_modes", 2, f"{_S6}: one rigid mode and two flexible modes"),
    _exact("setpoint.p_tip", 1.0, f"{_S6}: set-point p(L, t) = 1 m", "m"),
    # --- Table 1 (SI units; rtol from the printed digits)
    _printed("table1.E", "71.7", f"{_T1}: Young modulus 71.7e9 N/m^2", "N/m^2", 9),
    _printed("table1.h", "2.3", f"{_T1}: thickness 2.3 mm", "m", -3),
    _printed("table1.b", "39.8", f"{_T1}: width 39.8 mm", "m", -3),
    _printed("table1.L", "300", f"{_T1}: length 300 mm", "m", -3),
    _printed("table1.rho", "0.2563", f"{_T1}: linear density 0.2563 kg/m", "kg/m"),
    _printed("table1.M", "2.7", f"{_T1}: base mass 2.7 kg", "kg"),
    Reference("table1.m_min", 0.0, f"{_T1}: payload at the tip, 0 till 0.5 kg", 0.0, "kg"),
    _printed("table1.m_max", "0.5", f"{_T1}: payload at the tip, 0 till 0.5 kg", "kg"),
    # --- closed form: clamped-free (cantilever) beam, m = 0
    Reference("cantilever.beta1", 1.87510407, _BLEVINS, 1e-8),
    Reference("cantilever.beta2", 4.69409113, _BLEVINS, 1e-8),
    Reference("cantilever.beta3", 7.85475744, _BLEVINS, 1e-8),
)

_registry = {ref.name: ref for ref in _ENTRIES}
if len(_registry) != len(_ENTRIES):  # pragma: no cover - guards edits of the table above
    raise RuntimeError("duplicate reference names in paperlib.reference")

#: Read-only registry ``name -> Reference``.
REFERENCES: Mapping[str, Reference] = MappingProxyType(_registry)


def get(name: str) -> Reference:
    """The reference called ``name``; KeyError lists the known names if it does not exist."""
    try:
        return REFERENCES[name]
    except KeyError:
        raise KeyError(f"unknown reference {name!r}; known: {', '.join(sorted(REFERENCES))}") from None


def check(name: str, value: float, rtol: float | None = None) -> str:
    """Assert that ``value`` agrees with reference ``name`` and return a stable one-line string.

    Parameters
    ----------
    name : str
        Registry key.
    value : float
        Computed value.
    rtol : float, optional
        Override of the reference's tolerance (state why in the notebook).

    Returns
    -------
    str
        ``"<name> = <reference value> (<source>): ok"``; it contains the reference, not the
        computed value, so it is identical on every run and can sit in a checked cell.

    Raises
    ------
    AssertionError
        With the computed value, the reference and the relative error.
    """
    ref = get(name)
    tol = ref.rtol if rtol is None else float(rtol)
    value = float(value)
    ok = math.isfinite(value) and abs(value - ref.value) <= tol * abs(ref.value)
    if not ok:
        raise AssertionError(
            f"{name}: computed {value!r}, reference {ref.value!r} ({ref.source}), "
            f"relative error {ref.rel_error(value):.3g} > rtol {tol:.3g}"
        )
    unit = f" {ref.unit}" if ref.unit else ""
    return f"{name} = {ref.value:.10g}{unit} ({ref.source}): ok"


def compare(name: str, value: float) -> dict[str, object]:
    """Paper-vs-ours row without asserting: reference, computed value, relative error, agreement."""
    ref = get(name)
    return {
        "name": name,
        "paper": ref.value,
        "ours": float(value),
        "rel_error": ref.rel_error(value),
        "rtol": ref.rtol,
        "agrees": ref.agrees(value),
        "source": ref.source,
    }
