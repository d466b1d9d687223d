"""Tests of paperlib.readings (score, grids, search order); no SDP is solved here."""
import math

import pytest

from paperlib import readings as R
from paperlib import reference
from paperlib.plant import Reading


def test_score_closed_form():
    p1 = reference.get("hinf_alone.gamma1").value   # 0.219
    p2 = reference.get("h2_alone.gamma2").value     # 0.286
    worst, devs = R.score({"hinf_alone.gamma1": p1 * 1.5, "h2_alone.gamma2": p2 * 0.9})
    assert devs["hinf_alone.gamma1"] == pytest.approx(0.5)
    assert devs["h2_alone.gamma2"] == pytest.approx(0.1)
    assert worst == pytest.approx(0.5)


def test_score_exact_and_missing():
    p = reference.get("mixed.index").value
    worst, devs = R.score({"mixed.index": p, "mixed.gamma1": None})
    assert worst == 0.0 and devs == {"mixed.index": 0.0, "mixed.gamma1": None}
    assert R.score({}) == (None, {})
    assert R.score({"mixed.gamma1": None})[0] is None
    with pytest.raises(KeyError):
        R.score({"no.such": 1.0})


def test_reading_grid_product_order():
    grid = R.reading_grid({"m": [0.0, 0.5], "inputs": [("w_in", "n"), ("w_in",)]})
    assert [(r.m, r.inputs) for r in grid] == [
        (0.0, ("w_in", "n")), (0.0, ("w_in",)), (0.5, ("w_in", "n")), (0.5, ("w_in",))]
    assert all(r.z_s_error == "measured" and r.char_eq == "corrected" for r in grid)


def test_default_and_wide_grid_sizes():
    assert len(R.reading_grid(R.DEFAULT_GRID)) == 8
    assert len(R.reading_grid(R.WIDE_GRID)) == 36
    assert Reading() in R.reading_grid(R.DEFAULT_GRID)


def test_reading_grid_rejects_bad_fields_and_values():
    with pytest.raises(ValueError, match="unknown Reading fields"):
        R.reading_grid({"mass": [0.1]})
    with pytest.raises(ValueError):
        R.reading_grid({"m": [2.0]})
    with pytest.raises(ValueError, match="at least one value"):
        R.reading_grid({"m": []})


def test_one_at_a_time_and_label():
    rows = R.one_at_a_time({"m": [0.0], "char_eq": ["printed"]})
    assert [(f, v) for f, v, _ in rows] == [("m", 0.0), ("char_eq", "printed")]
    assert rows[1][2] == Reading(char_eq="printed")
    assert R.label(Reading()) == "default"
    assert R.label(rows[0][2]) == "m=0.0"
    assert R.label(Reading(inputs=("w_in",))) == "inputs=w_in"


def _fake(reading, options=None, which=()):
    return {"m": reading.m, "which": tuple(which), "options": options}


@pytest.mark.parametrize("processes", [1, 2])
def test_search_keeps_order(monkeypatch, processes):
    monkeypatch.setattr(R, "evaluate_reading", _fake)
    readings = [Reading(m=m) for m in (0.5, 0.0, 0.25, 0.1, 0.4)]
    rows = R.search(readings, processes=processes, options={"x": 1}, which=("mixed",))
    assert [r["m"] for r in rows] == [0.5, 0.0, 0.25, 0.1, 0.4]
    assert all(r["which"] == ("mixed",) and r["options"] == {"x": 1} for r in rows)


def test_search_rejects_bad_processes():
    with pytest.raises(ValueError):
        R.search([Reading()], processes=0)


def test_evaluate_reading_rejects_unknown_design():
    with pytest.raises(ValueError, match="unknown designs"):
        R.evaluate_reading(Reading(), which=("scaled",))


def test_evaluate_reading_records_errors(monkeypatch):
    from paperlib import synthesis as syn

    def boom(*a, **k):
        raise syn.InfeasibleError("no feasible point", status="infeasible")

    monkeypatch.setattr(syn, "hinfsyn_lmi", boom)
    row = R.evaluate_reading(Reading(m=0.0), which=("hinf_alone",))
    assert row["errors"]["hinf_alone"].startswith("InfeasibleError: no feasible point")
    assert row["bound"] == {"hinf_alone.gamma1": None}
    assert row["worst"] is None and not row["complete"]
    assert not any(isinstance(v, float) and math.isnan(v) for v in row["ours"].values())


def test_evaluate_reading_applies_feedthrough_and_channels(monkeypatch):
    """controller_feedthrough and channel_inputs reach the designs: D_k = 0 only where the
    reading says so, and with separate inputs the single designs see their channel's w only
    and the mixed one gets the channel columns."""
    from paperlib import synthesis as syn

    seen = {}

    def fake(kind):
        def design(P, *a, **k):
            seen[kind] = (list(P.input_labels), k)
            raise syn.InfeasibleError("recorded", status="infeasible")
        return design

    for kind in ("hinfsyn_lmi", "h2syn_lmi", "h2hinfsyn_lmi"):
        monkeypatch.setattr(syn, kind, fake(kind))
    R.evaluate_reading(Reading(controller_feedthrough="zero_with_h2", channel_inputs="separate"))
    assert seen["hinfsyn_lmi"][0] == ["w_in", "u"] and not seen["hinfsyn_lmi"][1]["strictly_proper"]
    assert seen["h2syn_lmi"][0] == ["n", "u"] and seen["h2syn_lmi"][1]["strictly_proper"]
    mixed = seen["h2hinfsyn_lmi"][1]
    assert mixed["strictly_proper"] and mixed["w_inf"] == (0,) and mixed["w2"] == (1,)
    R.evaluate_reading(Reading(controller_feedthrough="zero"), which=("hinf_alone",))
    assert seen["hinfsyn_lmi"][1]["strictly_proper"]
