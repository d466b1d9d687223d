"""Reference registry: values, print-precision tolerances, check/compare."""
import pytest

from paperlib import reference as ref


def test_section6_values():
    expected = {
        "h2_alone.gamma2": 0.286, "hinf_alone.gamma1": 0.219, "mixed.alpha1": 0.6,
        "mixed.gamma1": 0.241, "mixed.gamma2": 0.327, "mixed.index": 7.76e-2,
        "scaled.alpha": 0.7, "scaled.gamma1": 0.247, "scaled.gamma2": 0.305,
        "scaled.index": 7.37e-2,
    }
    for name, value in expected.items():
        assert ref.get(name).value == value
        assert "section 6" in ref.get(name).source


def test_print_precision_rtol():
    assert ref.get("h2_alone.gamma2").rtol == pytest.approx(0.0005 / 0.286)
    assert ref.get("mixed.index").rtol == pytest.approx(0.00005 / 0.0776)
    assert ref.get("table1.b").value == 0.0398  # exact decimal scaling of 39.8 mm


def test_index_is_consistent_with_gammas_to_print_precision():
    # alpha_1 gamma_1^2 + alpha_2 gamma_2^2 with the printed gammas (P2 = P_inf)
    g1, g2 = ref.get("mixed.gamma1").value, ref.get("mixed.gamma2").value
    assert 0.6 * g1**2 + 0.4 * g2**2 == pytest.approx(ref.get("mixed.index").value, rel=5e-3)


def test_check_returns_stable_string_and_raises():
    assert ref.check("mixed.gamma1", 0.2412) == ref.check("mixed.gamma1", 0.2409)
    assert ref.check("mixed.gamma1", 0.2412).endswith(": ok")
    with pytest.raises(AssertionError, match="relative error"):
        ref.check("mixed.gamma1", 0.25)
    assert ref.check("mixed.gamma1", 0.25, rtol=0.05).endswith(": ok")


def test_compare_does_not_assert():
    row = ref.compare("scaled.gamma2", 0.4)
    assert row["agrees"] is False and row["rel_error"] == pytest.approx(0.4 / 0.305 - 1)


def test_cantilever_roots_satisfy_characteristic_equation():
    import math

    for k in (1, 2, 3):
        b = ref.get(f"cantilever.beta{k}").value
        assert abs(1 + math.cos(b) * math.cosh(b)) / math.cosh(b) < 1e-8


def test_unknown_name_lists_known():
    with pytest.raises(KeyError, match="known"):
        ref.get("nope")


def test_registry_is_read_only():
    with pytest.raises(TypeError):
        ref.REFERENCES["x"] = None
