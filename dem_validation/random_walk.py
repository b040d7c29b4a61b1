"""Turbulent velocity fluctuations at the grains of the two-way coupled bed: a discrete random
walk (eddy-interaction model) after Maurin et al. (2015) and YADE's HydroForceEngine (SI).

The 1-D column resolves only the mean velocity U(z). With ``dem.coupling.fluctuations =
"random_walk"`` every mobile grain whose centre lies above the bed surface carries a fluid
velocity fluctuation u' = (u'_x, u'_y, u'_z), drawn from the column's local Reynolds shear
stress R_xz = rho nu_t dU/dz (rho u*^2 = R_xz, u* >= 0, at the grain's height, linear between
the faces):

    u'_z = u* r1,   u'_y = u* r2,   u'_x = u* (r3 - r1),   r1, r2, r3 independent N(0, 1),

so <u'_x u'_z> = -u*^2 = -R_xz / rho (the Reynolds stress the column's closure carries), rms
u'_z = rms u'_y = u* and rms u'_x = sqrt(2) u* (the streamwise fluctuation twice as energetic
as the wall-normal one: the choice of YADE's HydroForceEngine; Nezu & Nakagawa's (1993)
intensities 2.30 and 1.27 U* give 3.3 near the bed). The draw is held for an eddy lifetime
t_e = l_m / u*, with the mixing length l_m = sqrt(nu_t / |dU/dz|) and u* = sqrt(nu_t |dU/dz|):
t_e = nu_t / u*^2 (= 1/|dU/dz| in the mixing-length closure), evaluated where the grain is when it draws, and redrawn when it
expires. A grain below the bed surface carries none (its fluctuation is dropped the interval it
sinks below, and it draws anew the interval it rises above); where R_xz = 0 (the free surface)
it draws none and tries again the next interval. Draws happen at coupling intervals only: a
lifetime shorter than one interval lasts one interval.

Randomness: a numpy Generator of its own stream of the case's seed
(``SeedSequence([seed, STREAM])``), the draws in grain-ID order: the same seed gives the same
fluctuations, bit for bit.
"""
from __future__ import annotations

import numpy as np

from lagrangian_model.column_closures import face_gradients

FLUCTUATIONS = ("none", "random_walk")
STREAM = 11     # the seed's stream of the fluctuations (the bed's pour uses stream 7)


def reynolds_stress(state) -> tuple[np.ndarray, np.ndarray]:
    """(u*^2 = R_xz / rho = nu_t |dU/dz| in m^2/s^2, nu_t in m^2/s) at the faces of a column
    ``state`` (``fluid_column.ColumnState``)."""
    gradient = face_gradients(np.asarray(state.u, dtype=float), state.grid.inverse_spacing)
    nu_t = np.asarray(state.nu_t, dtype=float)
    return nu_t * np.abs(gradient), nu_t


def draw(rng, ustar) -> np.ndarray:
    """Fluctuations (n, 3) in m/s of grains with local friction velocities ``ustar`` (m/s), the
    correlated Gaussian of the module docstring."""
    ustar = np.asarray(ustar, dtype=float)
    r = rng.standard_normal((ustar.size, 3))
    return ustar[:, None] * np.stack([r[:, 2] - r[:, 0], r[:, 1], r[:, 0]], axis=1)


class RandomWalk:
    """The fluctuations of ``grains`` grains (ID order) and when each expires, seeded by ``seed``."""

    def __init__(self, grains: int, seed: int):
        self.rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), STREAM])))
        self.velocity = np.zeros((grains, 3))
        self.expires = np.zeros(grains)
        self.draws = 0
        self.moments = np.zeros(4)     # sums over the draws of u'_x u'_z, u'_x^2, u'_y^2, u'_z^2 over u*^2

    def update(self, t: float, z, above, state) -> np.ndarray:
        """Advance to time ``t`` (s) for grains at heights ``z`` (m), ``above`` (bool: a mobile grain
        above the bed surface) in the column ``state``: drop the fluctuation of the grains not
        above, redraw those whose lifetime is over; the fluctuations (n, 3), m/s."""
        above = np.asarray(above, dtype=bool)
        self.velocity[~above] = 0.0
        self.expires[~above] = t
        due = np.flatnonzero(above & (self.expires <= t))
        if due.size:
            u2_faces, nu_t_faces = reynolds_stress(state)
            faces, z_due = state.grid.faces, np.asarray(z, dtype=float)[due]
            u2 = np.interp(z_due, faces, u2_faces)
            nu_t = np.interp(z_due, faces, nu_t_faces)
            live = u2 > 0.0
            ustar = np.sqrt(np.where(live, u2, 0.0))
            self.velocity[due] = draw(self.rng, ustar)
            self.expires[due] = t + np.where(live, nu_t / np.where(live, u2, 1.0), 0.0)
            self.draws += int(live.sum())
            scaled = self.velocity[due][live] / ustar[live, None]
            self.moments += [float((scaled[:, 0] * scaled[:, 2]).sum()), *(scaled**2).sum(axis=0).tolist()]
        return self.velocity

    def summary(self) -> dict:
        """The draws so far and their mean moments over u*^2 (expected: xz -1, xx 2, yy 1, zz 1)."""
        mean = self.moments / max(self.draws, 1)
        return {"draws": self.draws, "xz_over_ustar2": float(mean[0]), "xx_over_ustar2": float(mean[1]),
                "yy_over_ustar2": float(mean[2]), "zz_over_ustar2": float(mean[3])}
