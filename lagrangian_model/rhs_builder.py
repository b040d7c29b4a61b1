"""The right-hand side for exactly the effects a scene names: parameter layout and source.

The parameter array is [1/m_eff (m^3/kg: the inverse effective mass per grain volume, added mass
included), V (m^3: the grain volume), the profile's block, the effects' blocks...].

The generated function ``split(t, s, p) -> (ax, ay, beta, uf)`` returns the explicit
acceleration (m/s^2), the implicit relaxation rate beta = Sp / m_eff (1/s) and the streamwise
fluid velocity at the grain centre (m/s), so that

    du/dt = ax + beta (uf - u),   dv/dt = ay + beta (vf - v).

The bed-normal fluid velocity ``vf`` (m/s) is 0 unless a named effect has a
``velocity_kernel`` (a fluid velocity fluctuation, effects/base.py); then ``beta vf`` is added
to ``ay`` inside ``split`` (``ay`` returned is ``(Su_y + Sp vf) / m_eff``), so the integrators,
which compute ``ay - beta v``, need not know ``vf``. Without a velocity kernel ``vf = 0.0`` is a
constant of the generated source and the term is not generated at all.

``state_rates(t, s, p, a, b)`` fills, for the components the effects own (index >= 4),
ds_i/dt = a_i - b_i s_i (see effects/base.py). ``launch_effects(s, p, jn, jt, rng, flight_s)``
calls the named effects' launch kernels at a launch (effects/base.py, "Launch hook"); with
none named it is an empty function.

``forces(t, s, p, out)`` writes the force on the grain (N) of each named effect with a force
kernel into the rows of ``out`` (``FORCE_EFFECTS`` names them, in scene order): streamwise and
bed-normal, ``(Su + Sp (u_f - u_p)) V`` from the same kernels, fluid velocity and combination as
``split``, so that their sum divided by the effective mass m_eff V is the right-hand side's
acceleration. Added mass is no force here: it enters as effective mass (the ``C_m rho`` in m_eff).

The source calls one kernel per named effect and nothing else: an effect that is not named has
no code, no branch and no memory in the hot loop. The source becomes part of the scene's
compiled program (program.py).
"""
from __future__ import annotations

import numpy as np

from .errors import InputError

_SPLIT = '''\
@numba.njit(cache=CACHE, inline="always", error_model="numpy")
def split(t, s, p):
{fluid}    ax = 0.0
    ay = 0.0
    sp = 0.0
{calls}
    inv_mass = p[{inv_mass}]
    return ax * inv_mass, {ay} * inv_mass, sp * inv_mass, uf


@numba.njit(cache=CACHE, inline="always", error_model="numpy")
def state_rates(t, s, p, a, b):
{state_calls}

@numba.njit(cache=CACHE, inline="always", error_model="numpy")
def launch_effects(s, p, jn, jt, rng, flight_s):
{launch_calls}

FORCE_EFFECTS = {force_names}


@numba.njit(cache=CACHE, error_model="numpy")
def forces(t, s, p, out):
{fluid}    volume = p[{grain_volume}]
{force_calls}
'''
_FLUID = '''\
    pprof = p[{prof_lo}:{prof_hi}]
    uf, dudy = prof(s[1], pprof)
    vf = 0.0
'''
_VELOCITY_CALL = '''\
    du, dv = vk{i}(prof, pprof, t, s, p, {offset}, {state})
    uf += du
    vf += dv
'''
_CALL = '''\
    fx, fy, c = k{i}(prof, pprof, t, s, uf, vf, dudy, p, {offset}{state})
    ax += fx
    ay += fy
    sp += c
'''
_STATE_CALL = '''\
    sk{i}(prof, pprof, t, s, uf, vf, dudy, p, {offset}, {state}, a, b)
'''
_LAUNCH_CALL = '''\
    lk{i}(s, {state}, p, {offset}, jn, jt, rng, flight_s)
'''
_FORCE_CALL = '''\
    fx, fy, c = k{i}(prof, pprof, t, s, uf, vf, dudy, p, {offset}{state})
    out[{row}, 0] = (fx + c * (uf - s[2])) * volume
    out[{row}, 1] = (fy + c * (vf - s[3])) * volume
'''
INV_MASS, GRAIN_VOLUME = 0, 1   # the first entries of the parameter array


def layout(effects, profile, inv_mass: float, grain_volume: float) -> tuple[np.ndarray, list[int], tuple[int, int]]:
    """Parameter array [1/m_eff (m^3/kg), V (m^3), profile block, effect blocks...], effect offsets,
    profile slice.

    Each effect's block must have one entry per name in its ``parameter_names`` (InputError
    naming ``effects.<name>`` otherwise: the kernels read their parameters by those names)."""
    blocks = [np.array([inv_mass, grain_volume]), profile.params]
    prof_slice = (2, 2 + len(profile.params))
    offsets = []
    pos = prof_slice[1]
    for eff in effects:
        block = np.asarray(eff.parameters(), dtype=np.float64)
        names = tuple(eff.parameter_names)
        if block.shape != (len(names),):
            raise InputError(f"effects.{eff.name}", f"parameters() gives {block.size} values but parameter_names "
                                                    f"names {len(names)} {names}")
        offsets.append(pos)
        blocks.append(block)
        pos += len(block)
    return np.concatenate(blocks).astype(np.float64), offsets, prof_slice


def state_offsets(effects) -> list[int]:
    """Index of each effect's first own state component (after [x, y, u, v], in scene order)."""
    out, pos = [], 4
    for eff in effects:
        out.append(pos)
        pos += eff.n_states
    return out


def _bind(lines: list[str], kernel, alias: str) -> None:
    lines.append(f"from {kernel.__module__} import {kernel.__name__} as {alias}")


def rhs_imports(effects, profile) -> str:
    """Import lines binding the profile kernel ``prof`` and each effect's kernels: force ``k<i>``,
    state ``sk<i>``, velocity ``vk<i>`` and launch ``lk<i>``."""
    lines = []
    _bind(lines, type(profile).kernel, "prof")
    for i, e in enumerate(effects):
        cls = type(e)
        if cls.variant_option:
            lines.append(f"from {cls.__module__} import {cls.__name__} as _E{i}")
            lines.append(f"k{i} = _E{i}.kernel_for({e.variant()!r})")
        elif e.kernel is not None:
            _bind(lines, e.kernel, f"k{i}")
        if e.n_states:
            _bind(lines, cls.state_kernel, f"sk{i}")
        if e.velocity_kernel is not None:
            _bind(lines, e.velocity_kernel, f"vk{i}")
        if e.launch_kernel is not None:
            _bind(lines, e.launch_kernel, f"lk{i}")
    return "\n".join(lines)


def rhs_source(effects, offsets, prof_slice) -> str:
    """Source of ``split``, ``state_rates``, ``launch_effects`` and ``forces`` for these effects
    (names bound by ``rhs_imports``)."""
    starts = state_offsets(effects)
    fluid = _FLUID.format(prof_lo=prof_slice[0], prof_hi=prof_slice[1]) + "".join(
        _VELOCITY_CALL.format(i=i, offset=offsets[i], state=starts[i])
        for i, e in enumerate(effects) if e.velocity_kernel is not None)
    has_velocity = any(e.velocity_kernel is not None for e in effects)
    calls = "".join(_CALL.format(i=i, offset=offsets[i], state=f", {starts[i]}" if e.n_states else "")
                    for i, e in enumerate(effects) if e.kernel is not None)
    stateful = [i for i, e in enumerate(effects) if e.n_states]
    state_calls = (fluid + "".join(_STATE_CALL.format(i=i, offset=offsets[i], state=starts[i]) for i in stateful)
                   if stateful else "    return\n")
    launching = [i for i, e in enumerate(effects) if e.launch_kernel is not None]
    launch_calls = ("".join(_LAUNCH_CALL.format(i=i, offset=offsets[i], state=starts[i]) for i in launching)
                    if launching else "    return\n")
    forcing = [i for i, e in enumerate(effects) if e.kernel is not None]
    force_calls = "".join(_FORCE_CALL.format(i=i, offset=offsets[i], state=f", {starts[i]}" if effects[i].n_states else "",
                                             row=row) for row, i in enumerate(forcing))
    return _SPLIT.format(fluid=fluid, calls=calls, ay="(ay + sp * vf)" if has_velocity else "ay",
                         state_calls=state_calls, launch_calls=launch_calls, force_calls=force_calls,
                         force_names=repr(tuple(effects[i].name for i in forcing)), inv_mass=INV_MASS,
                         grain_volume=GRAIN_VOLUME)


# ---------------------------------------------------------------- switching functions
_SWITCHES = '''\
N_KINKS = {n_kinks}
N_SWITCH = {n_switch}
N_HEIGHT_SWITCHES = {n_height}


@numba.njit(cache=CACHE, inline="always", error_model="numpy")
def height_switch(k, y, p):
{height_body}

@numba.njit(cache=CACHE, inline="always", error_model="numpy")
def effect_switches(t, s, p, g):
{effect_body}

@numba.njit(cache=CACHE, error_model="numpy")
def switches(t, s, p, g):
    for k in range(N_HEIGHT_SWITCHES):
        g[k] = height_switch(k, s[1], p)
    effect_switches(t, s, p, g)
'''


def sample_offsets(effects, offsets) -> list[str]:
    """Source text of each height, relative to the centre, at which a force samples the profile:
    "" (the centre) and one ``" + factor * p[index]"`` per effect's ``profile_samples`` entry."""
    out = [""]
    for eff, k in zip(effects, offsets):
        names = tuple(eff.parameter_names)
        for name, factor in eff.profile_samples:
            if name not in names:
                raise InputError(f"effects.{eff.name}", f"profile_samples names {name!r}, not one of its "
                                                        f"parameter_names {names}")
            out.append(f" + {float(factor)!r} * p[{k + names.index(name)}]")
    return out


def switch_imports(effects, profile) -> str:
    """Import lines binding the profile's kink heights ``kink`` and each effect's switching
    kernel ``sw<i>`` (effects/base.py, "Switching functions")."""
    lines = []
    if profile.n_kinks:
        _bind(lines, type(profile).kink_kernel, "kink")
    for i, e in enumerate(effects):
        if e.n_switches:
            _bind(lines, e.switch_kernel, f"sw{i}")
    return "\n".join(lines)


def switch_source(effects, profile, offsets, prof_slice) -> str:
    """Source of the switching functions, ``N_SWITCH`` of them in all: first the profile's kinks
    at every sampled height (centre first; ``N_HEIGHT_SWITCHES`` of them, each a function of the
    centre height alone: ``height_switch(k, y, p)``), then the effects' own
    (``effect_switches(t, s, p, g)`` fills those entries of g); ``switches(t, s, p, g)`` fills
    all. A root finder on one switching function evaluates only that one."""
    heights = sample_offsets(effects, offsets)
    n = len(heights)
    height_body = "    return 0.0\n"
    if profile.n_kinks:
        height_body = (f"    yk = kink(k // {n}, p[{prof_slice[0]}:{prof_slice[1]}])\n    j = k % {n}\n"
                       + "".join(f"    if j == {j}:\n        return y{o} - yk\n" for j, o in enumerate(heights[:-1]))
                       + f"    return y{heights[-1]} - yk\n")
    m = profile.n_kinks * n
    n_height = m
    effect_body = ""
    own = [(i, e) for i, e in enumerate(effects) if e.n_switches]
    if own:
        starts = state_offsets(effects)
        effect_body += _FLUID.format(prof_lo=prof_slice[0], prof_hi=prof_slice[1]) + "".join(
            _VELOCITY_CALL.format(i=i, offset=offsets[i], state=starts[i])
            for i, e in enumerate(effects) if e.velocity_kernel is not None)
        for i, e in own:
            effect_body += f"    sw{i}(prof, pprof, t, s, uf, vf, dudy, p, {offsets[i]}, g, {m})\n"
            m += e.n_switches
    return _SWITCHES.format(n_kinks=profile.n_kinks, n_switch=m, n_height=n_height, height_body=height_body,
                            effect_body=effect_body or "    return\n")
