"""The README's "Paper vs. ours" table is exactly results.markdown_table() of figures/results.json."""
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from paperlib import results

README = Path(__file__).resolve().parent.parent / "README.md"
START = results.README_START
END = results.README_END


def test_readme_table_matches_results():
    text = README.read_text()
    assert START in text and END in text, "README lacks the paper-vs-ours markers"
    table = text.split(START, 1)[1].split(END, 1)[0].strip("\n") + "\n"
    assert table == results.markdown_table(), (
        "README table is stale: paste paperlib.results.markdown_table() between the markers")


def test_markdown_table_shape():
    data = {"reading": {}, "quantities": {
        "mixed.gamma1": {"paper": 0.241, "ours": 0.482, "bound": 0.482, "achieved": 0.3,
                         "notebook": "04"}}}
    lines = results.markdown_table(data).splitlines()
    assert lines[0] == "| quantity | paper | ours | bound | achieved | relative deviation |"
    assert len(lines) == 2 + len(results.TABLE_QUANTITIES)
    # our numbers at the digits their spread supports (3 for mixed.gamma1), the deviation
    # (ours - paper) / paper from the unrounded value
    assert results.digits("mixed.gamma1") == 3
    assert "| mixed.gamma1 | 0.241 | 0.482 | 0.482 | 0.3 | +1.00 |" in lines
    assert "| hinf_alone.gamma1 | 0.219 | not computed | - | - | - |" in lines


@pytest.mark.parametrize("band, cell", [((0.7, 0.9), "+0.00 (flat band 0.7-0.9)"),
                                        ((0.8, 0.9), "+0.14 (flat band 0.8-0.9)"),
                                        (None, "+0.14")])
def test_alpha_row_counts_the_flat_band(band, cell):
    """The alpha row's deviation is the paper's 0.7 against notebook 05's flat band (0 inside
    it), as the calibrated column and the claims table count it; without a band the stored
    (ours - paper) / paper."""
    findings = {} if band is None else {
        f"alpha_search.flat_band_{e}": {"value": v} for e, v in zip(("low", "high"), band)}
    data = {"quantities": {"scaled.alpha": {"paper": 0.7, "ours": 0.8, "deviation": 0.14}},
            "findings": findings}
    row = next(r for r in results.markdown_table(data).splitlines()
               if r.startswith("| scaled.alpha |"))
    assert row == f"| scaled.alpha | 0.7 | 0.8 | - | - | {cell} |"


def test_update_readme_replaces_only_the_table(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{START}\nold\n{END}\noutro\n")
    data = {"reading": {}, "quantities": {}}
    assert results.update_readme(readme, data)
    text = readme.read_text()
    assert text.startswith("intro\n") and text.endswith("outro\n") and "old" not in text
    assert results.markdown_table(data) in text
    assert not results.update_readme(readme, data)       # idempotent


@given(st.sampled_from(sorted(set(results.TABLE_QUANTITIES) - set(results.GRID_QUANTITIES))),
       st.floats(-0.95, 3.0).filter(lambda d: abs(d) > 1e-9))
def test_stored_deviation_resolution_covers_ten_times_its_spread(name, d):
    """A stored deviation's last decimal is at least SPREAD_MARGIN times the absolute spread
    (1 + d) SPREAD[name] of the deviation, and the stored value is within half of it."""
    stored = results.rounded_deviation(name, d)
    text = repr(stored)
    decimals = len(text.split(".")[1]) if "." in text and "e" not in text else 0
    spread = results.SPREAD.get(name, results.DEFAULT_SPREAD)
    assert 10.0 ** -decimals >= results.SPREAD_MARGIN * abs(1 + d) * spread * (1 - 1e-12)
    assert abs(stored - d) <= 0.5 * 10.0 ** -decimals * (1 + 1e-9)


@given(st.sampled_from(sorted(set(results.TABLE_QUANTITIES) - set(results.GRID_QUANTITIES))),
       st.floats(-0.95, 3.0).filter(lambda d: abs(d) > 1e-9))
def test_fit_deviation_resolution_covers_the_fit_spread(name, d):
    """The calibration's values (``fit=True``) are resolved to their own spread: for the H-inf
    level, the solver's stopping point (FIT_SPREAD), not the conditioned design's."""
    stored = results.rounded_deviation(name, d, fit=True)
    text = repr(stored)
    decimals = len(text.split(".")[1]) if "." in text and "e" not in text else 0
    spread = max(results.SPREAD.get(name, results.DEFAULT_SPREAD),
                 results.FIT_SPREAD.get(name, 0.0))
    assert 10.0 ** -decimals >= results.SPREAD_MARGIN * abs(1 + d) * spread * (1 - 1e-12)


def test_calibrated_block_stores_the_fit_digits(tmp_path):
    """record_calibrated stores the H-inf level with the fit's digits (2), the README's
    default-reading table with the conditioned design's (3)."""
    names = results.TABLE_QUANTITIES
    bound = {n: 0.2345678 for n in names}
    path = tmp_path / "results.json"
    results.record_calibrated("D_k free", {}, bound, dict(bound), {n: 0.01 for n in names},
                              {"gamma1": 1.3, "gamma2": 1.3}, [], path=path)
    row = results.load(path)["calibrated"]["quantities"]["hinf_alone.gamma1"]
    assert row["digits"] == results.digits("hinf_alone.gamma1", fit=True) == 2
    assert row["bound"] == 0.23
    assert results.digits("hinf_alone.gamma1") == 3


def test_decade_is_the_floor_of_log10():
    assert results.decade(0.0030) == results.decade(0.0044) == "1e-3 .. 1e-2"
    assert results.decade(1e3) == "1e3 .. 1e4" and results.decade(999.0) == "1e2 .. 1e3"
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="x = "):
            results.decade(bad)
