"""Hertz contact of two elastic spheres: duration and peak overlap (SI)."""
from __future__ import annotations

import math


def effective_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    """E* of two grains of the same material, Pa: 1/E* = 2 (1 - nu^2) / E."""
    return youngs_modulus / (2.0 * (1.0 - poisson_ratio**2))


def contact_time(m_eff: float, r_eff: float, e_star: float, speed: float) -> float:
    """Duration of an undamped Hertz impact, s: 2.868 (m*^2 / (R* E*^2 v))^(1/5).

    ``m_eff`` kg, ``r_eff`` m (R/2 for two equal spheres of radius R), ``e_star`` Pa,
    ``speed`` the normal approach speed in m/s.
    """
    return 2.868 * (m_eff**2 / (r_eff * e_star**2 * speed)) ** 0.2


def grain_contact_time(cfg, speed: float, mass_ratio: float = math.inf) -> float:
    """Hertz time of an impactor of ``cfg`` on a grain ``mass_ratio`` times heavier, s."""
    m = cfg.mass
    m_eff = m if math.isinf(mass_ratio) else m * mass_ratio / (1.0 + mass_ratio)
    e_star = effective_modulus(cfg.youngs_modulus, cfg.poisson_ratio)
    return contact_time(m_eff, cfg.diameter / 4.0, e_star, speed)
