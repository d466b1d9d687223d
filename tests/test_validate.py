"""Argument and notebook-parameter validation (paperlib.validate)."""
import json

import pytest

from paperlib import paths, validate


def parameters_cell(name):
    """The literal assignments of a committed notebook's parameters cell, as a namespace."""
    import ast

    nb = json.loads((paths.NOTEBOOKS_DIR / f"{name}.ipynb").read_text())
    cell = next(c for c in nb["cells"] if "parameters" in c["metadata"].get("tags", []))
    tree = ast.parse("".join(cell["source"]))
    return {n.targets[0].id: ast.literal_eval(n.value) for n in tree.body}


NOTEBOOKS = sorted(p.stem for p in paths.NOTEBOOKS_DIR.glob("[0-9][0-9]_*.ipynb"))


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_every_notebook_has_a_specification_that_accepts_its_defaults(name):
    defaults = parameters_cell(name)
    assert set(defaults) == set(validate.NOTEBOOK_PARAMETERS[name])
    validate.check_parameters(name, defaults)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_every_notebook_checks_its_parameters_right_after_the_parameters_cell(name):
    nb = json.loads((paths.NOTEBOOKS_DIR / f"{name}.ipynb").read_text())
    i = next(i for i, c in enumerate(nb["cells"]) if "parameters" in c["metadata"].get("tags", []))
    assert f"check_parameters({name!r}, globals())" in "".join(nb["cells"][i + 1]["source"])


def test_misspelt_parameter_is_named():
    ns = {**parameters_cell("06_time_simulation"), "lyapunov_scal": 2}
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['lyapunov_scal'\]"):
        validate.check_parameters("06_time_simulation", ns)


def test_kernel_names_modules_and_functions_are_not_parameters():
    import numpy as np

    ns = {**parameters_cell("07_reproduction"), "In": [], "Out": {}, "np": np,
          "check_parameters": validate.check_parameters, "_private": 1}
    validate.check_parameters("07_reproduction", ns)


@pytest.mark.parametrize("name, key, value, message", [
    ("04_pareto_sweep", "alpha1_design", 0.63, "alpha1_design = 0.63 is out of range: allowed one of"),
    ("04_pareto_sweep", "n_points", 1, "n_points = 1 is out of range"),
    ("06_time_simulation", "lyapunov_scale", -1.0, "lyapunov_scale = -1.0 is out of range"),
    ("06_time_simulation", "weights", (0.6, 0.5), "weights = \\(0.6, 0.5\\) is out of range"),
    ("06_time_simulation", "t_tail", 1.0, "t_tail = 1.0 is out of range"),
    ("06_time_simulation", "t_final", 2000.0, "t_final = 2000.0 is out of range: allowed below"),
    ("06_time_simulation", "overlay_masses", [0.0, 0.5], "overlay_masses = \\[0.0, 0.5\\] is out of range"),
    ("06_time_simulation", "ws_pole_variant", 1e-6, "ws_pole_variant = 1e-06 is out of range"),
    ("06_time_simulation", "settling_bands", [0.02, 0.7], "settling_bands\\[1\\] = 0.7 is out of range"),
    ("05_alpha_search", "progress", 1, "progress = 1 is out of range: allowed True or False"),
    ("01_modelling", "m_values", [0.0, -0.1], "m_values\\[1\\] = -0.1 is out of range"),
    ("07_reproduction", "processes", 0, "processes = 0 is out of range"),
])
def test_out_of_range_values_are_named(name, key, value, message):
    ns = {**parameters_cell(name), key: value}
    with pytest.raises(ValueError, match=message):
        validate.check_parameters(name, ns)


def test_unknown_notebook():
    with pytest.raises(KeyError, match="no parameter specification"):
        validate.check_parameters("99_none", {})


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf"), True, "1"])
def test_check_positive_rejects(value):
    with pytest.raises(ValueError, match="x = .* is out of range"):
        validate.check_positive("x", value)


def test_check_int_and_real():
    validate.check_int("n", 3, 1, 3)
    validate.check_real("m", 0.5, 0.0, 0.5)
    for bad in (4, 2.0, True):
        with pytest.raises(ValueError, match="n = .* allowed integer in \\[1, 3\\]"):
            validate.check_int("n", bad, 1, 3)
    with pytest.raises(ValueError, match="allowed finite real in \\[0, 0.5\\]"):
        validate.check_real("m", 0.51, 0.0, 0.5)
