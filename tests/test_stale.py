"""Stale-record check (paperlib.stale): committed figure data and record against a fresh run."""
import json

import pytest

from paperlib import stale


def write(folder, name, text):
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(text)


def record(value):
    return json.dumps({"quantities": {"mixed.gamma1": {"ours": value, "bound": value,
                                                       "achieved": 0.13}}})


@pytest.fixture
def dirs(tmp_path):
    committed, run = tmp_path / "figures", tmp_path / "run"
    for d in (committed, run):
        write(d, "01_model.csv", "x,y\n1.0,51.7817\n")
        write(d, "04_design.csv", "g\n0.15\n")
        write(d, "results.json", record(0.15))
    return committed, run


def test_identical_run_is_not_stale(dirs):
    assert stale.check(dirs[1], dirs[0]) == []


def test_one_unit_of_the_last_stored_digit_is_round_off(dirs):
    write(dirs[1], "01_model.csv", "x,y\n1.0,51.7816\n")
    assert stale.check(dirs[1], dirs[0]) == []


def test_a_changed_model_value_is_stale_with_its_fix(dirs):
    write(dirs[1], "01_model.csv", "x,y\n1.0,51.79\n")
    problems = stale.check(dirs[1], dirs[0])
    assert len(problems) == 1
    assert problems[0].startswith("figures/01_model.csv is stale: column 'y'")
    assert problems[0].endswith("regenerate with `make reproduce NB=01`")


def test_design_figures_allow_the_engine_spread_but_not_more(dirs):
    write(dirs[1], "04_design.csv", f"g\n{0.15 * (1 + 0.5 * stale.DESIGN_RTOL):.6g}\n")
    assert stale.check(dirs[1], dirs[0]) == []
    write(dirs[1], "04_design.csv", f"g\n{0.15 * (1 + 2 * stale.DESIGN_RTOL):.6g}\n")
    assert any("04_design.csv is stale" in p for p in stale.check(dirs[1], dirs[0]))
    write(dirs[1], "04_design.csv", "g\n0.2\n")            # 33 %
    assert any("04_design.csv is stale" in p for p in stale.check(dirs[1], dirs[0]))


def test_record_compared_at_ten_times_the_spread(dirs):
    from paperlib import results
    allowed = results.SPREAD_MARGIN * results.SPREAD["mixed.gamma1"]
    write(dirs[0], "results.json", record(0.152))
    write(dirs[1], "results.json", record(0.152 * (1 + 0.9 * allowed)))
    assert stale.check(dirs[1], dirs[0]) == []
    write(dirs[1], "results.json", record(0.152 * (1 + 1.5 * allowed)))
    assert any("mixed.gamma1.ours" in p for p in stale.check(dirs[1], dirs[0]))


def test_missing_and_extra_files(dirs):
    (dirs[1] / "04_design.csv").unlink()
    write(dirs[1], "05_new.csv", "a\n1.0\n")
    problems = stale.check(dirs[1], dirs[0])
    assert "figures/04_design.csv: committed, not made by this run; regenerate with `make reproduce NB=04`" in problems
    assert "figures/05_new.csv: this run, not committed; regenerate with `make reproduce NB=05`" in problems


def test_no_run_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="no run output"):
        stale.check(tmp_path / "none", tmp_path)
    assert stale.main([str(tmp_path / "none")]) == 2


def test_findings_compared_at_ten_times_their_spread(dirs, tmp_path):
    from paperlib import results
    for folder, value in ((dirs[0], 2.50), (dirs[1], 2.51)):
        results.record_finding("engineering.margin", value, spread=1e-3, notebook="09",
                               path=folder / "results.json")
    assert stale.check(dirs[1], dirs[0]) == []              # 0.4 % < 10 x 1e-3 (+1 digit)
    results.record_finding("engineering.margin", 2.8, spread=1e-3, path=dirs[1] / "results.json")
    assert any("engineering.margin: committed 2.5" in p for p in stale.check(dirs[1], dirs[0]))
    data = json.loads((dirs[1] / "results.json").read_text())
    data["findings"].pop("engineering.margin")
    (dirs[1] / "results.json").write_text(json.dumps(data))
    assert any("engineering.margin only in the committed record" in p
               for p in stale.check(dirs[1], dirs[0]))


def test_record_finding_rounds_to_its_spread_and_rejects_bad_input(tmp_path):
    from paperlib import results
    path = tmp_path / "results.json"
    results.record_finding("true_tradeoff.gap", 0.0012345678, spread=1e-4, path=path)
    row = json.loads(path.read_text())["findings"]["true_tradeoff.gap"]
    assert row == {"value": 0.00123, "spread": 1e-4, "digits": 3, "notebook": ""}
    with pytest.raises(ValueError, match="spread"):
        results.record_finding("x.y", 1.0, spread=-1.0, path=path)
    with pytest.raises(ValueError, match="non-finite"):
        results.record_finding("x.y", float("nan"), spread=0.0, path=path)
    assert "x.y" not in json.loads(path.read_text())["findings"]
