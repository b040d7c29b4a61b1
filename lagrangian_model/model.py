"""The saltation model of a scene: effects, profile, compiled right-hand side, integrator."""
from __future__ import annotations

import math

import numpy as np

from . import rhs_builder
from .effects import build_effects
from .errors import IntegrationError, InputError
from .hop import Hop, hop_from_result
from .integrators import INTEGRATORS, SCIPY_METHODS, core
from .profiles import LogLawProfile, Profile


def loglaw_profile(scene) -> LogLawProfile:
    """The scene's analytic log law (seed eq. 14)."""
    fl = scene.flow
    return LogLawProfile.from_roughness(fl["ustar"], fl["roughness"], fl["kappa"], fl["B"], fl["depth"])


class SaltationModel:
    """A scene made runnable. ``profile`` defaults to the scene's log law.

    Built once: only the named effects are constructed and compiled. All numbers SI.
    """

    def __init__(self, scene, profile: Profile | None = None, method: str | None = None):
        if scene.flow["kind"] != "loglaw" and profile is None:
            raise InputError("flow.kind", f"{scene.flow['kind']!r} needs a profile built by the scripts layer")
        self.scene = scene
        self.profile = profile or loglaw_profile(scene)
        self.effects = build_effects(scene)
        self.diameter = scene.grain["diameter"]
        self.mass_per_volume = scene.grain["density"] + sum(e.added_mass_per_volume() for e in self.effects)
        self.params, offsets, prof_slice = rhs_builder.layout(self.effects, self.profile, 1.0 / self.mass_per_volume)
        self.split = rhs_builder.build_split(self.effects, self.profile, offsets, prof_slice)
        self.method = method or scene.integrator["method"]
        if self.method not in INTEGRATORS and self.method not in SCIPY_METHODS:
            valid = ", ".join(list(INTEGRATORS) + list(SCIPY_METHODS))
            raise InputError("integrator.method", f"unknown method {self.method!r} (valid: {valid})")
        self.y_contact = scene.bed["contact_height_D"] * self.diameter
        self._configs: dict = {}

    # --- set-up -------------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """[x, y, u, v] of the scene's initial condition (van Rijn 1984 by default)."""
        ini, ustar = self.scene.initial, self.scene.flow["ustar"]
        return np.array([0.0, ini["height_D"] * self.diameter, ini["u_ustar"] * ustar, ini["v_ustar"] * ustar])

    def config(self, method: str | None = None, rtol: float | None = None, dt: float | None = None,
               h_max: float = math.inf, adaptive: bool | None = None) -> np.ndarray:
        """Compiled-driver settings from the scene, with optional overrides."""
        integ = self.scene.integrator
        atol = integ["atol"]
        return INTEGRATORS[method or self._compiled_method()].config(
            rtol=integ["rtol"] if rtol is None else rtol,
            atol_pos=atol * self.diameter, atol_vel=atol * self.scene.flow["ustar"],
            dt=integ["dt"] if dt is None else dt, dt_min=integ["dt_min"], t_max=integ["t_max"],
            y_contact=self.y_contact, h_max=h_max, adaptive=adaptive, max_steps=integ["max_steps"])

    def _compiled_method(self) -> str:
        if self.method in SCIPY_METHODS:
            return "dopri5"
        return self.method

    def acceleration(self, state) -> np.ndarray:
        """ds/dt at a state [x, y, u, v] (m/s, m/s^2)."""
        out = np.zeros(4)
        core.derivative(self.split, self.params, 0.0, np.asarray(state, float), out)
        return out

    # --- hops ---------------------------------------------------------------------------
    def hop(self, state=None, record: bool = False, method: str | None = None, rtol: float | None = None,
            dt: float | None = None, h_max: float = math.inf, adaptive: bool | None = None) -> Hop:
        """One hop from ``state`` (default: the initial condition) to the bed contact.

        Each hop is integrated from x = 0 (the error control then does not depend on how far
        downstream the grain is) and shifted back. ``record`` keeps the accepted steps, with
        steps of at most 0.02 D/U* for a smooth plot (this changes the numbers in the last
        digits, so statistics come from runs without ``record``). A fixed-step hop resolved by
        fewer than 10 steps is integrated again with a step small enough to give it 10.
        """
        state = self.initial_state() if state is None else np.array(state, dtype=float)
        x0 = state[0]
        state[0] = 0.0
        method = method or self.method
        if method in SCIPY_METHODS:
            from .integrators.scipy_backend import scipy_hop
            return scipy_hop(self, state, SCIPY_METHODS[method], rtol=rtol, record=record).shifted(x0)
        if record and h_max == math.inf:
            h_max = 0.02 * self.diameter / self.scene.flow["ustar"]
        dt = self.scene.integrator["dt"] if dt is None else dt
        rows = 20000 if record else 0
        for _ in range(8):
            key = (method, rtol, dt, h_max, adaptive)
            cfg = self._configs.get(key)
            if cfg is None:
                cfg = self._configs[key] = self.config(method, rtol, dt, h_max, adaptive)
            res, traj = INTEGRATORS[method].hop(self.split, self.params, state, cfg, rows)
            status = int(res[core.R_STATUS])
            if status == core.TOO_FEW_STEPS:
                dt *= (res[core.R_NACC] + 1) / (2 * core.MIN_FIXED_STEPS)
                continue
            if record and res[core.R_NTRAJ] >= rows and status == core.OK:
                rows = int(res[core.R_NACC]) + 2  # the buffer was full: once more, large enough
                continue
            break
        self._raise_on_failure(res, method)
        return hop_from_result(state, res, self.diameter, traj if record else None).shifted(x0)

    def ensemble(self, states, method: str | None = None, rtol: float | None = None,
                 dt: float | None = None) -> np.ndarray:
        """First hops of many grains in one compiled call; result rows as in ``core``."""
        method = method or self._compiled_method()
        return INTEGRATORS[method].ensemble(self.split, self.params, states, self.config(method, rtol, dt))

    @staticmethod
    def _raise_on_failure(res, method):
        status = int(res[core.R_STATUS])
        if status != core.OK:
            raise IntegrationError(f"{method} at t = {res[core.R_T]:.4g} s: {core.STATUS_TEXT[status]}")
