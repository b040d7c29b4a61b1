"""Lagrangian model of a single saltating grain near the bed of an open-channel flow."""
from . import effects  # noqa: F401  (registers the effect names the scene validator accepts)
