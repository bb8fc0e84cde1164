"""Test configuration: headless plotting, and the package's own data only."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
