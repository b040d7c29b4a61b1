"""A scene: grain, fluid, flow, initial condition, effects, bed, integrator — validated once.

The single list of parameters is ``defaults.toml`` beside this module. A case file or
command-line options override it; unknown keys, wrong types, non-finite numbers and
out-of-range values raise :class:`InputError` naming the field and what is allowed.
"""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from .errors import InputError

DEFAULTS_FILE = Path(__file__).with_name("defaults.toml")
# Sections owned by other packages (OpenFOAM, LIGGGHTS, regression): kept raw, validated there.
EXTERNAL_SECTIONS = ("openfoam", "dem", "reference")


def load_defaults() -> dict:
    """The documented defaults as a nested dict (a fresh copy each call)."""
    with open(DEFAULTS_FILE, "rb") as fh:
        return tomllib.load(fh)


def _finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


_INF_ALLOWED = {"bed.mass_ratio"}

# field -> (predicate(value, merged) , allowed-range text)
_RULES = {
    "grain.diameter": (lambda v, s: v > 0, "> 0 m"),
    "grain.density": (lambda v, s: v > s["fluid"]["density"], "> fluid.density (a grain that sinks)"),
    "fluid.density": (lambda v, s: v > 0, "> 0 kg/m^3"),
    "fluid.viscosity": (lambda v, s: v > 0, "> 0 m^2/s"),
    "fluid.gravity": (lambda v, s: v > 0, "> 0 m/s^2"),
    "flow.kind": (lambda v, s: v in ("loglaw", "table", "openfoam"), "one of loglaw, table, openfoam"),
    "flow.ustar": (lambda v, s: v > 0, "> 0 m/s"),
    "flow.kappa": (lambda v, s: 0 < v < 1, "in (0, 1)"),
    "flow.B": (lambda v, s: -5 < v < 30, "in (-5, 30)"),
    "flow.depth": (lambda v, s: v > 2 * s["grain"]["diameter"], "> 2 grain diameters"),
    "flow.slope": (lambda v, s: 0 <= v < 0.2, "in [0, 0.2) rad"),
    "flow.roughness": (lambda v, s: v > 0 and v * math.exp(-s["flow"]["kappa"] * s["flow"]["B"]) < 0.5 * s["flow"]["depth"],
                       "> 0 m, with the log-law origin y0 = k_e exp(-kappa B) below half the depth"),
    "initial.height_D": (lambda v, s: 0 < v * s["grain"]["diameter"] < s["flow"]["depth"],
                         "> 0 and below the water surface (in D)"),
    "initial.u_ustar": (lambda v, s: abs(v) < 100, "|u| < 100 U*"),
    "initial.v_ustar": (lambda v, s: abs(v) < 100, "|v| < 100 U*"),
    "effects.lift.coefficient": (lambda v, s: 0 <= v <= 2, "in [0, 2]"),
    "effects.added_mass.coefficient": (lambda v, s: 0 <= v <= 2, "in [0, 2]"),
    "bed.restitution": (lambda v, s: 0 <= v <= 1, "in [0, 1]"),
    "bed.friction": (lambda v, s: v >= 0, ">= 0"),
    "bed.contact_height_D": (lambda v, s: 0 < v <= 1, "in (0, 1]"),
    "bed.model": (lambda v, s: v in ("flat", "splash"), "one of flat, splash"),
    "bed.friction_model": (lambda v, s: v in ("coulomb", "paper", "coulomb_spin"), "one of coulomb, paper, coulomb_spin"),
    "bed.mass_ratio": (lambda v, s: v > 0, "> 0 (inf allowed)"),
    "bed.alpha_sampling": (lambda v, s: v in ("uniform", "geometric"), "one of uniform, geometric"),
    "bed.on_failure": (lambda v, s: v in ("resample", "deposit"), "one of resample, deposit"),
    "bed.geometry": (lambda v, s: v in ("row", "hex"), "one of row, hex"),
    "integrator.rtol": (lambda v, s: 1e-14 <= v <= 0.1, "in [1e-14, 0.1]"),
    "integrator.atol": (lambda v, s: 0 < v <= 0.1, "in (0, 0.1]"),
    "integrator.dt": (lambda v, s: v > 0, "> 0 s"),
    "integrator.dt_min": (lambda v, s: 0 < v < s["integrator"]["dt"], "in (0, integrator.dt) s"),
    "integrator.t_max": (lambda v, s: v > 0, "> 0 s"),
    "integrator.max_steps": (lambda v, s: v >= 100, "an integer >= 100"),
    "run.hops": (lambda v, s: 1 <= v <= 10_000_000, "an integer in [1, 1e7]"),
    "run.seed": (lambda v, s: v >= 0, "an integer >= 0"),
}


def _merge(base: dict, override: dict, prefix: str) -> None:
    """Merge ``override`` into ``base`` in place; keys and types must exist in ``base``."""
    for key, value in override.items():
        name = f"{prefix}{key}"
        if key not in base:
            valid = ", ".join(sorted(base))
            raise InputError(name, f"unknown key (valid keys here: {valid})")
        default = base[key]
        if isinstance(default, dict):
            if not isinstance(value, dict):
                raise InputError(name, "must be a table")
            _merge(default, value, name + ".")
            continue
        if isinstance(default, bool) or isinstance(default, str):
            ok = type(value) is type(default)
        elif isinstance(default, int):
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif isinstance(default, float):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            value = float(value) if ok else value
        elif isinstance(default, list):
            ok = isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)
            value = list(value) if ok else value
        else:
            ok = True
        if not ok:
            raise InputError(name, f"must be of type {type(default).__name__}, got {value!r}")
        if isinstance(value, float) and not math.isfinite(value) and not (name in _INF_ALLOWED and value == math.inf):
            raise InputError(name, f"must be a finite number, got {value!r}")
        base[key] = value


def _check_rules(merged: dict) -> None:
    for name, (predicate, allowed) in _RULES.items():
        section, *rest = name.split(".")
        value = merged[section]
        for part in rest:
            value = value[part]
        if (isinstance(value, (int, float)) and not isinstance(value, bool) and not _finite(value)
                and not (name in _INF_ALLOWED and value == math.inf)):
            raise InputError(name, f"must be a finite number, got {value!r}")
        if not predicate(value, merged):
            raise InputError(name, f"must be {allowed}, got {value!r}")


@dataclass(frozen=True)
class Scene:
    """A validated scene. Sections are read-only mappings; SI units (see ``defaults.toml``)."""

    grain: MappingProxyType
    fluid: MappingProxyType
    flow: MappingProxyType
    initial: MappingProxyType
    effects: MappingProxyType
    bed: MappingProxyType
    integrator: MappingProxyType
    run: MappingProxyType
    external: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    source: str | None = None

    @property
    def effect_names(self) -> tuple[str, ...]:
        """The effects this scene names, in the given order."""
        return tuple(self.effects["names"])

    def effect_options(self, name: str) -> dict:
        """The options table of one effect (empty if it has none)."""
        return dict(self.effects.get(name, {}))

    def to_dict(self) -> dict:
        """Plain nested dict of every parameter (for summaries and provenance)."""
        def plain(m):
            return {k: plain(v) if isinstance(v, (dict, MappingProxyType)) else v for k, v in m.items()}
        out = {name: plain(getattr(self, name)) for name in
               ("grain", "fluid", "flow", "initial", "effects", "bed", "integrator", "run")}
        out.update(plain(self.external))
        return out

    def replace(self, overrides: dict) -> "Scene":
        """A new scene with nested ``overrides`` applied and validated again."""
        return scene_from_dict(_deep_update(self.to_dict(), overrides), source=self.source)


def _freeze(d):
    return MappingProxyType({k: _freeze(v) if isinstance(v, dict) else
                             (tuple(v) if isinstance(v, list) else v) for k, v in d.items()})


def _deep_update(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_update(out[k], v)
        else:
            out[k] = v
    return out


# Hook through which the effects registry validates effect names and options.
_effect_names_validator = None


def set_effect_names_validator(func) -> None:
    """Register ``func(names, merged_dict)`` that raises InputError for unknown effects or options."""
    global _effect_names_validator
    _effect_names_validator = func


def scene_from_dict(data: dict, source: str | None = None) -> Scene:
    """Validate ``data`` (nested dict as in a case file) over the defaults; return a Scene."""
    if not isinstance(data, dict):
        raise InputError("case", "must be a table of sections")
    merged = load_defaults()
    external = {}
    rest = {}
    for key, value in data.items():
        if key in EXTERNAL_SECTIONS:
            if not isinstance(value, dict):
                raise InputError(key, "must be a table")
            external[key] = value
        else:
            rest[key] = value
    _merge(merged, rest, "")
    _check_rules(merged)
    if _effect_names_validator is not None:
        _effect_names_validator(merged["effects"]["names"], merged)
    if merged["flow"]["kind"] == "table" and not merged["flow"]["table"]:
        raise InputError("flow.table", "flow.kind = 'table' needs the path of a y_m,U_m_s CSV file")
    if merged["flow"]["kind"] == "openfoam" and not merged["flow"]["openfoam_case"]:
        raise InputError("flow.openfoam_case", "flow.kind = 'openfoam' needs the OpenFOAM case directory")
    sections = {k: _freeze(merged[k]) for k in
                ("grain", "fluid", "flow", "initial", "effects", "bed", "integrator", "run")}
    return Scene(**sections, external=_freeze(external), source=source)


def load_case(path: str | Path) -> Scene:
    """Read and validate ``case.toml`` (a file, or a directory holding one)."""
    path = Path(path)
    if path.is_dir():
        path = path / "case.toml"
    if not path.is_file():
        raise InputError("case", f"no case file at {path}")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(str(path), f"not valid TOML: {exc}") from None
    return scene_from_dict(data, source=str(path))


def default_scene() -> Scene:
    """The documented defaults as a scene (Lee & Hsu Run 4 with the seed's effects)."""
    return scene_from_dict({})
