"""The saltation model of a scene: effects, bed, profile, compiled program, integrator."""
from __future__ import annotations

import math

import numba
import numpy as np

from . import program as programs
from . import rhs_builder
from .beds import make_bed
from .effects import build_effects
from .errors import IntegrationError, InputError
from .hop_record import Hop, hop_from_result
from .integrators import INTEGRATORS, SCIPY_METHODS, core, status_text
from .profiles import LogLawProfile, Profile


def loglaw_profile(scene) -> LogLawProfile:
    """The scene's analytic log law (seed eq. 14)."""
    fl = scene.flow
    return LogLawProfile.from_roughness(fl["ustar"], fl["roughness"], fl["kappa"], fl["B"], fl["depth"])


class SaltationModel:
    """A scene made runnable. ``profile`` defaults to the scene's log law.

    Built once: only the named effects and the named bed model are constructed; the compiled
    program of each integrator is generated (or loaded from the cache) when first used. All
    numbers SI.
    """

    def __init__(self, scene, profile: Profile | None = None, method: str | None = None):
        if scene.flow["kind"] != "loglaw" and profile is None:
            raise InputError("flow.kind", f"{scene.flow['kind']!r} needs a profile built by the scripts layer")
        self.scene = scene
        self.profile = profile or loglaw_profile(scene)
        self.effects = build_effects(scene)
        self.bed = make_bed(scene)
        self.diameter = scene.grain["diameter"]
        self.mass_per_volume = scene.grain["density"] + sum(e.added_mass_per_volume() for e in self.effects)
        self.params, self._offsets, self._prof_slice = rhs_builder.layout(
            self.effects, self.profile, 1.0 / self.mass_per_volume, math.pi * self.diameter**3 / 6.0)
        self.n_state = 4 + sum(e.n_states for e in self.effects)
        self.method = method or scene.integrator["method"]
        if self.method not in INTEGRATORS and self.method not in SCIPY_METHODS:
            valid = ", ".join(list(INTEGRATORS) + list(SCIPY_METHODS))
            raise InputError("integrator.method", f"unknown method {self.method!r} (valid: {valid})")
        self.y_contact = scene.bed["contact_height_D"] * self.diameter
        self._programs: dict = {}

    # --- set-up -------------------------------------------------------------------------
    def compiled(self, method: str | None = None) -> programs.Program:
        """The compiled program of this scene for a compiled integrator (default: the scene's;
        the scipy backends use dopri5's program for their right-hand side)."""
        method = method or self._compiled_method()
        if method not in self._programs:
            self._programs[method] = programs.load_program(programs.NamedParts(self.effects, self.bed),
                                                           self.profile, self._offsets, self._prof_slice, method)
        return self._programs[method]

    def initial_state(self) -> np.ndarray:
        """[x, y, u, v, effect states...] of the scene's initial condition (van Rijn 1984 by default)."""
        ini, ustar = self.scene.initial, self.scene.flow["ustar"]
        extra = [e.initial_states() for e in self.effects if e.n_states]
        return np.concatenate([[0.0, ini["height_D"] * self.diameter, ini["u_ustar"] * ustar,
                                ini["v_ustar"] * ustar], *extra])

    def state_scales(self) -> np.ndarray:
        """Typical magnitude of each state component: D, D, U*, U*, then the effects' own."""
        d, ustar = self.diameter, self.scene.flow["ustar"]
        extra = [e.state_scales() for e in self.effects if e.n_states]
        return np.concatenate([[d, d, ustar, ustar], *extra])

    def absolute_tolerances(self) -> np.ndarray:
        """atol of each state component: integrator.atol times its scale."""
        return self.scene.integrator["atol"] * self.state_scales()

    def config(self, method: str | None = None, rtol: float | None = None, dt: float | None = None,
               h_max: float = math.inf, adaptive: bool | None = None, record_dt: float = 0.0,
               record_steps: bool = False, record_compact: bool = False) -> np.ndarray:
        """Compiled-driver settings from the scene, with optional overrides."""
        integ = self.scene.integrator
        return INTEGRATORS[method or self._compiled_method()].config(
            rtol=integ["rtol"] if rtol is None else rtol, atol=self.absolute_tolerances(),
            scales=self.state_scales(),
            dt=integ["dt"] if dt is None else dt, dt_min=integ["dt_min"], t_max=integ["t_max"],
            y_contact=self.y_contact, h_max=h_max, adaptive=adaptive, max_steps=integ["max_steps"],
            record_dt=record_dt, record_steps=record_steps, record_compact=record_compact)

    def _compiled_method(self) -> str:
        if self.method in SCIPY_METHODS:
            return "dopri5"
        return self.method

    @property
    def has_launch_hooks(self) -> bool:
        """Whether a named effect has a launch kernel (effects/base.py, "Launch hook")."""
        return any(e.launch_kernel is not None for e in self.effects)

    def launch(self, state: np.ndarray, jn: float, jt: float, rng: np.ndarray, flight_s: float) -> None:
        """Run the named effects' launch hooks on ``state`` in place (the program's
        ``launch_effects``): rebound impulse ``jn, jt`` per unit mass (m/s, contact frame of
        effects/base.py), the grain's stream state ``rng`` (uint64[4]), the flight just finished
        ``flight_s`` (s; inf at a fresh start). Nothing happens when no effect has a hook."""
        if self.has_launch_hooks:
            self.compiled().module.launch_effects(state, self.params, float(jn), float(jt), rng, float(flight_s))

    def acceleration(self, state) -> np.ndarray:
        """ds/dt at a state [x, y, u, v, ...] (m/s, m/s^2, ...)."""
        out = np.zeros(self.n_state)
        self.compiled().module.derivative(self.params, 0.0, np.asarray(state, float), out, np.zeros(self.n_state))
        return out

    # --- hops ---------------------------------------------------------------------------
    def hop(self, state=None, record: bool = False, method: str | None = None, rtol: float | None = None,
            dt: float | None = None, h_max: float = math.inf, adaptive: bool | None = None) -> Hop:
        """One hop from ``state`` (default: the initial condition) to the bed contact.

        Each hop is integrated from x = 0 (the error control then does not depend on how far
        downstream the grain is) and shifted back. ``record`` keeps the accepted steps and
        dense-output samples every 0.02 D/U* for a smooth plot (recording does not change
        the steps). A fixed-step hop resolved by fewer than 10 steps is integrated again with
        a step small enough to give it 20.
        """
        state = self.initial_state() if state is None else np.array(state, dtype=float)
        x0 = state[0]
        state[0] = 0.0
        method = method or self.method
        if method in SCIPY_METHODS:
            from .integrators.scipy_backend import scipy_hop
            return scipy_hop(self, state, SCIPY_METHODS[method], rtol=rtol, record=record).shifted(x0)
        record_dt = 0.02 * self.diameter / self.scene.flow["ustar"] if record else 0.0
        cfg = self.config(method, rtol, dt, h_max, adaptive, record_dt=record_dt, record_steps=record)
        module = self.compiled(method).module
        rows = 4096 if record else 0
        work = np.zeros((core.work_rows(self.n_state), self.n_state))
        res = np.zeros(core.N_RESULT_FIXED + self.n_state)
        while True:
            traj = np.zeros((rows, 1 + self.n_state))
            module.hop_refined(self.params, state, cfg, traj, work, res)
            if res[core.R_TRAJ_NEEDED] <= rows or int(res[core.R_STATUS]) != core.OK:
                break
            rows = int(res[core.R_TRAJ_NEEDED])  # the buffer was full: once more, large enough
        self._raise_on_failure(res, method)
        trajectory = traj[: int(res[core.R_NTRAJ])] if record else None
        return hop_from_result(state, res, self.diameter, trajectory).shifted(x0)

    def ensemble(self, states, method: str | None = None, rtol: float | None = None,
                 dt: float | None = None, threads: int = 1) -> np.ndarray:
        """First hops of many grains in one compiled call (``threads`` in parallel); result rows
        as in ``core``."""
        method = method or self._compiled_method()
        numba.set_num_threads(threads)
        return self.compiled(method).module.first_hops(self.params, np.ascontiguousarray(states, dtype=float),
                                                       self.config(method, rtol, dt))

    @staticmethod
    def _raise_on_failure(res, method):
        status = int(res[core.R_STATUS])
        if status != core.OK:
            raise IntegrationError(f"{method} at t = {res[core.R_T]:.4g} s: {status_text(status, method)}")
