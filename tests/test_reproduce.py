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
