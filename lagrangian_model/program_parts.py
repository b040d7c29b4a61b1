"""Functions compiled into every scene's program, and the names such functions share.

A function marked ``@per_program`` is not compiled where it is written. Its source is copied
into each generated program module (:mod:`lagrangian_model.program`), where it is compiled
with ``cache=True``. There the names below are that program's own:

    N_STATE                     length of the integrated state: 4 + the named effects' n_states
    N_SWITCH                    number of switching functions (rhs_builder, "switching functions")
    switches(t, s, p, g)        the scene's switching functions into g (rhs_builder)
    N_HEIGHT_SWITCHES           the first switching functions, each a function of the centre height alone
    height_switch(k, y, p)      switching function k < N_HEIGHT_SWITCHES at centre height y
    effect_switches(t, s, p, g) the effects' switching functions (from N_HEIGHT_SWITCHES on) into g
    split(t, s, p)              the scene's forces, in split form (rhs_builder)
    state_rates(t, s, p, a, b)  the effects' own state components (rhs_builder)
    launch_effects(s, p, jn, jt, rng, flight_s)   the effects' launch hooks (rhs_builder)
    bed_rebound(bp, vx, vy, rng) the named bed model's kernel (beds/base.py)
    derivative, error_norm, drive_hop, ...           per-program parts of integrators.core
    start, step, dense          the chosen integrator's kernels
    dense_one                   its dense output of one component: dense_one(s, f, work, h, theta, i)

Passing compiled functions as arguments would make numba unable to cache the callers on disk;
copying the source makes every call a plain call to a module global, which numba caches. Here
the names are placeholders, so the modules holding per-program functions read, import and
lint as ordinary Python; they must never be called from here.
"""
from __future__ import annotations

N_STATE = 4  # placeholder; each program defines its own
N_SWITCH = 0  # placeholder; each program defines its own
N_HEIGHT_SWITCHES = 0  # placeholder; each program defines its own


def per_program(func=None, *, inline: bool = False, parallel: bool = False):
    """Mark ``func`` for copying into every program (``inline``: numba ``inline="always"``;
    ``parallel``: compiled with ``parallel=True``, for ``numba.prange`` loops)."""
    def mark(f):
        f.per_program = {"inline": inline, "parallel": parallel}
        return f
    return mark(func) if func is not None else mark


def _placeholder(name: str):
    def call(*_args):
        raise RuntimeError(f"{name} exists only inside a generated program (lagrangian_model.program)")
    call.__name__ = name
    return call


split = _placeholder("split")
state_rates = _placeholder("state_rates")
launch_effects = _placeholder("launch_effects")
bed_rebound = _placeholder("bed_rebound")
switches = _placeholder("switches")
height_switch = _placeholder("height_switch")
effect_switches = _placeholder("effect_switches")
start = _placeholder("start")
step = _placeholder("step")
dense = _placeholder("dense")
dense_one = _placeholder("dense_one")
