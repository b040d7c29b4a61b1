"""Shear lift (seed eq. 10/27): 3/4 C_L rho/D [(u_r^2)_top - (u_r^2)_bottom] e_L per unit volume.

The relative velocities are taken at y +- D/2. e_L is u_r turned by +90 degrees,
(-u_r,y, u_r,x)/|u_r|, whose bed-normal component is (u_f - u_s)/|u_r| as in seed eq. 27.
|u_r| is regularised by a 1e-9 m/s floor so the direction stays finite as u_r -> 0.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .base import Effect

_UR_FLOOR = 1e-9  # m/s


@numba.njit(cache=True)
def lift_kernel(prof, pprof, t, s, uf, dudy, p, k):
    rho, d, cl = p[k], p[k + 1], p[k + 2]
    u = s[2]
    v = s[3]
    u_top = prof(s[1] + 0.5 * d, pprof)[0]
    u_bot = prof(s[1] - 0.5 * d, pprof)[0]
    magnitude = 0.75 * cl * rho / d * ((u_top - u) ** 2 - (u_bot - u) ** 2)
    urx = uf - u
    norm = math.sqrt(urx * urx + v * v + _UR_FLOOR * _UR_FLOOR)
    return magnitude * v / norm, magnitude * urx / norm, 0.0


class Lift(Effect):
    """Shear lift with coefficient ``effects.lift.coefficient``."""

    name = "lift"
    kernel = staticmethod(lift_kernel)

    def parameters(self) -> np.ndarray:
        return np.array([self.scene.fluid["density"], self.scene.grain["diameter"], self.options["coefficient"]])
