"""The case schema: one typed, strict model per table of ``case.toml``.

Tables: ``[grain]``, ``[fluid]``, ``[flow]`` (``kind`` = loglaw | table | openfoam), ``[initial]``,
``[effects]`` (``names`` and one sub-table per registered effect, each effect's own options
model), ``[bed]`` (``model`` picks the bed model's options), ``[integrator]``, ``[threshold]``,
``[run]``, ``[reference]``, and the solver tables ``[openfoam]`` and ``[dem]``. The solver
tables' models belong to the packages that run the solvers (``scripts.openfoam.config``,
``dem_validation.config``), which pass them to :func:`case_model`; without them those tables
are only checked to be tables. Likewise the workflow (``scripts.workflow.steps``) passes its
:class:`StepNames` to :func:`validate_case`: the steps ``run.steps`` may name, the tables they
need and the quantities a ``[reference]`` may name; without it those are only checked to be
names. ``defaults.toml`` is generated from this schema, each key with its unit, range or choices
and a note on its source (``python -m scripts.defaults_file``; a test holds the two equal).

Validation has two stages: field types and ranges (pydantic), then each table's ``check(case)``
for rules that relate fields or tables. Both raise one :class:`InputError` naming the key.
"""
from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, PrivateAttr, create_model

from .beds import BED_MODELS
from .effects import EFFECTS
from .errors import InputError
from .integrators.options import integrator_options
from .options import Options, choice, integer, nearest, number, show, tagged, text, unknown_choice
from .profiles import log_law_origin
from .threshold import CRITERIA
from .transport.options import TransportOptions

DEFAULT_STEPS = ("flow", "model", "compare")
# pairs of keys of which a table gives at most one (an override of one replaces the other)
ALTERNATIVES = {"flow": ("roughness", "roughness_D", "roughness_ke", "roughness_ke_D")}
# roughness conventions: (keys, name in words, the B that pairs with them)
NIKURADSE = (("roughness", "roughness_D"), "Nikuradse's equivalent sand roughness k_s", 8.5)
SEED_KE = (("roughness_ke", "roughness_ke_D"), "the seed's effective roughness k_e", 5.3)
Y0_MARGIN = 0.25   # the log-law origin must lie below this fraction of D (D/2 well above y0)


class Grain(Options):
    """``[grain]``."""

    diameter: number(1e-6, 0.3, unit="m", description="grain diameter D") = 2.47e-3
    density: number(10.0, 25000.0, unit="kg/m^3", description="grain density rho_s") = 2640.0

    def check(self, case) -> None:
        """A grain that sinks."""
        if not self.density > case.fluid.density:
            raise InputError("grain.density", f"must be above fluid.density = {case.fluid.density:g} kg/m^3 "
                                              f"(a grain that sinks), got {self.density:g}")


class Fluid(Options):
    """``[fluid]``."""

    density: number(0.1, 3000.0, unit="kg/m^3", description="fluid density rho") = 1000.0
    viscosity: number(1e-8, 1.0, unit="m^2/s", description="kinematic viscosity nu") = 1.0e-6
    gravity: number(0.1, 100.0, unit="m/s^2", description="gravitational acceleration g") = 9.81


class FlowBase(Options):
    """``[flow]`` keys of every flow kind."""

    ustar: number(1e-12, 10.0, unit="m/s", description="friction velocity U* (1e-12: still water)") = 0.075
    roughness: number(1e-6, 1.0, unit="m", description="Nikuradse roughness k_s (absolute); or roughness_D") = None
    roughness_D: number(0.01, 100.0, unit="D", description="Nikuradse roughness k_s in grain diameters") = 1.0
    roughness_ke: number(1e-6, 1.0, unit="m", description="the seed's effective roughness k_e (absolute)") = None
    roughness_ke_D: number(0.01, 100.0, unit="D", description="the seed's effective roughness k_e in D") = None
    kappa: number(0.0, 1.0, low_open=True, high_open=True, description="von Karman constant") = 0.41
    B: number(-5.0, 30.0, low_open=True, high_open=True,
              description="log-law constant (not given: 8.5 with k_s, 5.3 with k_e)") = 8.5
    depth: number(0.0, 1000.0, low_open=True, unit="m", description="water depth H") = 0.0464
    slope: number(0.0, 0.2, high_open=True, unit="rad", description="bed slope angle") = 0.0

    def _given_roughness(self) -> list[str]:
        return [key for key in ALTERNATIVES["flow"] if key in self.model_fields_set and getattr(self, key) is not None]

    def roughness_key(self) -> str:
        """The roughness key the case gives (``flow.roughness_D`` when none)."""
        return "flow." + (self._given_roughness() or ["roughness_D"])[0]

    def convention(self) -> tuple:
        """NIKURADSE or SEED_KE: (keys, name, B) of the roughness convention the case uses."""
        return SEED_KE if self.roughness_key()[5:] in SEED_KE[0] else NIKURADSE

    def log_law_B(self) -> float:
        """B as given, or the convention's own: 8.5 with Nikuradse's k_s, 5.3 with the seed's k_e."""
        return self.B if "B" in self.model_fields_set else self.convention()[2]

    def k(self, diameter: float) -> float:
        """The roughness k in m (absolute, or the _D key times the grain diameter)."""
        key = self.roughness_key()[5:]
        value = getattr(self, key)
        return value * diameter if key.endswith("_D") else value

    def y0(self, diameter: float) -> float:
        """The log-law origin y0 = k exp(-kappa B), m."""
        return log_law_origin(self.k(diameter), self.kappa, self.log_law_B())

    def convention_text(self, diameter: float) -> str:
        """The roughness convention in words, with k/D, B and y0/D."""
        name, b = self.convention()[1], self.log_law_B()
        return f"{name} = {self.k(diameter) / diameter:.4g} D with B = {b:g} (y0 = {self.y0(diameter) / diameter:.3g} D)"

    def check(self, case) -> None:
        """One roughness key and a B that is not the other convention's; depth, k and y0
        consistent with the grain."""
        d = case.grain.diameter
        given = self._given_roughness()
        if len(given) > 1:
            raise InputError(f"flow.{given[0]}", f"give one roughness, not {' and '.join('flow.' + g for g in given)}")
        keys, name, b_own = self.convention()
        other = SEED_KE if keys is NIKURADSE[0] else NIKURADSE
        if "B" in self.model_fields_set and self.B == other[2]:
            raise InputError("flow.B", f"B = {self.B:g} pairs with {other[1]} (flow.{other[0][1]}), not with {name} "
                                       f"(flow.{self.roughness_key()[5:]}, B = {b_own:g}): a mismatched pair")
        if not self.depth > 2.0 * d:
            raise InputError("flow.depth", f"must be above 2 grain diameters ({2 * d:.4g} m), got {self.depth:g}")
        key, k, y0 = self.roughness_key(), self.k(d), self.y0(d)
        if not k < self.depth:
            raise InputError(key, f"k = {k:.4g} m must be below the depth {self.depth:g} m")
        if not y0 <= Y0_MARGIN * d:
            raise InputError(key, f"gives the log-law origin y0 = k exp(-kappa B) = {y0:.4g} m = {y0 / d:.3g} D; "
                                  f"it must lie below {Y0_MARGIN:g} D so that a grain at rest (centre at D/2) "
                                  "sits in the flow: lower the roughness or raise flow.B")


class LogLawFlow(FlowBase):
    """``flow.kind = "loglaw"``: the analytic log law (seed eq. 14)."""

    kind: Literal["loglaw"] = "loglaw"


def _case_path(case, value: str) -> Path:
    base = case.source_dir if case.source_dir is not None else Path.cwd()
    return (base / value).resolve()


class TableFlow(FlowBase):
    """``flow.kind = "table"``: a y_m,U_m_s CSV file (relative to the case directory)."""

    kind: Literal["table"] = "table"
    table: text(description="CSV file with columns y_m,U_m_s") = "profile.csv"

    def check(self, case) -> None:
        super().check(case)
        path = _case_path(case, self.table)
        if not path.is_file():
            raise InputError("flow.table", f"no file at {show(str(path))}")


class OpenFOAMFlow(FlowBase):
    """``flow.kind = "openfoam"``: the profile of an OpenFOAM channel case (a directory)."""

    kind: Literal["openfoam"] = "openfoam"
    openfoam_case: text(description="OpenFOAM case directory, relative to this case") = "."

    def check(self, case) -> None:
        super().check(case)
        path = _case_path(case, self.openfoam_case)
        if not (path / "case.toml").is_file():
            raise InputError("flow.openfoam_case", f"{show(str(path))} is not a case directory (no case.toml)")
        if path == _case_path(case, ".") and case.openfoam is None:
            raise InputError("openfoam", "flow.openfoam_case names this case, which has no [openfoam] table")


FLOWS = {"loglaw": LogLawFlow, "table": TableFlow, "openfoam": OpenFOAMFlow}


class Initial(Options):
    """``[initial]``: the first launch (van Rijn 1984 as used by the seed)."""

    height_D: number(0.0, 1e5, low_open=True, unit="D", description="centre height above the bed") = 0.6
    u_ustar: number(-100.0, 100.0, unit="U*", description="streamwise grain velocity") = 2.0
    v_ustar: number(-100.0, 100.0, unit="U*", description="bed-normal grain velocity") = 2.0

    def check(self, case) -> None:
        """Inside the water, above the log-law origin, and not moving down inside the bed."""
        d = case.grain.diameter
        y = self.height_D * d
        if not y < case.flow.depth:
            raise InputError("initial.height_D", f"{self.height_D:g} D = {y:.4g} m is not below the water surface "
                                                 f"(flow.depth = {case.flow.depth:g} m)")
        y0 = case.flow.y0(d)
        if not y > y0:
            raise InputError("initial.height_D", f"{self.height_D:g} D is not above the log-law origin "
                                                 f"y0 = {y0 / d:.4g} D")
        contact = case.bed.contact_height_D
        if self.height_D <= contact and self.v_ustar <= 0.0:
            raise InputError("initial.height_D", f"{self.height_D:g} D is at or below the bed-contact height "
                                                 f"bed.contact_height_D = {contact:g} D with the grain not moving "
                                                 "up (initial.v_ustar <= 0): it starts inside the bed")


class Threshold(Options):
    """``[threshold]``: the threshold-of-motion criterion (``threshold.py``)."""

    criterion: choice(CRITERIA) = "soulsby_whitehouse"
    shields_critical: number(0.005, 0.3, description="theta_c of criterion 'fixed'") = 0.03

    def check(self, case) -> None:
        if "shields_critical" in self.model_fields_set and self.criterion != "fixed":
            raise InputError("threshold.shields_critical", f"is used only with criterion = 'fixed', "
                                                           f"not {self.criterion!r}")


@dataclasses.dataclass(frozen=True)
class StepNames:
    """The workflow's words in a case file: the ``steps`` ``run.steps`` may name (in run order),
    the case ``tables`` each needs ((step, (table, ...)), ...), and the ``quantities`` (dotted
    paths into the run's summary) a ``[reference]`` entry may name."""

    steps: tuple[str, ...]
    tables: tuple[tuple[str, tuple[str, ...]], ...]
    quantities: tuple[str, ...]


class Run(Options):
    """``[run]``: ensemble sizes, seed, parallel workers and the steps of ``saltation run``."""

    hops: integer(1, 1_000_000, description="hops per grain after the first") = 20
    grains: integer(1, 100_000, description="independent grains of the model ensemble") = 1
    seed: integer(0, 2**63 - 1, description="seed of every random stream") = 1
    threads: integer(0, 1024, description="parallel workers; 0 = one per core") = 0
    steps: list[text(200, "a step of saltation run")] = Field(default=list(DEFAULT_STEPS), min_length=1)

    def check(self, case) -> None:
        if len(set(self.steps)) != len(self.steps):
            raise InputError("run.steps", f"a step is named twice: {show(list(self.steps))}")
        names = case.step_names
        if names is None:
            return
        for i, step in enumerate(self.steps):
            if step not in names.steps:
                raise InputError(f"run.steps[{i}]", unknown_choice(step, names.steps).message())
        for step, tables in names.tables:
            missing = [t for t in tables if getattr(case, t) is None]
            if step in self.steps and missing:
                raise InputError("run.steps", f"{step!r} needs a [{missing[0]}] table")
        for table in sorted({t for _, tables in names.tables for t in tables}):
            users = [step for step, tables in names.tables if table in tables]
            if getattr(case, table) is not None and not set(users) & set(self.steps):
                raise InputError(table, f"a [{table}] table is given but run.steps names no step that uses it "
                                        f"({', '.join(users)})")


class ReferenceEntry(Options):
    """One golden or published number: ``value``, its tolerance, and where it comes from."""

    value: number(-1e12, 1e12)
    tolerance: number(0.0, 1e12, low_open=True, description="absolute tolerance, unit of value") = None
    factor: number(1.0, 100.0, low_open=True, description="value/factor <= model <= value*factor") = None
    source: text(2000, "publication, fit or run the number comes from")
    origin: choice(("published", "golden"), "published fit or the model's own golden number") = "published"
    known_disagreement: text(2000, "why the model is known to fall outside this published number (the check "
                                   "is then reported as a known disagreement, not a failure)") = None

    def check_entry(self, name: str) -> None:
        """Exactly one of tolerance and factor."""
        if (self.tolerance is None) == (self.factor is None):
            raise InputError(f"reference.{name}", "give exactly one of tolerance (absolute) or factor (ratio)")
        if self.known_disagreement is not None and self.origin == "golden":
            raise InputError(f"reference.{name}.known_disagreement",
                             "only a published number can be a known disagreement: a golden number is the model's own")


def _check_reference(names, quantities) -> None:
    for name in names:
        if name not in quantities:
            raise InputError(f"reference.{show(name)[1:-1] if len(name) > 60 else name}",
                             f"unknown quantity{nearest(name, quantities)}; valid: {', '.join(quantities)}")


@functools.lru_cache(maxsize=None)
def _effects_model(registry: tuple):
    """The ``[effects]`` model of the registered effects (rebuilt when the registry changes)."""
    fields: dict[str, Any] = {"names": (list[choice(EFFECTS)], Field(default=["drag", "lift", "added_mass", "gravity"],
                                                                     min_length=1))}
    for name, model in registry:
        if model is not None:
            fields[name] = (model, model())
    return create_model("Effects", __base__=EffectsBase, **fields)


# The effect that gives the grain its weight: ``gravity`` is the submerged weight, gravity and the
# hydrostatic buoyancy together (seed eqs. 26-27). Without it the grain is weightless and buoyancy-
# free: it never lands, so no scene may leave it out.
WEIGHT_EFFECT = "gravity"


class EffectsBase(Options):
    """``[effects]``: the names of the effects to simulate and each effect's options."""

    def check(self, case) -> None:
        """No effect named twice, the grain's weight named, and each effect's own rules."""
        if len(set(self.names)) != len(self.names):
            raise InputError("effects.names", f"an effect is named twice: {show(list(self.names))}")
        if WEIGHT_EFFECT not in self.names:
            raise InputError("effects.names", f"{show(list(self.names))} has no {WEIGHT_EFFECT!r}: without the "
                                              "submerged weight (gravity with the buoyancy of the flow) the grain "
                                              f"is weightless and never lands; add {WEIGHT_EFFECT!r}")
        for name, cls in EFFECTS.items():
            if cls.options_model is not None:
                getattr(self, name).check(case)


def effects_model():
    """The ``[effects]`` model of the current effect registry."""
    return _effects_model(tuple((name, cls.options_model) for name, cls in EFFECTS.items()))


def bed_models() -> tuple:
    """(name, options model) of every registered bed model (the key of the cached case model)."""
    return tuple((name, cls.options_model) for name, cls in BED_MODELS.items())


def bed_union(models: tuple | None = None):
    """``[bed]``: the bed model's options, selected by ``bed.model`` (``models``: as :func:`bed_models`,
    the registry's by default)."""
    return tagged("model", "splash", dict(bed_models() if models is None else models))


TABLES = ("grain", "fluid", "flow", "initial", "effects", "bed", "integrator", "threshold", "run",
          "reference", "openfoam", "dem", "transport")


class CaseBase(Options):
    """A whole case. ``source_dir``: the directory of its case.toml (None: built from a dict)."""

    _source_dir: Path | None = PrivateAttr(None)
    _step_names: StepNames | None = PrivateAttr(None)

    @property
    def source_dir(self) -> Path | None:
        """Directory that relative paths in the case are read from (None: the working directory)."""
        return self._source_dir

    @property
    def step_names(self) -> StepNames | None:
        """The workflow's vocabulary the case was checked with (None: not given)."""
        return self._step_names

    def run_checks(self) -> None:
        """Every table's cross-field rules, in the order of TABLES."""
        for name in TABLES:
            table = getattr(self, name)
            if isinstance(table, Options):
                table.check(self)
        for name, entry in self.reference.items():
            entry.check_entry(name)


@functools.lru_cache(maxsize=None)
def _case_model(effects, beds, integrator, openfoam, dem):
    solver_table = dict[str, Any]
    fields = {
        "grain": (Grain, Grain()), "fluid": (Fluid, Fluid()),
        "flow": (tagged("kind", "loglaw", FLOWS), LogLawFlow()),
        "initial": (Initial, Initial()), "effects": (effects, effects()),
        "bed": (bed_union(beds), BED_MODELS["splash"].options_model()),
        "integrator": (integrator, integrator()), "threshold": (Threshold, Threshold()),
        "run": (Run, Run()),
        "reference": (dict[str, ReferenceEntry], {}),
        "openfoam": ((openfoam or solver_table) | None, None),
        "dem": ((dem or solver_table) | None, None),
        "transport": (TransportOptions | None, None),
    }
    return create_model("Case", __base__=CaseBase, **fields)


def case_model(openfoam=None, dem=None):
    """The case model, with the solver tables' models if given (else those tables stay raw tables)."""
    return _case_model(effects_model(), bed_models(), integrator_options(), openfoam, dem)


def validate_case(data: dict, source_dir: Path | None = None, openfoam=None, dem=None,
                  steps: StepNames | None = None):
    """The validated case of ``data`` (a parsed case.toml); InputError names the first bad key.
    ``steps``: the workflow's :class:`StepNames` (None: step and quantity names unchecked)."""
    from .options import validated

    if not isinstance(data, dict):
        raise InputError("case", f"must be a table of sections, got {show(data)}")
    reference = data.get("reference", {})
    if isinstance(reference, dict) and steps is not None:
        _check_reference(reference, steps.quantities)
    case = validated(case_model(openfoam, dem), data)
    case._source_dir = source_dir
    case._step_names = steps
    case.run_checks()
    return case
