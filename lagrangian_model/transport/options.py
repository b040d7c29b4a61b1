"""``[transport]``: the Shields numbers, closure, coupling and ensemble sizes of ``saltation transport``."""
from __future__ import annotations

from pydantic import Field

from ..errors import InputError
from ..options import Options, choice, integer, number

CLOSURES = ("momentum", "entrainment_deposition")   # closures.py: what fixes the moving grains


class TransportOptions(Options):
    """``[transport]`` (each field: range, unit)."""

    shields_ratio_min: number(0.01, 100.0, low_open=True,
                              description="lowest Shields number, in units of the case's theta_c") = 1.2
    shields_max: number(0.0, 10.0, low_open=True, description="highest Shields number") = 0.5
    points: integer(1, 100, description="Shields numbers, geometrically spaced") = 5
    ustar: list[number(1e-6, 10.0, unit="m/s")] = Field(default=None, min_length=1, max_length=100)
    closure: choice(CLOSURES, "what fixes the number of moving grains") = "momentum"
    coupling: bool = True
    solid_fraction: bool = False   # coupled: the moving grains' volume fraction phi(y) passed to the column too
    hops: integer(1, 100_000, description="hops per grain after the first") = 40
    grains: integer(2, 10_000, description="grains of the ensemble") = 16
    sampled_grains: integer(2, 1000, description="grains whose flights are recorded (force profile)") = 6
    cells: integer(8, 2000, description="cells of the fluid column") = 80
    max_iterations: integer(1, 100, description="fixed-point iterations of the coupling") = 20
    tolerance: number(1e-8, 0.5, low_open=True, description="relative change of U(y) and n_m that ends them") = 1e-3
    relaxation: number(0.0, 1.0, low_open=True, description="under-relaxation of the grains' force (1: none)") = 0.5

    def check(self, case) -> None:
        """Ustar list increasing; no range keys alongside it."""
        if self.ustar is not None:
            if any(b <= a for a, b in zip(self.ustar, self.ustar[1:])):
                raise InputError("transport.ustar", f"must be strictly increasing, got {list(self.ustar)}")
            for key in ("shields_ratio_min", "shields_max", "points"):
                if key in self.model_fields_set:
                    raise InputError(f"transport.{key}", "give transport.ustar or a Shields range, not both")


def transport_options(scene) -> TransportOptions:
    """The scene's ``[transport]`` table, or its defaults where the case has none. Refused unless
    the flow is a log law: each Shields number of the curve is a U* of that law, and a table or
    OpenFOAM profile is a flow at one U* only."""
    kind = scene.flow.get("kind", "loglaw")
    if kind != "loglaw":
        raise InputError("flow.kind", f"bed-load transport needs kind = \"loglaw\" (each Shields number sets "
                                      f"U* of the log law; a {kind} profile is one flow at one U*), got {kind!r}")
    return scene.case.transport or TransportOptions()
