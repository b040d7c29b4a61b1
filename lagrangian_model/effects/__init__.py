"""Registry of effects by name. A scene names effects; only those are built and compiled."""
from __future__ import annotations

from ..errors import InputError
from ..scene import set_effect_names_validator
from .added_mass import AddedMass
from .drag import Drag
from .fluid_acceleration import FluidAcceleration
from .gravity import Gravity
from .lift import Lift
from .particle_collisions import ParticleCollisions

EFFECTS = {cls.name: cls for cls in (Drag, Lift, AddedMass, Gravity, FluidAcceleration, ParticleCollisions)}


def register(cls) -> None:
    """Add an effect class to the registry (its ``name`` is the key)."""
    EFFECTS[cls.name] = cls


def validate_effect_names(names, merged=None) -> None:
    """Raise InputError unless the names are registered, none repeats and at least one is given;
    with the merged scene dict, also every effect's options table, named or not."""
    if not names:
        raise InputError("effects.names", f"name at least one effect (valid: {', '.join(sorted(EFFECTS))})")
    for name in names:
        if name not in EFFECTS:
            raise InputError("effects.names", f"unknown effect {name!r} (valid: {', '.join(sorted(EFFECTS))})")
    if len(set(names)) != len(names):
        raise InputError("effects.names", f"an effect is named twice: {list(names)}")
    if merged is not None:
        for name, cls in EFFECTS.items():
            if hasattr(cls, "check_options"):
                cls.check_options(merged["effects"].get(name, {}))


def build_effects(scene) -> list:
    """The effect objects a scene names, in its order."""
    validate_effect_names(scene.effect_names)
    return [EFFECTS[name](scene) for name in scene.effect_names]


set_effect_names_validator(validate_effect_names)
