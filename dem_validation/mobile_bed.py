"""A mobile granular bed in a bi-periodic box (LIGGGHTS through its library), SI.

The box is periodic in x (streamwise) and y (spanwise), ``dem.bed.length`` x ``dem.bed.width``
grain diameters, a whole number of D each. Its bottom is a rough layer of fixed grains (atom
type 1) on a square lattice of spacing D, centres at D/2 with a seeded vertical jitter of
+-D/4; on it ``dem.bed.layers`` layers of mobile grains (type 2: solid fraction 0.6 per layer of
height D) are released from a jittered lattice and settle under their submerged weight,
normal to the bed, with a viscous damping ``dem.bed.settle_damping`` standing in for the fluid
(after Maurin et al. 2015, the set-up of YADE's two-way coupled bedload example). The settled
centres are a run-store entry (``dem-mobile-bed``): runs at other slopes or water depths reuse them.

On ``dem.np`` = N > 1 MPI ranks (the pour and the coupled run: ``liggghts_library``) the box is
split across x and y only (``processors * * 1``): it is periodic and a few D wide there, while
its height is mostly water with no grain in it, where LIGGGHTS's default grid (fewest cut faces)
would split it and leave one rank nearly empty. Settling is chaotic, so a pour on N ranks gives
another packing than the serial pour: the ranks are in the settled bed's key.

All grains are spheres of one size and material; the contact is LIGGGHTS's Hertz model with
tangential history, the case's restitution (``bed.restitution``, the LIGGGHTS input value) and
friction (``bed.friction``); fixed grains do not see each other.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lagrangian_model.errors import InputError

from . import hertz
from .datafile import write_data
from .liggghts_library import Liggghts

FIXED, MOBILE = 1, 2            # atom types
LATTICE = 1.25                  # release lattice spacing, D
PACKING = 0.6                   # solid fraction of a settled layer (random loose packing)
ROUGHNESS_JITTER = 0.25         # vertical jitter of the fixed grains, D
SETTLED_SPEED = 0.02            # largest grain speed after settling, in sqrt(g' D)
SETTLE_SPEED = 1.0              # m/s: the impact speed the settling's time step is set for


def box_size(bed) -> tuple[float, float]:
    """(length, width) of the periodic box, m: whole numbers of D."""
    d = bed.diameter
    return round(bed.length) * d, round(bed.width) * d


def initial_grains(bed) -> tuple[np.ndarray, np.ndarray, float]:
    """(types, centres m, box top m) of the rough bottom and the release lattice, seeded by
    ``bed.seed`` (numpy Generator)."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([bed.seed, 7])))
    d = bed.diameter
    nx, ny = round(bed.length), round(bed.width)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    fixed = np.column_stack([(i.ravel() + 0.5) * d, (j.ravel() + 0.5) * d,
                             0.5 * d + rng.uniform(-ROUGHNESS_JITTER, ROUGHNESS_JITTER, nx * ny) * d])
    n = int(round(PACKING * bed.layers * nx * ny / (math.pi / 6.0)))
    px, py = int(math.floor(nx / LATTICE)), int(math.floor(ny / LATTICE))
    sx, sy = nx * d / px, ny * d / py
    levels = int(math.ceil(n / (px * py)))
    i, j, k = np.meshgrid(np.arange(px), np.arange(py), np.arange(levels), indexing="ij")
    grid = np.column_stack([(i.ravel() + 0.5) * sx, (j.ravel() + 0.5) * sy,
                            (1.0 + ROUGHNESS_JITTER + 0.6 + k.ravel() * LATTICE) * d])
    grid = grid[np.argsort(grid[:, 2], kind="stable")][:n]
    grid[:, 0] += rng.uniform(-0.45, 0.45, n) * (sx - d)
    grid[:, 1] += rng.uniform(-0.45, 0.45, n) * (sy - d)
    types = np.concatenate([np.full(len(fixed), FIXED), np.full(n, MOBILE)])
    top = max(grid[:, 2].max() + 2.0 * d, (2.0 + bed.layers) * d + bed.depth + 5.0 * d)
    return types, np.concatenate([fixed, grid]), top


def time_step(cfg, speed: float) -> float:
    """DEM step, s: dem.dt_fraction of the Hertz contact time of two grains at ``speed`` m/s."""
    return cfg.dt_fraction * hertz.grain_contact_time(cfg, speed)


def system_commands(cfg, bed, data_file: str, dt: float) -> list[str]:
    """The LIGGGHTS system: box, grains, Hertz contact, fixed bottom, integration of the mobile grains."""
    e, mu = bed.restitution, bed.friction
    ranks = ["processors * * 1"] if cfg.np > 1 else []
    return ranks + ["atom_style granular", "atom_modify map array", "boundary p p f", "newton off",
            "communicate single vel yes", "units si", f"read_data {data_file}",
            f"neighbor {0.1 * bed.diameter!r} bin", "neigh_modify delay 0 exclude type 1 1",
            f"fix m1 all property/global youngsModulus peratomtype {cfg.youngs_modulus!r} {cfg.youngs_modulus!r}",
            f"fix m2 all property/global poissonsRatio peratomtype {cfg.poisson_ratio!r} {cfg.poisson_ratio!r}",
            f"fix m3 all property/global coefficientRestitution peratomtypepair 2 {e!r} {e!r} {e!r} {e!r}",
            f"fix m4 all property/global coefficientFriction peratomtypepair 2 {mu!r} {mu!r} {mu!r} {mu!r}",
            "pair_style gran model hertz tangential history", "pair_coeff * *", f"timestep {dt!r}",
            f"group fixed type {FIXED}", f"group grains type {MOBILE}",
            "fix fixed_bottom fixed freeze", "fix integrate grains nve/sphere",
            "thermo_style custom step atoms ke", "thermo 100000"]


def settled_step(cfg, bed):
    """The run-store step (kind ``dem-mobile-bed``) of the settled bed: keyed on the grain, the
    contact, the box, the settling and the MPI ranks, not on the slope, the water or the
    coupling."""
    from .store import config_inputs, dem_step

    fields = ("diameter", "density", "gravity", "fluid_density", "restitution", "friction", "layers", "length",
              "width", "settle_time", "settle_damping", "seed")
    inputs = {"config": config_inputs(cfg), "bed": {name: getattr(bed, name) for name in fields},
              "settle_speed": SETTLE_SPEED, "np": cfg.np}
    return dem_step("dem-mobile-bed", inputs, [])


def settled_centres(cfg, bed) -> tuple[np.ndarray, np.ndarray]:
    """(atom types, centres m) of the settled bed in ID order, from the run store or settled now."""
    from lagrangian_model import run_store

    path, _ = run_store.fetch(settled_step(cfg, bed), lambda work: _settle(cfg, bed, work))
    return np.load(path / "types.npy"), np.load(path / "centres.npy")


def _settle(cfg, bed, workdir: Path) -> None:
    """Pour and settle in ``workdir``; types.npy and centres.npy (ID order). InputError naming
    ``dem.bed.settle_time`` when the grains still move."""
    types, centres, top = initial_grains(bed)
    length, width = box_size(bed)
    write_data(workdir / "pour.data", types, bed.diameter, bed.density, centres, np.zeros_like(centres),
               ((0.0, length), (0.0, width), (0.0, top)))
    g_sub = bed.gravity * (1.0 - 1.0 / bed.density_ratio)
    mass = bed.density * bed.grain_volume
    dt = time_step(cfg, SETTLE_SPEED)
    with Liggghts(workdir, "pour", np=cfg.np) as lmp:
        lmp.commands(system_commands(cfg, bed, "pour.data", dt)
                     + [f"fix settle_weight grains gravity {g_sub!r} vector 0.0 0.0 -1.0",
                        f"fix settle_damping grains viscous {bed.settle_damping * mass!r}"])
        lmp.run(int(math.ceil(bed.settle_time / dt)), True)
        x, v = lmp.gather("x"), lmp.gather("v")
    fastest = float(np.linalg.norm(v[types == MOBILE], axis=1).max(initial=0.0))
    if fastest > SETTLED_SPEED * math.sqrt(g_sub * bed.diameter):
        raise InputError("dem.bed.settle_time", f"the bed has not settled after {bed.settle_time:g} s (a grain "
                                                f"still moves at {fastest:.3g} m/s): raise dem.bed.settle_time "
                                                "or dem.bed.settle_damping")
    x[:, :2] %= (length, width)
    np.save(workdir / "types.npy", types)
    np.save(workdir / "centres.npy", x)


def open_settled(cfg, bed, workdir: Path, dt: float) -> tuple[Liggghts, np.ndarray]:
    """A LIGGGHTS session (time step ``dt`` s) of the settled bed at rest, no forcing yet, and the
    atom types in ID order."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    types, centres = settled_centres(cfg, bed)
    _, _, top = initial_grains(bed)
    length, width = box_size(bed)
    write_data(workdir / "bed.data", types, bed.diameter, bed.density, centres, np.zeros_like(centres),
               ((0.0, length), (0.0, width), (0.0, top)))
    lmp = Liggghts(workdir, "bed", np=cfg.np)
    try:
        lmp.commands(system_commands(cfg, bed, "bed.data", dt))
    except BaseException:
        lmp.close()
        raise
    return lmp, types
