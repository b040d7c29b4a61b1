"""Submerged weight: (rho_s - rho) g with g = (g sin gamma, -g cos gamma) on a slope gamma.

Gravity and the buoyancy of the undisturbed (hydrostatic, uniform) flow together, as in
seed eqs. 26-27.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .base import Effect


@numba.njit(cache=True, inline="always", error_model="numpy")
def gravity_kernel(prof, pprof, t, s, uf, dudy, p, k):
    return p[k], p[k + 1], 0.0


class Gravity(Effect):
    """Submerged weight per unit volume, N/m^3."""

    name = "gravity"
    kernel = staticmethod(gravity_kernel)

    def parameters(self) -> np.ndarray:
        sc = self.scene
        w = (sc.grain["density"] - sc.fluid["density"]) * sc.fluid["gravity"]
        gamma = sc.flow["slope"]
        return np.array([w * math.sin(gamma), -w * math.cos(gamma)])
