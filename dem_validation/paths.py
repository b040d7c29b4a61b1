"""Where generated DEM data go: ``$SALTATION_RUNS`` or ``./runs`` (gitignored)."""
from __future__ import annotations

import os
from pathlib import Path


def runs_root() -> Path:
    """Root of cached beds, calibrations and LIGGGHTS run directories."""
    return Path(os.environ.get("SALTATION_RUNS", "runs"))
