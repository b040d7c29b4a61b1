"""Coulomb friction with sticking for spinning spheres: the variant of the splash law that DEM suggests.

The seed's eq. 31 and lagrangian_model's "coulomb" model ignore rotation: friction stops the
tangential slip after an impulse ``mu |v_t|``. Solid spheres that may spin stop slipping after
``(2/7) mu |v_t|`` (each sphere's contact point moves by ``J_t (1/m + R^2/I)`` with
``I = m R^2 * 2/5``). Same normal impulse (eq. 19), same frame (lagrangian_model.collision).
"""
from __future__ import annotations

import numpy as np

from lagrangian_model.collision import contact_frame, reduced_mass

STICK_FACTOR = 2.0 / 7.0   # solid spheres, no initial spin


def rebound_with_spin(v_impact, alpha, e: float, f: float, mass_ratio: float) -> np.ndarray:
    """Velocity (m/s) of a non-spinning grain after hitting a resting grain at angle(s) ``alpha`` (rad).

    ``v_impact`` (2,) m/s, ``mass_ratio`` = m_bed / m_grain (``inf`` allowed). Returns
    ``alpha.shape + (2,)``; separating configurations are returned unchanged.
    """
    v = np.asarray(v_impact, dtype=float)
    mu = reduced_mass(1.0, mass_ratio)
    n, t = contact_frame(alpha)
    vn, vt = n @ v, t @ v
    jn = np.where(vn > 0.0, -mu * (1.0 + e) * vn, 0.0)
    jt = -np.sign(vt) * np.minimum(f * np.abs(jn), STICK_FACTOR * mu * np.abs(vt))
    return v + jn[..., None] * n + jt[..., None] * t
