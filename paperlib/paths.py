"""Where the repository lives and where a run writes its figures and records.

One place for every path of the product. The committed record (``figures/``: every figure,
its data and ``results.json``) is written by ``make reproduce`` only: it runs the notebooks
with :data:`OUTPUT_ENV` pointing at a staging folder inside ``build/`` and publishes that
folder only after every notebook succeeded (:mod:`paperlib.reproduce`). Every other run (a
notebook opened in JupyterLab, a papermill run with other parameters, nbval under ``make
test``, a script calling :func:`paperlib.figures.save_figure`) writes to the git-ignored
scratch folder :data:`SCRATCH_DIR`, so it can never overwrite the published record.

Examples
--------
>>> from paperlib import paths
>>> paths.output_dir().relative_to(paths.REPO_ROOT).as_posix()  # doctest: +SKIP
'build/scratch'
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["REPO_ROOT", "FIGURES_DIR", "NOTEBOOKS_DIR", "README_PATH", "BUILD_DIR",
           "SCRATCH_DIR", "OUTPUT_ENV", "STORE_ENV", "output_dir", "committed_results"]

#: The repository's root folder (the parent of the ``paperlib`` package).
REPO_ROOT: Path = Path(__file__).resolve().parent.parent
#: The committed record: figures, their data and ``results.json``.
FIGURES_DIR: Path = REPO_ROOT / "figures"
#: The numbered notebooks.
NOTEBOOKS_DIR: Path = REPO_ROOT / "notebooks"
#: The README whose paper-vs-ours table is generated from ``results.json``.
README_PATH: Path = REPO_ROOT / "README.md"
#: Git-ignored working folder of runs (staging, scratch output, failed notebooks).
BUILD_DIR: Path = REPO_ROOT / "build"
#: Default output folder of every run that is not ``make reproduce``.
SCRATCH_DIR: Path = BUILD_DIR / "scratch"
#: Environment variable naming the output folder (set by :mod:`paperlib.reproduce` for its
#: staging folder, by ``make test`` for nbval's runs); unset means :data:`SCRATCH_DIR`.
OUTPUT_ENV: str = "PAPERLIB_OUTPUT_DIR"
#: Environment variable naming the folder of the design store
#: (:class:`paperlib.synthesis.store.DesignStore`); set by ``make reproduce`` and ``make
#: test`` to an empty folder inside :data:`BUILD_DIR`, unset means no store.
STORE_ENV: str = "PAPERLIB_DESIGN_STORE"


def output_dir() -> Path:
    """The folder this run writes figures, figure data and ``results.json`` to.

    Returns
    -------
    pathlib.Path
        ``$PAPERLIB_OUTPUT_DIR`` if set (a relative value is taken from the repository
        root), else :data:`SCRATCH_DIR`. Never the committed :data:`FIGURES_DIR` unless a
        caller names it explicitly.

    Raises
    ------
    ValueError
        If ``$PAPERLIB_OUTPUT_DIR`` is set but empty.

    Examples
    --------
    >>> import os
    >>> os.environ.get("PAPERLIB_OUTPUT_DIR") is None or output_dir().is_absolute()
    True
    """
    value = os.environ.get(OUTPUT_ENV)
    if value is None:
        return SCRATCH_DIR
    if not value.strip():
        raise ValueError(f"{OUTPUT_ENV} is set but empty: unset it or name a folder")
    path = Path(value)
    return path if path.is_absolute() else REPO_ROOT / path


def committed_results() -> Path:
    """Path of the committed ``figures/results.json``."""
    return FIGURES_DIR / "results.json"
