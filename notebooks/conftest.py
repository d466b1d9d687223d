"""nbval session settings for notebooks/ (tests/conftest.py is not loaded here).

Kernels started by nbval inherit this process's environment: point MPLCONFIGDIR at the
repository's .mplconfig/ and build the font cache now, so that no "building the font cache"
message appears in a notebook. MPLBACKEND and PYTHONWARNINGS are removed (inline figures
must work; PYTHONWARNINGS can kill kernels).
"""
import os

for _name in ("MPLBACKEND", "PYTHONWARNINGS"):
    os.environ.pop(_name, None)

import paperlib.figures  # noqa: E402,F401  (sets MPLCONFIGDIR, imports matplotlib)
import matplotlib.font_manager  # noqa: E402,F401  (font cache)
