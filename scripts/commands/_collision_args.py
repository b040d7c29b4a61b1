"""Argument checks shared by the ``splash`` and ``impulse`` commands (degrees only here)."""
from __future__ import annotations

import math

from lagrangian_model.errors import InputError


def restitution(value: float) -> float:
    """e in [0, 1] or InputError."""
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise InputError("e", f"restitution must be in [0, 1], got {value}")
    return value


def friction(value: float) -> float:
    """f >= 0 (finite) or InputError."""
    if not (math.isfinite(value) and value >= 0.0):
        raise InputError("f", f"friction coefficient must be >= 0, got {value}")
    return value


def positive(field: str, value: float, allow_inf: bool = False) -> float:
    """value > 0 (finite unless allow_inf) or InputError naming ``field``."""
    if math.isnan(value) or value <= 0.0 or (math.isinf(value) and not allow_inf):
        raise InputError(field, f"must be > 0{' (inf allowed)' if allow_inf else ''}, got {value}")
    return value


def vector(field: str, text: str) -> tuple[float, float]:
    """Parse 'UX,UY' into two finite floats or raise InputError."""
    parts = text.split(",")
    try:
        ux, uy = (float(p) for p in parts)
    except ValueError:
        raise InputError(field, f"expected two numbers 'UX,UY' (m/s), got {text!r}") from None
    if not (math.isfinite(ux) and math.isfinite(uy)):
        raise InputError(field, f"components must be finite, got {text!r}")
    return ux, uy


def json_number(value: float):
    """A float for JSON: infinity becomes the string "inf" (JSON has no infinity)."""
    return "inf" if math.isinf(value) else value
