"""Deterministic figure saving (paperlib.figures)."""
import json

import matplotlib.pyplot as plt
import numpy as np
import pytest

from paperlib import figures


@pytest.fixture
def figdir(tmp_path, monkeypatch):
    """Redirect the figures folder to a temporary one."""
    monkeypatch.setattr(figures, "FIGURES_DIR", tmp_path)
    return tmp_path


def make_figure():
    with figures.paper_style():
        fig, ax = plt.subplots()
        omega = np.logspace(-1, 3, 200)
        ax.loglog(omega, 1 / np.abs(1j * omega + 1), label="$|1/(s+1)|$")
        ax.set_xlabel("frequency [rad/s]")
        ax.legend()
    return fig


def test_figures_dir_is_found_from_the_package():
    assert figures.FIGURES_DIR == figures.REPO_ROOT / "figures"
    assert (figures.REPO_ROOT / "paperlib" / "figures.py").is_file()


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
    figures.save_figure(fig, "t", data={"b": [1, 2, 3], "a": {"x": 0.25}, "c": float("inf")})
    plt.close(fig)
    assert json.loads((figdir / "t.json").read_text()) == {"a": {"x": 0.25}, "b": [1, 2, 3], "c": "inf"}


@pytest.mark.parametrize("name", ["", "../x", "a/b", "x.", ".hidden"])
def test_bad_names_rejected(figdir, name):
    fig = make_figure()
    with pytest.raises(ValueError, match="figure name"):
        figures.save_figure(fig, name)
    plt.close(fig)
