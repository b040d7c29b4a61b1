"""What a bed model returns for one impact: the rebound velocity (or deposition).

Shared by the flat bed (``bed.py``) and the packed-bed splash model (``splash.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rebound:
    """Outcome of one bed collision.

    velocity:  (2,) grain velocity after the collision, m/s; ``None`` = the grain deposited.
    alpha:     collision angle used, rad (DESIGN §2); ``None`` for the flat bed.
    resampled: how many times alpha was redrawn before an admissible rebound was found.
    """

    velocity: np.ndarray | None
    alpha: float | None
    resampled: int = 0
