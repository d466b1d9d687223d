"""Test-session settings for tests/ (not loaded for notebooks/, which nbval runs).

Matplotlib uses the non-interactive Agg backend in tests only; notebook kernels keep their
inline backend (MPLBACKEND must not reach them).
"""
import os

os.environ["MPLBACKEND"] = "Agg"

import paperlib.figures  # noqa: E402,F401  (sets MPLCONFIGDIR before matplotlib is imported)
