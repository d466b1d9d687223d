"""Test-session settings for tests/ (not loaded for notebooks/, which nbval runs).

Matplotlib uses the non-interactive Agg backend in tests only; notebook kernels keep their
inline backend (MPLBACKEND must not reach them).
"""
import os

os.environ["MPLBACKEND"] = "Agg"
# tests compute every design (a store named by the caller's environment is not used)
os.environ.pop("PAPERLIB_DESIGN_STORE", None)

import paperlib.figures  # noqa: E402,F401  (sets MPLCONFIGDIR before matplotlib is imported)
