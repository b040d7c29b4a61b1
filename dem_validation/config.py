"""The ``[dem]`` table of a case (its schema model) and the validated views the DEM code reads.

One vocabulary: a DEM case is a case like any other. The grain is ``[grain]``, the fluid
``[fluid]``, the log-law forcing ``[flow]`` (U*, roughness, kappa, B), the lift coefficient
``effects.lift.coefficient``, the contact's restitution and friction ``bed.restitution`` and
``bed.friction``, the heavy bed's mass ratio ``bed.mass_ratio``, the release ``[initial]``;
``[dem]`` holds only what is LIGGGHTS's own (contact model, run control, the poured bed, the
impact ensemble ``[dem.impact]``, the fluid-forced saltation run ``[dem.saltation]``, the fluid
forcing through the library ``[dem.coupling]`` and the mobile bed ``[dem.bed]``). The drag law
is the case's ``effects.drag.law``, the slope and water depth its ``flow.slope`` and ``flow.depth``.
Keys, units, ranges and defaults: ``lagrangian_model/defaults.toml``.

:class:`DemConfig` and :class:`SaltationConfig` are the views the DEM code consumes, built
from one validated scene by :func:`dem_config` and :func:`saltation_config`.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from lagrangian_model.errors import InputError
from lagrangian_model.options import Options, choice, integer, number
from lagrangian_model.scene import load_case as load_scene_file
from lagrangian_model.beds.splash import ImpactOptions

from . import hertz
from .fluid_forcing import HINDRANCES
from .random_walk import FLUCTUATIONS

REPO_ROOT = Path(__file__).resolve().parent.parent
IMPACT_CASE = REPO_ROOT / "cases" / "dem_impact"

BED_MOTIONS = ("frozen", "heavy")
DEM_BEDS = ("row", "hex", "poured")
# LIGGGHTS hertz needs an input restitution > 0.05; with the head-on calibration that input
# realises e = 0.216 (measured: 1 m/s, E = 5e8 Pa, limitForce on), so no input reaches a lower e
MIN_RESTITUTION_CALIBRATED = 0.25
MIN_RESTITUTION_LIGGGHTS = 0.05
MAX_OVERLAP_D = 0.1     # peak Hertz overlap at the design speed, in D, above which a run is refused
MAX_STEPS = 1e7         # LIGGGHTS time steps of one run


def _modulus(description: str):
    return number(5.0e6, 1.0e9, unit="Pa", description=description)


class PourOptions(Options):
    """``[dem.poured]``: how a random bed is poured and settled."""

    layers: number(1.0, 20.0) = 3.0
    width: number(4.0, 100.0, unit="D") = 8.0
    young_modulus_pour: _modulus("soft grains while settling") = 5.0e6
    friction: number(0.0, 5.0) = 0.5
    restitution: number(0.0, 1.0, low_open=True) = 0.3
    settle_time: number(0.0, 100.0, low_open=True, unit="s") = 0.25


class DemImpactOptions(ImpactOptions):
    """``[dem.impact]``: the impact ensemble (its e and f are bed.restitution and bed.friction)."""

    speed: number(0.0, 50.0, low_open=True, unit="m/s", description="impact speed") = 1.0
    impacts: integer(1, 100_000) = 200
    bed: choice(DEM_BEDS) = "row"


class DemSaltationOptions(Options):
    """``[dem.saltation]``: fluid-forced DEM saltation over a frozen poured bed."""

    grains: integer(1, 1000) = 10
    duration: number(0.0, 100.0, low_open=True, unit="s") = 1.0
    bed_level: number(0.0, 1.0, unit="D") = 0.25


class DemCouplingOptions(Options):
    """``[dem.coupling]``: the fluid forcing through the LIGGGHTS library (``fluid_forcing.py``)."""

    interval: number(0.0, 1.0, low_open=True, unit="s",
                     description="per-atom fluid velocity and drag coefficient rewritten this often") = 1.0e-4
    hindrance: choice(HINDRANCES, "drag hindrance by the surrounding grains") = "none"
    hindrance_exponent: number(0.0, 10.0, description="Richardson-Zaki n of (1 - phi)^-n") = 3.1
    fluctuations: choice(FLUCTUATIONS, "turbulent velocity fluctuations at the mobile bed's grains") = "none"


class DemBedOptions(Options):
    """``[dem.bed]``: a mobile granular bed in a bi-periodic box (``mobile_bed.py``)."""

    layers: number(1.0, 50.0, description="mobile grain layers") = 10.0
    length: number(3.0, 200.0, unit="D", description="streamwise period") = 10.0
    width: number(3.0, 200.0, unit="D", description="spanwise period") = 10.0
    settle_time: number(0.0, 100.0, low_open=True, unit="s") = 0.5
    settle_damping: number(0.0, 1.0e4, unit="1/s", description="viscous damping rate while settling") = 20.0
    cell_size: number(0.01, 1.0, unit="D", description="cell height of the averaging grid") = 0.1
    duration: number(0.0, 100.0, low_open=True, unit="s", description="simulated transport after settling") = 5.0
    average_from: number(0.0, 100.0, unit="s", description="steady means over the transport after this time") = 2.0


class DemOptions(Options):
    """``[dem]``: LIGGGHTS's own settings (see the module docstring)."""

    youngs_modulus: _modulus("Young's modulus of the grains") = 5.0e8
    poisson_ratio: number(0.0, 0.5, high_open=True) = 0.3
    dt_fraction: number(0.0, 0.2, low_open=True, description="of the Hertz contact time") = 0.02
    limit_force: bool = True
    tangential_damping: bool = False
    calibrate_restitution: bool = True
    rotation: bool = True
    bed_motion: choice(BED_MOTIONS) = "frozen"
    start_gap: number(0.0, 10.0, low_open=True, unit="D") = 0.02
    run_length: number(0.0, 1000.0, low_open=True, unit="D") = 8.0
    impactors_per_run: integer(1, 10_000) = 100
    row_grains: integer(3, 1000) = 11
    hex_rows: integer(3, 1000) = 7
    copy_spacing: number(2.5, 100.0, unit="D") = 3.0
    np: integer(1, 4096, description="MPI ranks of each LIGGGHTS process (mpirun -np)") = 1
    poured: PourOptions = PourOptions()
    impact: DemImpactOptions = DemImpactOptions()
    saltation: DemSaltationOptions = DemSaltationOptions()
    coupling: DemCouplingOptions = DemCouplingOptions()
    bed: DemBedOptions = DemBedOptions()

    def check(self, case) -> None:
        """What LIGGGHTS can realise: the restitution, the overlap and step count at the design speeds."""
        e = case.bed.restitution
        low = MIN_RESTITUTION_CALIBRATED if self.calibrate_restitution else MIN_RESTITUTION_LIGGGHTS
        if not e >= low:
            why = ("LIGGGHTS needs an input restitution > 0.05, which realises e = 0.22 in a head-on impact, so "
                   "no calibrated input reaches a lower e" if self.calibrate_restitution
                   else "LIGGGHTS needs a restitution > 0.05")
            raise InputError("bed.restitution", f"must be >= {low:g} for the DEM ({why}), got {e:g}")
        if self.bed_motion == "heavy" and case.bed.model != "splash":
            raise InputError("dem.bed_motion", "'heavy' takes its mass ratio from bed.mass_ratio: "
                                               "needs bed.model = 'splash'")
        steps = set(case.run.steps)
        view = dem_view(self, case)
        if "dem_impact" in steps:
            _check_design_point(view, self.impact.speed, "dem.impact.speed")
            run_steps = (self.start_gap + self.run_length) * view.diameter / self.impact.speed / (
                self.dt_fraction * hertz.grain_contact_time(view, self.impact.speed))
            if not run_steps <= MAX_STEPS:
                raise InputError("dem.impact.speed", f"the run would take {run_steps:.3g} steps (> {MAX_STEPS:.0e}): "
                                                     "raise the impact speed, or lower dem.run_length / "
                                                     "dem.start_gap, or raise dem.dt_fraction")
        if "dem_saltation" in steps:
            _check_forcing(case)
            if self.np != 1:
                raise InputError("dem.np", "the DEM saltation runs through the LIGGGHTS library in one serial "
                                           f"process: needs dem.np = 1, got {self.np}")
            speed = saltation_design_speed(case.flow.ustar)
            _check_design_point(view, speed, "flow.ustar")
            run_steps = self.saltation.duration / (self.dt_fraction * hertz.grain_contact_time(view, speed))
            if not run_steps <= MAX_STEPS:
                raise InputError("dem.saltation.duration", f"{self.saltation.duration:g} s would take "
                                                           f"{run_steps:.3g} steps (> {MAX_STEPS:.0e})")


def saltation_design_speed(ustar: float) -> float:
    """The impact speed (m/s) the DEM saltation run's time step is set for: impacts are a few U*."""
    return max(1.0, 15.0 * ustar)


def peak_overlap(cfg, speed: float) -> float:
    """Peak Hertz overlap (m) of a grain of ``cfg`` hitting a fixed grain at ``speed`` m/s:
    (15 m v^2 / (16 E* sqrt(R*)))^(2/5), R* = D/4."""
    e_star = hertz.effective_modulus(cfg.youngs_modulus, cfg.poisson_ratio)
    return (15.0 * cfg.mass * speed**2 / (16.0 * e_star * math.sqrt(cfg.diameter / 4.0))) ** 0.4


def _check_design_point(view, speed: float, key: str) -> None:
    overlap = peak_overlap(view, speed) / view.diameter
    if not overlap <= MAX_OVERLAP_D:
        raise InputError(key, f"at {speed:.4g} m/s the Hertz overlap would be {overlap:.3g} D (> {MAX_OVERLAP_D:g} D "
                              "with dem.youngs_modulus): lower the speed or stiffen the grains")


def _check_forcing(case) -> None:
    """The LIGGGHTS forcing (fluid_forcing.py) is drag (the case's law), bed-normal lift and the
    submerged weight, in any flow profile: the case must name the same physics."""
    names = set(case.effects.names)
    if names - {"lift"} != {"drag", "gravity"}:
        raise InputError("effects.names", "the DEM forcing has drag, lift and gravity only: name "
                                          f"drag, gravity (and lift), got {list(case.effects.names)}")
    if "lift" in names and case.effects.lift.direction != "bed_normal":
        raise InputError("effects.lift.direction", "the DEM forcing's lift is bed_normal")


@dataclasses.dataclass(frozen=True)
class PourConfig:
    """How a random bed is poured and settled (``[dem.poured]``, SI)."""

    layers: float = 3.0
    width: float = 8.0
    young_modulus_pour: float = 5.0e6
    friction: float = 0.5
    restitution: float = 0.3
    settle_time: float = 0.25


@dataclasses.dataclass(frozen=True)
class DemConfig:
    """Grain, contact model and run-control numbers of a LIGGGHTS scene (SI): a view of one case."""

    diameter: float = 1.36e-3
    density: float = 2650.0
    youngs_modulus: float = 5.0e8
    poisson_ratio: float = 0.3
    dt_fraction: float = 0.02
    limit_force: bool = True
    tangential_damping: bool = False
    calibrate_restitution: bool = True
    rotation: bool = True
    bed_motion: str = "frozen"
    mass_ratio: float = 500.0
    start_gap: float = 0.02
    run_length: float = 8.0
    impactors_per_run: int = 100
    row_grains: int = 11
    hex_rows: int = 7
    copy_spacing: float = 3.0
    np: int = 1                  # MPI ranks of each LIGGGHTS process
    poured: PourConfig = PourConfig()
    case_dir: Path = IMPACT_CASE

    @property
    def mass(self) -> float:
        """Mass of one grain, kg."""
        return self.density * math.pi / 6.0 * self.diameter**3

    def template(self, name: str) -> Path:
        """Path of the LIGGGHTS template ``name`` in the case directory."""
        return self.case_dir / name

    def replace(self, **changes) -> "DemConfig":
        """A copy with ``changes`` applied (internal variants such as a frozen calibration run;
        user settings go through the case schema: ``scene.replace``)."""
        return dataclasses.replace(self, **changes)


def dem_view(dem: DemOptions, case, case_dir: Path = IMPACT_CASE) -> DemConfig:
    """The :class:`DemConfig` of a validated ``[dem]`` table and its case."""
    values = dem.model_dump(exclude={"poured", "impact", "saltation", "coupling", "bed"})
    mass_ratio = getattr(case.bed, "mass_ratio", math.inf)
    return DemConfig(diameter=case.grain.diameter, density=case.grain.density, mass_ratio=mass_ratio,
                     poured=PourConfig(**dem.poured.model_dump()), case_dir=Path(case_dir), **values)


@dataclasses.dataclass(frozen=True)
class SaltationConfig:
    """The fluid forcing of DEM saltation (SI): a view of one case's flow, fluid, lift, bed, initial."""

    ustar: float = 0.075
    roughness: float = 1.235e-3     # m, k
    B: float = 5.3
    kappa: float = 0.41
    depth: float = 0.0464          # m, water depth H: U is held at U(H) above it, as in the model
    fluid_density: float = 1000.0
    viscosity: float = 1.0e-6
    gravity: float = 9.81           # m/s^2
    slope: float = 0.0              # rad: gravity along (sin, 0, -cos)
    drag_law: str = "schiller_naumann"
    coupling_interval: float = 1.0e-4   # s: fluid values rewritten this often
    lift_coefficient: float = 0.2   # 0 when the case does not name lift
    restitution: float = 0.6
    friction: float = 0.4
    grains: int = 10
    duration: float = 1.0
    bed_level: float = 0.25
    initial_height: float = 0.6     # in D
    initial_velocity: float = 2.0   # streamwise, in U*
    initial_vertical_velocity: float = 2.0  # bed-normal, in U*

    @property
    def y0(self) -> float:
        """Log-law origin, m (lagrangian_model.profiles.log_law_origin)."""
        from lagrangian_model.profiles import log_law_origin
        return log_law_origin(self.roughness, self.kappa, self.B)

    @property
    def design_speed(self) -> float:
        """Impact speed (m/s) the time step is set for."""
        return saltation_design_speed(self.ustar)


def saltation_view(scene) -> SaltationConfig:
    """The :class:`SaltationConfig` of a validated scene with a ``[dem]`` table."""
    fl, dem = scene.flow, scene.dem["saltation"]
    lift = scene.effect_options("lift")["coefficient"] if "lift" in scene.effect_names else 0.0
    return SaltationConfig(ustar=fl["ustar"], roughness=fl["roughness"], B=fl["B"], kappa=fl["kappa"],
                           depth=fl["depth"], fluid_density=scene.fluid["density"], viscosity=scene.fluid["viscosity"],
                           gravity=scene.fluid["gravity"], slope=fl["slope"],
                           drag_law=scene.effect_options("drag")["law"],
                           coupling_interval=scene.dem["coupling"]["interval"],
                           lift_coefficient=lift, restitution=scene.bed["restitution"],
                           friction=scene.bed["friction"], grains=dem["grains"], duration=dem["duration"],
                           bed_level=dem["bed_level"], initial_height=scene.initial["height_D"],
                           initial_velocity=scene.initial["u_ustar"],
                           initial_vertical_velocity=scene.initial["v_ustar"])


BEDLOAD_STEP = "dem_transport"   # the workflow step of a mobile-bed case


@dataclasses.dataclass(frozen=True)
class BedloadConfig:
    """The two-way coupled mobile bed of a case (SI): grain, fluid, slope, contact, coupling, box."""

    diameter: float
    density: float
    fluid_density: float
    viscosity: float
    gravity: float
    slope: float                # rad: gravity along (sin, 0, -cos)
    depth: float                # m: free surface this far above the settled bed surface
    drag_law: str
    hindrance: str
    hindrance_exponent: float
    fluctuations: str           # "none" | "random_walk" (random_walk.py)
    lift_coefficient: float     # 0 when the case does not name lift
    restitution: float          # LIGGGHTS input restitution (not calibrated: grain-grain, many contacts)
    friction: float
    coupling_interval: float
    layers: float
    length: float               # in D
    width: float                # in D
    settle_time: float
    settle_damping: float       # 1/s
    cell_size: float            # in D
    duration: float
    average_from: float
    seed: int

    @property
    def density_ratio(self) -> float:
        """s = rho_s / rho."""
        return self.density / self.fluid_density

    @property
    def grain_volume(self) -> float:
        """V = pi D^3 / 6, m^3."""
        return math.pi / 6.0 * self.diameter**3


def load_bedload_case(case_dir: Path, changes: dict | None = None) -> tuple[DemConfig, BedloadConfig]:
    """The DEM configuration and mobile-bed view of a case (a directory holding ``case.toml``, or
    the file) whose run.steps names dem_transport, with ``changes`` (dotted key -> value) applied
    before validation; InputError names the field."""
    import copy

    from lagrangian_model.scene import read_case_file, scene_from_dict

    case_dir = Path(case_dir)
    data, path = read_case_file(case_dir)
    data = copy.deepcopy(data)
    for key, value in (changes or {}).items():
        table = data
        *parents, leaf = key.split(".")
        for name in parents:
            table = table.setdefault(name, {})
            if not isinstance(table, dict):
                raise InputError(key, f"{name} is not a table in {path}")
        table[leaf] = value
    steps = data.get("run", {}).get("steps") if isinstance(data.get("run"), dict) else None
    if not isinstance(steps, list) or BEDLOAD_STEP not in steps:
        raise InputError("run.steps", f"{path} is not a mobile-bed case: run.steps must name {BEDLOAD_STEP!r}, "
                                      f"got {steps!r}")
    scene = scene_from_dict(data, source=str(path), dem=DemOptions)
    return dem_config(scene), bedload_view(scene)


def bedload_view(scene) -> BedloadConfig:
    """The :class:`BedloadConfig` of a validated scene with a ``[dem]`` table; the effects must be
    drag and gravity (and lift), the forcing the two-way coupling applies."""
    names = set(scene.effect_names)
    if names - {"lift"} != {"drag", "gravity"}:
        raise InputError("effects.names", "the two-way coupled bed applies drag, gravity (with buoyancy) and, "
                                          f"where named, lift only: got {list(scene.effect_names)}")
    if "lift" in names and scene.effect_options("lift")["direction"] != "bed_normal":
        raise InputError("effects.lift.direction", "the DEM forcing's lift is bed_normal")
    bed, coupling = scene.dem["bed"], scene.dem["coupling"]
    if not bed["average_from"] < bed["duration"]:
        raise InputError("dem.bed.average_from", f"must be below dem.bed.duration = {bed['duration']:g} s, got "
                                                 f"{bed['average_from']:g} s")
    lift = scene.effect_options("lift")["coefficient"] if "lift" in names else 0.0
    return BedloadConfig(
        diameter=scene.grain["diameter"], density=scene.grain["density"], fluid_density=scene.fluid["density"],
        viscosity=scene.fluid["viscosity"], gravity=scene.fluid["gravity"], slope=scene.flow["slope"],
        depth=scene.flow["depth"], drag_law=scene.effect_options("drag")["law"], hindrance=coupling["hindrance"],
        hindrance_exponent=coupling["hindrance_exponent"], fluctuations=coupling["fluctuations"],
        lift_coefficient=lift,
        restitution=scene.bed["restitution"], friction=scene.bed["friction"], coupling_interval=coupling["interval"],
        layers=bed["layers"], length=bed["length"], width=bed["width"], settle_time=bed["settle_time"],
        settle_damping=bed["settle_damping"], cell_size=bed["cell_size"], duration=bed["duration"],
        average_from=bed["average_from"], seed=scene.run["seed"])


def load_dem_scene(case_dir: Path, step: str):
    """The validated scene of a DEM case directory whose run.steps names ``step``."""
    scene = load_scene_file(Path(case_dir), dem=DemOptions)
    if scene.dem is None:
        raise InputError("dem", f"{scene.source} has no [dem] table: it is not a DEM case")
    if step not in scene.run["steps"]:
        raise InputError("run.steps", f"{scene.source} is not a {step} case: run.steps = "
                                      f"{list(scene.run['steps'])}")
    return scene


def dem_config(scene) -> DemConfig:
    """The :class:`DemConfig` of a validated scene with a ``[dem]`` table."""
    return dem_view(scene.case.dem, scene.case, scene.source_dir or IMPACT_CASE)


def load_impact_case(case_dir: Path = IMPACT_CASE) -> DemConfig:
    """The DEM impact configuration of a case directory (run.steps names dem_impact)."""
    return dem_config(load_dem_scene(case_dir, "dem_impact"))


def load_saltation_case(case_dir: Path) -> tuple[DemConfig, SaltationConfig]:
    """The DEM configuration and fluid forcing of a DEM saltation case (run.steps names dem_saltation)."""
    scene = load_dem_scene(case_dir, "dem_saltation")
    return dem_config(scene), saltation_view(scene)


def validate(table: dict, case_dir: Path = IMPACT_CASE) -> DemConfig:
    """The :class:`DemConfig` of the DEM case ``case_dir`` with its ``[dem]`` table replaced by
    ``table``; InputError names ``dem.<key>``."""
    from lagrangian_model.scene import scene_from_dict

    scene = load_dem_scene(case_dir, "dem_impact")
    data = scene.given()
    data["dem"] = table
    return dem_config(scene_from_dict(data, source=scene.source, dem=DemOptions))
