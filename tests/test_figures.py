"""Deterministic figure saving (paperlib.figures)."""
import json

import matplotlib.pyplot as plt
import numpy as np
import pytest

from paperlib import figures, paths


@pytest.fixture
def figdir(tmp_path, monkeypatch):
    """Point this run's output folder at a temporary one."""
    monkeypatch.setenv(paths.OUTPUT_ENV, str(tmp_path))
    return tmp_path


def make_figure():
    with figures.paper_style():
        fig, ax = plt.subplots()
        omega = np.logspace(-1, 3, 200)
        ax.loglog(omega, 1 / np.abs(1j * omega + 1), label="$|1/(s+1)|$")
        ax.set_xlabel("frequency [rad/s]")
        ax.legend()
    return fig


def test_output_goes_to_scratch_unless_reproduce_names_a_folder(monkeypatch):
    monkeypatch.delenv(paths.OUTPUT_ENV, raising=False)
    assert paths.output_dir() == paths.REPO_ROOT / "build" / "scratch"
    assert paths.output_dir() != paths.FIGURES_DIR
    monkeypatch.setenv(paths.OUTPUT_ENV, "build/x")
    assert paths.output_dir() == paths.REPO_ROOT / "build" / "x"
    monkeypatch.setenv(paths.OUTPUT_ENV, " ")
    with pytest.raises(ValueError, match=paths.OUTPUT_ENV):
        paths.output_dir()
    assert (paths.REPO_ROOT / "paperlib" / "figures.py").is_file()


def test_mplconfigdir_points_into_the_repository():
    import os

    assert os.environ["MPLCONFIGDIR"] == str(figures.MPLCONFIG_DIR)


def test_same_figure_twice_gives_identical_bytes(figdir):
    fig = make_figure()
    assert figures.save_figure(fig, "t") is None
    first = {ext: (figdir / f"t.{ext}").read_bytes() for ext in ("svg", "png")}
    figures.save_figure(fig, "t")
    assert {ext: (figdir / f"t.{ext}").read_bytes() for ext in ("svg", "png")} == first
    plt.close(fig)
    fig2 = make_figure()  # a fresh, equal figure too
    figures.save_figure(fig2, "t2")
    plt.close(fig2)
    assert (figdir / "t2.svg").read_bytes() == first["svg"]
    assert (figdir / "t2.png").read_bytes() == first["png"]


def test_no_date_or_software_metadata(figdir):
    fig = make_figure()
    figures.save_figure(fig, "t")
    plt.close(fig)
    svg = (figdir / "t.svg").read_text()
    assert "<dc:date>" not in svg and "dc:creator" not in svg.lower()
    png = (figdir / "t.png").read_bytes()
    assert png.startswith(b"\x89PNG") and b"Software" not in png


def test_style_is_restored_and_font_pinned():
    import matplotlib

    before = matplotlib.rcParams["font.size"]
    with figures.paper_style():
        assert matplotlib.rcParams["font.sans-serif"][0] == "DejaVu Sans"
        assert matplotlib.rcParams["svg.hashsalt"] == figures.SVG_HASHSALT
    assert matplotlib.rcParams["font.size"] == before


def test_data_written_as_csv(figdir):
    fig = make_figure()
    figures.save_figure(fig, "t", data={"omega": [1.0, 10.0], "mag": np.array([0.5, 0.1])})
    plt.close(fig)
    assert (figdir / "t.csv").read_text() == "omega,mag\n1.0,0.5\n10.0,0.1\n"


def test_ragged_data_written_as_json(figdir):
    fig = make_figure()
    figures.save_figure(fig, "t", data=figures.rounded({"b": [1, 2, 3], "a": {"x": 0.25},
                                                       "c": float("inf")}))
    plt.close(fig)
    assert json.loads((figdir / "t.json").read_text()) == {"a": {"x": 0.25}, "b": [1, 2, 3], "c": "inf"}


@pytest.mark.parametrize("name", ["", "../x", "a/b", "x.", ".hidden"])
def test_bad_names_rejected(figdir, name):
    fig = make_figure()
    with pytest.raises(ValueError, match="figure name"):
        figures.save_figure(fig, name)
    plt.close(fig)


def test_rounding_rule():
    assert figures.round_significant([0.123456789, -98765.4321, 0.0], 3).tolist() == \
        [0.123, -98800.0, 0.0]
    assert figures.round_significant(2.5e-300, 2) == 2.5e-300
    data = figures.rounded({"x": np.array([1.0 / 3.0]), "n": [1, 2], "s": ["a"]}, 4)
    assert data["x"].tolist() == [0.3333] and data["n"].tolist() == [1, 2] and data["s"] == ["a"]
    assert figures.rounded(data, 4)["x"].tolist() == [0.3333]       # idempotent
    with pytest.raises(ValueError, match="digits"):
        figures.rounded(data, 0)


def test_unrounded_data_is_refused_before_anything_is_written(figdir):
    fig = make_figure()
    with pytest.raises(ValueError, match="not rounded to 6 significant digits"):
        figures.save_figure(fig, "t", data={"x": [1.0 / 3.0]})
    plt.close(fig)
    assert not list(figdir.iterdir())


def test_roundoff_below_the_stored_digits_changes_no_byte(figdir):
    """Data perturbed by 1e-12 relative gives identical data, SVG and PNG files."""
    omega = np.logspace(-1, 3, 200)
    files = []
    for eps in (0.0, 1e-12):
        data = figures.rounded({"omega": omega, "mag": (1 + eps) / np.abs(1j * omega + 1)})
        with figures.paper_style():
            fig, ax = plt.subplots()
            ax.loglog(data["omega"], data["mag"])
        figures.save_figure(fig, "t", data=data)
        plt.close(fig)
        files.append({p.name: p.read_bytes() for p in figdir.iterdir()})
    assert files[0] == files[1]


def test_absolute_resolution_drops_roundoff_and_is_idempotent(figdir):
    """A relative error of two nearly equal responses: values that are round-off (below the
    resolution) become 0, the rest keep the digits above it; rounding twice changes nothing
    and save_figure accepts the result."""
    e = np.array([2.3e-13, 3.0551e-8, 1.23456e-4, 4.89312, -7.7e-9])
    got = figures.round_significant(e, 3, resolution=1e-8)
    assert got.tolist() == [0.0, 3e-8, 1.23e-4, 4.89, -1e-8]
    noisy = e * (1 + 1e-9 * np.array([1, -1, 1, -1, 1]))     # round-off far below 1e-8
    assert figures.round_significant(noisy, 3, resolution=1e-8).tolist() == got.tolist()
    data = figures.rounded({"w": [1.0, 2.0, 3.0, 4.0, 5.0], "e": e}, 3, resolution=1e-8)
    again = figures.rounded(data, 3, resolution=1e-8)
    assert data["e"].tolist() == again["e"].tolist()
    figures.save_figure(make_figure(), "resolution", data=data, digits=3)
    assert (figdir / "resolution.csv").read_text().splitlines()[1] == "1.0,0.0"
    for bad in (0.0, -1e-8, 3e-8, float("nan"), True):
        with pytest.raises(ValueError, match="resolution"):
            figures.round_significant(e, 3, resolution=bad)
