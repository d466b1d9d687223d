"""Test-session settings for tests/ (not loaded for notebooks/, which nbval runs).

Matplotlib uses the non-interactive Agg backend in tests only; notebook kernels keep their
inline backend (MPLBACKEND must not reach them).
"""
import os

os.environ["MPLBACKEND"] = "Agg"

import paperlib.figures  # noqa: E402,F401  (sets MPLCONFIGDIR before matplotlib is imported)
import pytest  # noqa: E402

from paperlib import paths  # noqa: E402


@pytest.fixture(autouse=True)
def _no_design_store(monkeypatch):
    """Every test computes its designs: no design store from the environment (an in-process
    reproduce run sets one; the empty value, restored after each test, means none)."""
    monkeypatch.setenv(paths.STORE_ENV, "")
