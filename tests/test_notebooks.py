"""Hygiene of the committed notebooks (parametrized over notebooks/*.ipynb).

nbval compares only cells with a stored execution count, so a notebook committed without
outputs would pass with nothing checked: these tests close that hole and keep the notebooks
free of volatile metadata, helper definitions and ad-hoc figure saving.
"""
import json
import re
from pathlib import Path

import pytest

from paperlib.reproduce import CELL_VOLATILE, NOTEBOOK_PAPERMILL_VOLATILE, VOLATILE_OUTPUT_TAG

REPO = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
CHECK_MARK = "# NBVAL_CHECK_OUTPUT"

pytestmark = pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])


def load(path):
    return json.loads(path.read_text(encoding="utf-8"))


def source(cell):
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def code_cells(nb):
    return [c for c in nb["cells"] if c["cell_type"] == "code"]


def output_text(out):
    if out.get("output_type") == "stream":
        text = out.get("text", "")
    elif out.get("output_type") == "error":
        text = "\n".join(out.get("traceback", []))
    else:
        text = out.get("data", {}).get("text/plain", "")
    return "".join(text) if isinstance(text, list) else text


def test_name_is_numbered(path):
    assert re.fullmatch(r"[0-9]{2}_[a-z0-9_]+\.ipynb", path.name), "name notebooks NN_topic.ipynb"


def test_exactly_one_parameters_cell(path):
    tagged = [c for c in load(path)["cells"] if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert len(tagged) == 1, f"{len(tagged)} cells tagged 'parameters'"
    assert tagged[0]["cell_type"] == "code"


def test_parameters_cell_has_literal_assignments_only(path):
    import ast

    cell = next(c for c in load(path)["cells"] if "parameters" in c.get("metadata", {}).get("tags", []))
    for node in ast.parse(source(cell)).body:
        assert isinstance(node, ast.Assign), f"not an assignment: {ast.unparse(node)}"
        ast.literal_eval(node.value)  # raises if not a literal


def test_kernelspec_is_python3(path):
    assert load(path)["metadata"]["kernelspec"]["name"] == "python3"


def volatile(cell) -> bool:
    """Outputs removed on publishing (wall times): see paperlib.reproduce.VOLATILE_OUTPUT_TAG."""
    return VOLATILE_OUTPUT_TAG in cell.get("metadata", {}).get("tags", [])


def test_every_code_cell_was_executed(path):
    missing = [i for i, c in enumerate(load(path)["cells"])
               if c["cell_type"] == "code" and source(c).strip() and c.get("execution_count") is None]
    assert not missing, f"code cells without execution count (run `make reproduce`): {missing}"


def test_volatile_cells_are_unchecked_and_published_empty(path):
    for cell in (c for c in code_cells(load(path)) if volatile(c)):
        head = source(cell).splitlines()[0]
        assert not source(cell).lstrip().startswith(CHECK_MARK), f"checked and volatile: {head}"
        assert not cell.get("outputs"), head


def test_checked_cells_have_output_and_no_stderr(path):
    checked = [c for c in code_cells(load(path)) if source(c).lstrip().startswith(CHECK_MARK)]
    for cell in checked:
        head = source(cell).splitlines()[0]
        assert cell.get("execution_count") is not None, head
        outputs = cell.get("outputs", [])
        assert outputs and any(output_text(o).strip() for o in outputs), f"no output: {head}"
        assert not [o for o in outputs if o.get("name") == "stderr"], f"stderr in checked cell: {head}"


def test_no_errors_stored(path):
    errors = [o for c in code_cells(load(path)) for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors, "a stored output is an error"


def test_no_function_or_class_definitions(path):
    pattern = re.compile(r"^\s*(def |class |async def )|^\s*\w+\s*=\s*lambda\b|^lambda\b", re.M)
    bad = [source(c).splitlines()[0] for c in code_cells(load(path)) if pattern.search(source(c))]
    assert not bad, f"define helpers in paperlib (with tests), not in notebooks: {bad}"


def test_figures_saved_only_through_paperlib(path):
    bad = [source(c).splitlines()[0] for c in code_cells(load(path)) if "savefig(" in source(c)]
    assert not bad, f"use paperlib.figures.save_figure instead of savefig: {bad}"


def test_no_volatile_metadata(path):
    nb = load(path)
    pm = nb["metadata"].get("papermill", {})
    assert not set(pm) & set(NOTEBOOK_PAPERMILL_VOLATILE), "run paperlib.reproduce (normalise)"
    for i, cell in enumerate(nb["cells"]):
        left = set(cell.get("metadata", {})) & set(CELL_VOLATILE)
        assert not left, f"cell {i} has volatile metadata {sorted(left)}"
    text = path.read_text(encoding="utf-8")
    assert not re.search(r'"(start_time|end_time|duration|iopub\.[a-z_.]+|shell\.execute_reply)"', text)


def test_outputs_are_machine_independent(path):
    texts = [output_text(o) for c in code_cells(load(path)) for o in c.get("outputs", [])]
    for text in texts:
        assert str(REPO) not in text, "an output contains this machine's repository path"
        assert not re.search(r" at 0x[0-9a-f]{6,}", text), f"memory address in output: {text[:80]!r}"
