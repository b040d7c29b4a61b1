"""Scene options shared by every command that simulates (DESIGN §7), and scene loading.

Options override the case file; the result is validated by ``lagrangian_model.scene``.
Profiles other than the analytic log law (a table, an OpenFOAM run) are built here, at the
edge, so the model package never touches files or subprocesses.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from lagrangian_model.errors import InputError
from lagrangian_model.model import SaltationModel
from lagrangian_model.scene import load_case

DEFAULT_CASE = Path(__file__).resolve().parent.parent / "cases" / "lee_hsu_run4"

# option -> (dest, scene path, converter)
_OPTIONS = [
    ("--diameter", "grain.diameter", float, "grain diameter D, m"),
    ("--density-ratio", None, float, "rho_s / rho"),
    ("--ustar", "flow.ustar", float, "friction velocity U*, m/s"),
    ("--roughness", "flow.roughness", float, "effective roughness k_e, m"),
    ("--log-law-B", "flow.B", float, "log-law constant B (y0 = k_e exp(-kappa B))"),
    ("--depth", "flow.depth", float, "water depth H, m"),
    ("--slope", "flow.slope", float, "bed slope angle, rad"),
    ("--effects", "effects.names", lambda s: [x.strip() for x in s.split(",") if x.strip()],
     "comma-separated effect names"),
    ("--lift-coefficient", "effects.lift.coefficient", float, "C_L"),
    ("--drag-law", "effects.drag.law", str, "schiller_naumann | cheng2009 | morsi_alexander"),
    ("--integrator", "integrator.method", str, "rk4 | dopri5 | exponential | scipy_rk45 | scipy_lsoda"),
    ("--rtol", "integrator.rtol", float, "relative tolerance"),
    ("--dt", "integrator.dt", float, "step (rk4) or first step, s"),
    ("--bed", "bed.model", str, "flat | splash"),
    ("--restitution", "bed.restitution", float, "bed restitution e"),
    ("--friction", "bed.friction", float, "bed friction f"),
]


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """Add --case and the scene options to a sub-command's parser."""
    parser.add_argument("--case", type=Path, default=None,
                        help=f"case directory or case.toml (default: {DEFAULT_CASE.name})")
    for flag, _, _, text in _OPTIONS:
        parser.add_argument(flag, type=str, default=None, help=text)


def _set(d: dict, path: str, value) -> None:
    *heads, last = path.split(".")
    for h in heads:
        d = d.setdefault(h, {})
    d[last] = value


def scene_from_args(args):
    """Case file (or the default case) with the command-line overrides applied, validated."""
    scene = load_case(args.case if args.case is not None else DEFAULT_CASE)
    overrides: dict = {}
    for flag, path, convert, _ in _OPTIONS:
        raw = getattr(args, flag.lstrip("-").replace("-", "_"))
        if raw is None:
            continue
        try:
            value = convert(raw)
        except ValueError:
            raise InputError(flag, f"cannot read {raw!r} as a number") from None
        if flag == "--density-ratio":
            _set(overrides, "grain.density", value * scene.fluid["density"])
        else:
            _set(overrides, path, value)
    return scene.replace(overrides) if overrides else scene


def profile_for(scene):
    """The flow profile a scene asks for: None (log law), a table, or an OpenFOAM run's table."""
    kind = scene.flow["kind"]
    if kind == "loglaw":
        return None
    from lagrangian_model.profiles import TabulatedProfile
    base = Path(scene.source).parent if scene.source else Path.cwd()
    y0 = scene.flow["roughness"] * math.exp(-scene.flow["kappa"] * scene.flow["B"])
    if kind == "table":
        return TabulatedProfile.from_csv(base / scene.flow["table"], y0)
    from scripts.openfoam.profile import ensure_profile
    info = ensure_profile(base / scene.flow["openfoam_case"])
    profile = TabulatedProfile.from_csv(info["profile_csv"], 0.0)
    if info["y0_m"] < profile.y[0]:
        # wall-function mesh: continue below the first cell centre with the fitted log law
        profile = TabulatedProfile(profile.y, profile.u, info["y0_m"])
    return profile


def model_from_args(args) -> SaltationModel:
    """The scene of the command line, made runnable."""
    scene = scene_from_args(args)
    return SaltationModel(scene, profile=profile_for(scene))
