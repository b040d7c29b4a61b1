"""Fluid acceleration along the grain's path (seed eq. 13, first term): rho du_f/dt.

Along the path of a grain in the parallel flow U(y): du_f/dt = dU/dy * v_s. (The fluid's own
material derivative is zero in a steady parallel flow; the seed's form is the one built here.)
"""
from __future__ import annotations

import numba
import numpy as np

from .base import Effect


@numba.njit(cache=True, inline="always", error_model="numpy")
def fluid_acceleration_kernel(prof, pprof, t, s, uf, dudy, p, k):
    return p[k] * dudy * s[3], 0.0, 0.0


class FluidAcceleration(Effect):
    """rho dU/dy v_s in the streamwise direction, N/m^3."""

    name = "fluid_acceleration"
    kernel = staticmethod(fluid_acceleration_kernel)

    def parameters(self) -> np.ndarray:
        return np.array([self.scene.fluid["density"]])
