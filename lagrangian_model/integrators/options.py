"""``[integrator]``: the options every integrator reads, with their physical ranges.

The method names come from the registry (``INTEGRATORS`` and ``SCIPY_METHODS`` in this
package): :func:`integrator_options` builds the table's model for the registry as it is, so a
new integrator is selectable as soon as it is registered (also one registered at run time).
"""
from __future__ import annotations

import functools

from ..errors import InputError
from ..options import Options, choice, integer, number
from . import INTEGRATORS, SCIPY_METHODS


@functools.lru_cache(maxsize=None)
def _options_model(methods: tuple) -> type:
    class IntegratorOptions(Options):
        """``[integrator]`` (SI; ``atol`` as a fraction of D for positions and of U* for velocities)."""

        method: choice(methods) = "dopri5"
        rtol: number(1e-14, 0.1, description="relative tolerance (adaptive methods); given, it wins over accuracy") = 1.0e-8
        accuracy: number(0.0, 10.0, low_open=True,
                         description="target integration error of the mean hop length, in standard errors of the "
                                     "ensemble's mean (integrators/accuracy.py)") = 0.1
        atol: number(0.0, 0.1, low_open=True, description="absolute tolerance, fraction of D and U*") = 1.0e-10
        dt: number(1e-10, 0.1, unit="s", description="step of rk4, first step of adaptive methods") = 1.0e-4
        dt_min: number(0.0, 0.1, unit="s", low_open=True, description="smallest adaptive step") = 1.0e-12
        t_max: number(0.0, 1000.0, unit="s", low_open=True, description="longest hop") = 10.0
        max_steps: integer(100, 1_000_000_000, description="steps per hop before it is a failure") = 1_000_000

        def check(self, case) -> None:
            """dt_min below dt."""
            if not self.dt_min < self.dt:
                raise InputError("integrator.dt_min",
                                 f"must be below integrator.dt = {self.dt:g} s, got {self.dt_min:g}")

    return IntegratorOptions


def integrator_options() -> type:
    """The ``[integrator]`` options model of the current registry (one model per registry)."""
    return _options_model((*INTEGRATORS, *SCIPY_METHODS))
