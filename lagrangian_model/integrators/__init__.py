"""Integrators behind one interface: compiled hop driver + per-method start/step/dense.

``INTEGRATORS`` maps a name to an :class:`Integrator`; each declares its order and whether
it adapts its step. The scipy backend (``scipy_rk45``, ``scipy_lsoda``) lives in
``scipy_backend`` and is the trusted reference for tests and benchmarks.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from . import core
from .dopri5 import dopri5_dense, dopri5_start, dopri5_step
from .exponential import exponential_dense, exponential_start, exponential_step
from .rk4 import rk4_dense, rk4_start, rk4_step


@dataclass(frozen=True)
class Integrator:
    """A compiled method: its kernels, order (of the propagated solution) and step control."""

    name: str
    order: int
    adaptive: bool
    start: object
    step: object
    dense: object
    error_order: int  # order of the embedded error estimate's leading term minus one

    def config(self, rtol: float, atol_pos: float, atol_vel: float, dt: float, dt_min: float,
               t_max: float, y_contact: float, h_max: float = np.inf, adaptive: bool | None = None,
               max_steps: int = 1_000_000) -> np.ndarray:
        """The cfg array of the compiled driver (see ``core``); SI units."""
        cfg = np.zeros(core.N_CFG)
        cfg[core.RTOL], cfg[core.ATOL_POS], cfg[core.ATOL_VEL] = rtol, atol_pos, atol_vel
        cfg[core.DT], cfg[core.DT_MIN], cfg[core.T_MAX] = dt, dt_min, t_max
        cfg[core.Y_CONTACT], cfg[core.H_MAX] = y_contact, h_max
        cfg[core.ERR_EXPONENT] = 1.0 / (self.error_order + 1)
        cfg[core.ADAPTIVE] = float(self.adaptive if adaptive is None else adaptive)
        cfg[core.MAX_STEPS] = max_steps
        return cfg

    def hop(self, split, p, s0, cfg, traj_rows: int = 0):
        """One hop from s0; returns (result row, trajectory array rows t,x,y,u,v)."""
        traj = np.zeros((traj_rows, 5))
        res = _bound(self, split, "hop")(p, np.asarray(s0, float), cfg, traj)
        return res, traj[: int(res[core.R_NTRAJ])]

    def ensemble(self, split, p, states, cfg) -> np.ndarray:
        """First hops of many grains in one compiled call: one result row per state."""
        return _bound(self, split, "ensemble")(p, np.ascontiguousarray(states, dtype=float), cfg)


_BOUND: dict = {}


def _bound(integrator: Integrator, split, kind: str):
    """The driver with this method's kernels and this right-hand side bound in, compiled once.

    Calling a compiled function with compiled functions as arguments costs ~20 us of
    dispatch per call; bound in as constants, a call takes only arrays.
    """
    key = (integrator.name, split, kind)
    func = _BOUND.get(key)
    if func is None:
        start, step, dense = integrator.start, integrator.step, integrator.dense
        if kind == "hop":
            def bound(p, s0, cfg, traj):
                return core.drive_hop(start, step, dense, split, p, s0, cfg, traj)
        else:
            def bound(p, states, cfg):
                return core.drive_ensemble(start, step, dense, split, p, states, cfg)
        func = _BOUND[key] = numba.njit(error_model="numpy")(bound)
    return func


INTEGRATORS = {
    "rk4": Integrator("rk4", 4, False, rk4_start, rk4_step, rk4_dense, 4),
    "dopri5": Integrator("dopri5", 5, True, dopri5_start, dopri5_step, dopri5_dense, 4),
    "exponential": Integrator("exponential", 2, True, exponential_start, exponential_step, exponential_dense, 1),
}
SCIPY_METHODS = {"scipy_rk45": "RK45", "scipy_lsoda": "LSODA"}
