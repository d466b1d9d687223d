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


# -- what make reproduce keeps (paperlib.stale.reproduces, notebook_reproduces) -------------
def test_a_file_within_its_tolerance_reproduces_and_one_beyond_does_not(dirs):
    committed, run = dirs
    write(run, "04_design.csv", f"g\n{0.15 * (1 + 0.5 * stale.DESIGN_RTOL):.6g}\n")
    assert stale.reproduces(committed / "04_design.csv", run / "04_design.csv")
    write(run, "04_design.csv", f"g\n{0.15 * (1 + 2 * stale.DESIGN_RTOL):.6g}\n")
    assert not stale.reproduces(committed / "04_design.csv", run / "04_design.csv")
    assert stale.reproduces(committed / "results.json", run / "results.json")
    write(run, "results.json", record(0.15 * (1 + 1e-2)))
    assert not stale.reproduces(committed / "results.json", run / "results.json")


def test_json_with_another_key_or_string_does_not_reproduce(tmp_path):
    for name, a, b in (("k", {"x": [1.0], "note": "stable"}, {"x": [1.0], "note": "unstable"}),
                       ("l", {"x": [1.0]}, {"x": [1.0], "y": 2.0}),
                       ("m", {"x": [1.0, 2.0]}, {"x": [1.0, 2.0]})):
        write(tmp_path / "a", f"05_{name}.json", json.dumps(a))
        write(tmp_path / "b", f"05_{name}.json", json.dumps(b))
    same = [stale.reproduces(tmp_path / "a" / f"05_{n}.json", tmp_path / "b" / f"05_{n}.json")
            for n in "klm"]
    assert same == [False, False, True]


def test_printed_numbers_within_tolerance_plus_their_last_digit():
    assert stale.text_reproduces("index 0.0269", "index 0.0270", 1e-9)      # one printed unit
    assert not stale.text_reproduces("index 0.0269", "index 0.0271", 1e-9)
    assert stale.text_reproduces("gamma 1.5e-3 s", "gamma 1.51e-3 s", 1e-2)
    assert not stale.text_reproduces("4 states", "5 states", 1e-2)
    assert not stale.text_reproduces("ok", "ok, 1 more", 1.0)
    assert stale.text_reproduces("0 of 3", "0  of  3", float("inf"))      # no inf x 0
    assert not stale.text_reproduces("0 of 3", "0 of 4", 0.2)


def _notebook(path, source, text):
    from nbformat.v4 import new_code_cell, new_notebook, new_output
    import nbformat
    nb = new_notebook()
    nb.cells = [new_code_cell(source, execution_count=1,
                              outputs=[new_output("stream", name="stdout", text=text)])]
    nbformat.write(nb, path)
    return path


@pytest.mark.parametrize("source, run_text, expected", [
    ("print(g)", "gamma 0.11602\n", True),                       # unchecked: within 2 %
    ("print(g)", "gamma 0.2\n", False),                          # unchecked: beyond
    ("# NBVAL_CHECK_OUTPUT\nprint(g)", "gamma 0.11602\n", False),  # checked: exact text only
    ("# NBVAL_CHECK_OUTPUT\nprint(g)", "gamma 0.11601\n", True),
])
def test_notebook_reproduces_compares_checked_cells_exactly(tmp_path, source, run_text, expected):
    a = _notebook(tmp_path / "03_a.ipynb", source, "gamma 0.11601\n")
    (tmp_path / "run").mkdir()
    b = _notebook(tmp_path / "run" / "03_a.ipynb", source, run_text)
    assert stale.notebook_reproduces(a, b) is expected


def test_a_notebook_with_changed_source_does_not_reproduce(tmp_path):
    a = _notebook(tmp_path / "03_a.ipynb", "print(g)", "gamma 0.11601\n")
    (tmp_path / "run").mkdir()
    b = _notebook(tmp_path / "run" / "03_a.ipynb", "print(g, 1)", "gamma 0.11601\n")
    assert not stale.notebook_reproduces(a, b)
