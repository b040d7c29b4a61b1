"""Coulomb friction with sticking for spinning spheres: the variant of the splash law that DEM suggests.

The seed's eq. 31 and lagrangian_model's "coulomb" model ignore rotation: friction stops the
tangential slip after an impulse ``mu |v_t|``. Solid spheres that may spin stop slipping after
``(2/7) mu |v_t|``. The law itself is ``lagrangian_model.collision``'s ``coulomb_spin``
friction model; this module names it for the DEM comparison.
"""
from __future__ import annotations

import numpy as np

from lagrangian_model.splash import rebound_velocity


def rebound_with_spin(v_impact, alpha, e: float, f: float, mass_ratio: float) -> np.ndarray:
    """Velocity (m/s) of a non-spinning grain after hitting a resting grain at angle(s) ``alpha`` (rad).

    ``v_impact`` (2,) m/s, ``mass_ratio`` = m_bed / m_grain (``inf`` allowed). Returns
    ``alpha.shape + (2,)``; separating configurations are returned unchanged.
    """
    return rebound_velocity(v_impact, alpha, e, f, mass_ratio, "coulomb_spin")
