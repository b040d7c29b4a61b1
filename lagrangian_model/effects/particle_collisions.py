"""Collisions with other moving grains as a mean force (seed eqs. 23-24).

The mean impulse ``J`` of one grain-grain collision is eq. 23 (``mean_impulse``) for a
representative pair: this grain rising with ``(u1, v1)`` is hit by a grain falling with
``(u2, v2)`` (m/s; defaults are the seed's Table 1 pair), contact angle uniform over the
seed's half circle (grain 2 above), restitution ``restitution``, friction ``friction``
with ``friction_model`` (see ``collision.py``). ``J`` is the signed impulse on the rising
grain (for the seed's pair it points down: against the rise).

With ``n = collisions_per_hop`` collisions during the rise and as many during the fall,
spread over ``mean_free_time`` seconds each (the seed's t_up = t_dw, assumed equal), the
mean force is (eq. 24)

    F = + n J / t     while the grain rises (v >= 0): the other grain pushes it down,
    F = - n J / t     while it falls (v < 0): the reaction, the grain now being the one above,

returned per unit grain volume as an explicit term ``Su``. The force jumps at the apex
(v = 0); if the upward force of the fall exceeded the submerged weight the grain would
hover at v = 0 (a sliding mode the integrator cannot leave), so such options are refused. The seed writes this as
``-n J/t_up`` and ``+n J/t_dw`` with J taken as the magnitudes of its Table 1.

Options: ``[effects.particle_collisions]`` in ``defaults.toml`` (the seed gives no numbers
for n and t; with the defaults the force on the seed's 1.36 mm grain is about half its
submerged weight).
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..collision import FRICTION_MODELS
from ..errors import InputError
from ..mean_impulse import mean_impulse, sphere_mass
from .base import Effect

@numba.njit(cache=True, inline="always", error_model="numpy")
def particle_collisions_kernel(prof, pprof, t, s, uf, dudy, p, k):
    if s[3] >= 0.0:
        return p[k], p[k + 1], 0.0
    return -p[k], -p[k + 1], 0.0


class ParticleCollisions(Effect):
    """Mean grain-grain collision force of eq. 24, N/m^3 (options: see module docstring)."""

    name = "particle_collisions"
    kernel = staticmethod(particle_collisions_kernel)

    def __init__(self, scene):
        super().__init__(scene)
        o = self.options
        checks = (("collisions_per_hop", o["collisions_per_hop"] >= 0, ">= 0"),
                  ("mean_free_time", o["mean_free_time"] > 0, "> 0 s"),
                  ("restitution", 0 <= o["restitution"] <= 1, "in [0, 1]"),
                  ("friction", o["friction"] >= 0, ">= 0"),
                  ("friction_model", o["friction_model"] in FRICTION_MODELS, f"one of {', '.join(FRICTION_MODELS)}"))
        for key, ok, allowed in checks:
            if not ok:
                raise InputError(f"effects.{self.name}.{key}", f"must be {allowed}, got {o[key]!r}")

        fy_fall = -self.parameters()[1]
        fluid = self.scene.fluid
        weight = ((self.scene.grain["density"] - fluid["density"]) * fluid["gravity"]
                  * math.cos(self.scene.flow["slope"]))
        if fy_fall >= weight:
            raise InputError(f"effects.{self.name}.mean_free_time",
                             f"the upward collision force of the fall ({fy_fall:.4g} N/m^3) is not below the "
                             f"submerged weight ({weight:.4g} N/m^3): the grain would hover at its apex; "
                             "raise mean_free_time or lower collisions_per_hop")

    def mean_impulse(self) -> np.ndarray:
        """Eq. 23 for the representative pair, N s, on the rising grain."""
        o = self.options
        m = sphere_mass(self.scene.grain["diameter"], self.scene.grain["density"])
        return mean_impulse(m, m, (o["u1"], o["v1"]), (o["u2"], o["v2"]), o["restitution"], o["friction"],
                            o["friction_model"], "seed")

    def parameters(self) -> np.ndarray:
        """[Fx, Fy] on the rise, N/m^3: n J / (t V)."""
        o = self.options
        volume = math.pi * self.scene.grain["diameter"] ** 3 / 6.0
        return o["collisions_per_hop"] * self.mean_impulse() / (o["mean_free_time"] * volume)
