"""Notebook runner: selection and metadata normalisation (no kernel started)."""
import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from paperlib import reproduce


def volatile_notebook():
    nb = new_notebook(metadata={
        "kernelspec": {"name": "python3-venv", "display_name": "Python 3", "language": "python"},
        "papermill": {"start_time": "2026-01-01T00:00:00", "end_time": "x", "duration": 1.5,
                      "exception": None, "input_path": "/abs/in.ipynb", "output_path": "/abs/out",
                      "parameters": {}, "version": "2.7.0"},
    })
    code = new_code_cell("x = 1", metadata={
        "tags": ["parameters"],
        "papermill": {"start_time": "t", "end_time": "t", "duration": 0.1, "status": "completed"},
        "execution": {"iopub.execute_input": "t", "iopub.status.busy": "t",
                      "iopub.status.idle": "t", "shell.execute_reply": "t"},
    }, execution_count=1)
    text = new_markdown_cell("# t", metadata={"papermill": {"status": "completed"}})
    nb.cells = [text, code]
    return nb


def test_normalise_removes_exactly_the_volatile_keys():
    nb = volatile_notebook()
    assert reproduce.normalise(nb)
    assert nb.metadata.papermill == {"parameters": {}, "version": "2.7.0"}
    assert nb.metadata.kernelspec.name == "python3"
    assert nb.cells[0].metadata == {}
    assert nb.cells[1].metadata == {"tags": ["parameters"]}
    assert nb.cells[1].execution_count == 1
    assert not reproduce.normalise(nb)  # idempotent


def test_split_stream_outputs_are_merged():
    from nbformat.v4 import new_output

    nb = volatile_notebook()
    nb.cells[1].outputs = [new_output("stream", name="stdout", text="a"),
                           new_output("stream", name="stdout", text="\nb\n"),
                           new_output("stream", name="stderr", text="w\n")]
    assert reproduce.normalise(nb)
    assert [(o.name, o.text) for o in nb.cells[1].outputs] == [("stdout", "a\nb\n"), ("stderr", "w\n")]
    assert not reproduce.normalise(nb)


def test_outputs_of_cells_tagged_volatile_output_are_not_published():
    """Wall times change with every run: a cell tagged volatile-output loses its outputs (it
    keeps its execution count: it was run); an untagged cell keeps them."""
    from nbformat.v4 import new_output

    nb = volatile_notebook()
    timed = new_code_cell("print(t)", metadata={"tags": [reproduce.VOLATILE_OUTPUT_TAG]},
                          execution_count=7,
                          outputs=[new_output("stream", name="stdout", text="< 3 s\n")])
    nb.cells[1].outputs = [new_output("stream", name="stdout", text="kept\n")]
    nb.cells.append(timed)
    assert reproduce.normalise(nb)
    assert nb.cells[2].outputs == [] and nb.cells[2].execution_count == 7
    assert nb.cells[2].metadata == {"tags": [reproduce.VOLATILE_OUTPUT_TAG]}
    assert [o.text for o in nb.cells[1].outputs] == ["kept\n"]
    assert nb.cells[1].execution_count == 1
    assert not reproduce.normalise(nb)   # idempotent


def test_normalise_notebook_is_byte_stable(tmp_path):
    path = tmp_path / "01_x.ipynb"
    nbformat.write(volatile_notebook(), path)
    reproduce.normalise_notebook(path)
    first = path.read_bytes()
    assert not reproduce.normalise_notebook(path)
    assert path.read_bytes() == first


def test_discover_by_prefix(tmp_path):
    for name in ("01_a.ipynb", "02_b.ipynb", "10_c.ipynb", "scratch.ipynb"):
        (tmp_path / name).write_text("{}")
    names = lambda sel: [p.name for p in reproduce.discover(sel, tmp_path)]  # noqa: E731
    assert names([]) == ["01_a.ipynb", "02_b.ipynb", "10_c.ipynb"]
    assert names(["10", "02"]) == ["02_b.ipynb", "10_c.ipynb"]
    assert names(["01_a"]) == ["01_a.ipynb"]
    with pytest.raises(ValueError, match="no notebook matches"):
        reproduce.discover(["7"], tmp_path)


# -- staging and publishing (paperlib.reproduce.reproduce) ----------------------------------
import json  # noqa: E402
import os  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

from pathlib import Path  # noqa: E402

from paperlib import paths  # noqa: E402

WRITER = """from paperlib import results
from paperlib.figures import rounded, write_data
write_data("{stem}", rounded({{"x": [1.0 / 3.0, 2.0]}}))
results.record("mixed.gamma1", 0.15196512, bound=0.15196512, achieved=0.12856, notebook="{stem}")
"""


def tiny_repo(tmp_path, second_cell="x = 1"):
    """A layout with two notebooks (the first writes a figure file and a record) and a README."""
    nbdir, figdir = tmp_path / "notebooks", tmp_path / "figures"
    nbdir.mkdir()
    figdir.mkdir()
    for stem, code in (("01_a", WRITER.format(stem="01_a")), ("02_b", second_cell)):
        nb = new_notebook(metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                   "language": "python"}})
        nb.cells = [new_code_cell(code)]
        nbformat.write(nb, nbdir / f"{stem}.ipynb")
    (figdir / "01_a.csv").write_text("x\n0.5\n")
    (figdir / "old_removed.csv").write_text("y\n1.0\n")
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- paper-vs-ours:start -->\nold\n<!-- paper-vs-ours:end -->\n")
    layout = reproduce.Layout(notebooks=nbdir, figures=figdir, readme=readme,
                              build=tmp_path / "build")
    return layout


def snapshot(layout):
    files = [*layout.notebooks.iterdir(), *layout.figures.iterdir(), layout.readme]
    return {str(p): p.read_bytes() for p in sorted(files)}


@pytest.fixture
def restore_output_env(monkeypatch):
    # reproduce sets both in os.environ: record them (setenv), so that they are undone afterwards
    for name in (paths.OUTPUT_ENV, paths.STORE_ENV):
        monkeypatch.setenv(name, "unset")
        monkeypatch.delenv(name)


def test_successful_run_publishes_figures_record_notebooks_and_readme(tmp_path, restore_output_env):
    layout = tiny_repo(tmp_path)
    assert reproduce.reproduce(reproduce.discover((), layout.notebooks), layout) == 0
    assert (layout.figures / "01_a.csv").read_text() == "x\n0.333333\n2.0\n"
    assert not (layout.figures / "old_removed.csv").exists()     # a full run replaces figures/
    assert not [p.name for p in layout.figures.iterdir() if p.name.startswith(".")]  # no lock
    record = json.loads((layout.figures / "results.json").read_text())
    assert record["quantities"]["mixed.gamma1"]["ours"] == 0.152  # 3 digits (results.SPREAD)
    assert "| mixed.gamma1 | 0.241 | 0.152 |" in layout.readme.read_text()
    assert nbformat.read(layout.notebooks / "01_a.ipynb", as_version=4).cells[0].execution_count == 1
    assert not layout.stage.exists()


def test_failed_run_leaves_every_committed_file_untouched(tmp_path, restore_output_env):
    layout = tiny_repo(tmp_path, second_cell="raise RuntimeError('boom')")
    before = snapshot(layout)
    assert reproduce.reproduce(reproduce.discover((), layout.notebooks), layout) == 1
    assert snapshot(layout) == before
    assert (layout.failed / "02_b.ipynb").exists()


def test_interrupted_run_leaves_every_committed_file_untouched(tmp_path):
    """SIGINT while the second notebook runs (the first has already written its outputs)."""
    layout = tiny_repo(tmp_path, second_cell="import time\ntime.sleep(60)")
    before = snapshot(layout)
    # a shell that starts a job in the background ignores SIGINT for it (CI may run that way):
    # restore Python's default handler so the run sees the interrupt as a user would send it
    script = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler)\n"
              "from pathlib import Path; from paperlib import reproduce as r\n"
              f"L = r.Layout(notebooks=Path({str(layout.notebooks)!r}), figures=Path({str(layout.figures)!r}),"
              f" readme=Path({str(layout.readme)!r}), build=Path({str(layout.build)!r}))\n"
              "sys.exit(r.reproduce(r.discover((), L.notebooks), L))\n")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    staged = layout.stage / "figures" / "01_a.csv"
    deadline = time.monotonic() + 120
    while not staged.exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert staged.exists(), "the first notebook did not run"
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)
    assert proc.returncode != 0
    assert snapshot(layout) == before


def test_every_run_starts_with_an_empty_design_store(tmp_path, restore_output_env):
    check = ("import os, pathlib\n"
             "store = pathlib.Path(os.environ['PAPERLIB_DESIGN_STORE'])\n"
             "assert store.name == 'designs' and store.parent.name == 'reproduce'\n"
             "assert not (store / 'earlier.pickle').exists()")
    layout = tiny_repo(tmp_path, second_cell=check)
    for full, selection in ((True, ()), (False, ["02"])):
        (layout.stage / "designs").mkdir(parents=True, exist_ok=True)
        (layout.stage / "designs" / "earlier.pickle").write_bytes(b"from an earlier run")
        assert reproduce.reproduce(reproduce.discover(selection, layout.notebooks), layout,
                                   full=full) == 0


def test_subset_run_keeps_the_other_figures(tmp_path, restore_output_env):
    layout = tiny_repo(tmp_path)
    assert reproduce.reproduce(reproduce.discover(["02"], layout.notebooks), layout, full=False) == 0
    assert (layout.figures / "old_removed.csv").exists() and (layout.figures / "01_a.csv").exists()


def test_a_run_that_reproduces_the_record_keeps_its_bytes(tmp_path, restore_output_env):
    """A committed figure within the stale check's tolerance of the run (another machine's
    last digit) is kept byte for byte, with its notebook; --rewrite-all writes the run's."""
    layout = tiny_repo(tmp_path)
    notebooks = reproduce.discover((), layout.notebooks)
    assert reproduce.reproduce(notebooks, layout) == 0
    figure = layout.figures / "01_a.csv"
    figure.write_text("x\n0.333333\n2.000001\n")          # 5e-7 of the column: within 1e-6
    before = snapshot(layout)
    assert reproduce.reproduce(notebooks, layout) == 0
    assert snapshot(layout) == before
    figure.write_text("x\n0.333333\n2.0001\n")            # 5e-5: beyond, rewritten
    assert reproduce.reproduce(notebooks, layout) == 0
    assert figure.read_text() == "x\n0.333333\n2.0\n"
    figure.write_text("x\n0.333333\n2.000001\n")
    assert reproduce.reproduce(notebooks, layout, keep_reproduced=False) == 0
    assert figure.read_text() == "x\n0.333333\n2.0\n"


def git_status():
    out = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"],
                         cwd=paths.REPO_ROOT, capture_output=True, text=True, check=True).stdout
    return sorted(line for line in out.splitlines() if not line[3:].startswith("build/"))


def test_parameter_run_outside_reproduce_leaves_the_repository_unchanged(tmp_path):
    """papermill with another parameter (a truth model with 8 modes) writes to build/scratch only."""
    import papermill

    before = git_status()
    env = {k: v for k, v in os.environ.items() if k != paths.OUTPUT_ENV}
    env.pop("MPLBACKEND", None)
    out = tmp_path / "06.ipynb"
    code = ("import papermill, sys; papermill.execute_notebook(sys.argv[1], sys.argv[2], "
            "parameters={'n_modes_truth': 8}, cwd=sys.argv[3], kernel_name='python3', "
            "progress_bar=False)")
    subprocess.run([sys.executable, "-c", code, str(paths.NOTEBOOKS_DIR / "06_time_simulation.ipynb"),
                    str(out), str(paths.NOTEBOOKS_DIR)], env=env, check=True, timeout=600)
    assert papermill.__version__
    assert (paths.SCRATCH_DIR / "06_fig5_control_force.csv").exists()
    assert git_status() == before


def test_misspelt_parameter_fails_before_any_output(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != paths.OUTPUT_ENV}
    env.pop("MPLBACKEND", None)
    env[paths.OUTPUT_ENV] = str(tmp_path / "out")
    code = ("import papermill, sys; papermill.execute_notebook(sys.argv[1], sys.argv[2], "
            "parameters={'lyapunov_scal': 2.0}, cwd=sys.argv[3], kernel_name='python3', "
            "progress_bar=False)")
    proc = subprocess.run([sys.executable, "-c", code,
                           str(paths.NOTEBOOKS_DIR / "06_time_simulation.ipynb"),
                           str(tmp_path / "06.ipynb"), str(paths.NOTEBOOKS_DIR)],
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode != 0
    assert "unknown parameter(s) ['lyapunov_scal']" in proc.stdout + proc.stderr
    assert not (tmp_path / "out").exists()


def test_lane_order_and_dependencies():
    nbs = [Path(f"{k}_x.ipynb") for k in ("01", "02", "03", "04", "05", "06", "07")]
    order = reproduce._order(nbs)
    assert [p.name[:2] for p in order] == ["05", "04", "03", "01", "02", "06", "07"]
    pending = [p for p in order if p.name[:2] in ("06", "07")]
    assert not reproduce._ready(nbs[6], pending, running=[nbs[4]])   # 05 still running
    assert reproduce._ready(nbs[6], pending, running=[nbs[5]])        # only 06 left
    assert reproduce._ready(nbs[0], [], running=[])


def test_lanes_out_of_range_fail_before_anything_runs(tmp_path, restore_output_env):
    layout = tiny_repo(tmp_path)
    with pytest.raises(ValueError, match=r"lanes = 0 is out of range"):
        reproduce.reproduce(reproduce.discover((), layout.notebooks), layout, lanes=0)
    assert not layout.stage.exists()
