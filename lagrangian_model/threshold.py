"""Threshold of motion and transport stage (Soulsby & Whitehouse 1997, via VALIDATION.md)."""
from __future__ import annotations

import math


def dimensionless_diameter(diameter: float, density_ratio: float, viscosity: float, gravity: float = 9.81) -> float:
    """D* = D (R g / nu^2)^(1/3), R = s - 1 (dimensionless)."""
    return diameter * ((density_ratio - 1.0) * gravity / viscosity**2) ** (1.0 / 3.0)


def critical_shields_soulsby_whitehouse(d_star: float) -> float:
    """theta_c = 0.30/(1 + 1.2 D*) + 0.055 [1 - exp(-0.020 D*)] (Soulsby & Whitehouse 1997)."""
    return 0.30 / (1.0 + 1.2 * d_star) + 0.055 * (1.0 - math.exp(-0.020 * d_star))


def critical_ustar(diameter: float, density_ratio: float, viscosity: float, gravity: float = 9.81) -> float:
    """Critical friction velocity U*c = sqrt(theta_c R g D) in m/s."""
    d_star = dimensionless_diameter(diameter, density_ratio, viscosity, gravity)
    theta_c = critical_shields_soulsby_whitehouse(d_star)
    return math.sqrt(theta_c * (density_ratio - 1.0) * gravity * diameter)


def transport_stage(scene) -> dict:
    """Threshold numbers of a scene: D*, theta, theta_c, U*c (m/s), U*/U*c and van Rijn's T."""
    d = scene.grain["diameter"]
    s = scene.grain["density"] / scene.fluid["density"]
    nu, g, ustar = scene.fluid["viscosity"], scene.fluid["gravity"], scene.flow["ustar"]
    d_star = dimensionless_diameter(d, s, nu, g)
    theta_c = critical_shields_soulsby_whitehouse(d_star)
    ustar_c = math.sqrt(theta_c * (s - 1.0) * g * d)
    return {
        "d_star": d_star,
        "shields": ustar**2 / ((s - 1.0) * g * d),
        "shields_critical": theta_c,
        "ustar_critical": ustar_c,
        "ustar_ratio": ustar / ustar_c,
        "transport_stage_T": (ustar**2 - ustar_c**2) / ustar_c**2,
    }
