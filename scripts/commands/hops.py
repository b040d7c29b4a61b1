"""``saltation hops``: continuous saltation, N successive hops with the scene's bed model.

With ``--out DIR`` it also writes ``summary.json``, ``provenance.json``, a trajectory plot
(``trajectory.png``) and a VTK file of the trajectory (``trajectory.vtk``); the directory
appears only when complete.
"""
from __future__ import annotations

from pathlib import Path

from lagrangian_model.errors import InputError
from lagrangian_model.hops import grain_generators, pooled_statistics, run_hops
from lagrangian_model.published_fits import hop_fits
from lagrangian_model.io import plot_trajectory, write_trajectory_vtk
from lagrangian_model.threshold import transport_stage
from scripts.output import atomic_directory, check_output_dir, provenance, write_json
from scripts.progress import Progress
from scripts.scene_options import add_scene_arguments, model_from_args
from scripts.tables import format_table

HELP = "N successive hops (continuous saltation) and their statistics"


def add_arguments(parser) -> None:
    add_scene_arguments(parser)
    parser.add_argument("--hops", type=int, default=None, help="hops after the first one (default: run.hops)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: run.seed)")
    parser.add_argument("--grains", type=int, default=1,
                        help="independent grains, one random stream each from the seed (default 1)")
    parser.add_argument("--out", type=Path, default=None, help="write summary, plot and VTK here")


def run(args) -> dict:
    model = model_from_args(args)
    scene = model.scene
    n = scene.run["hops"] if args.hops is None else args.hops
    seed = scene.run["seed"] if args.seed is None else args.seed
    if not 1 <= n <= 10_000_000:
        raise InputError("--hops", f"must be in [1, 1e7], got {n}")
    if not 1 <= args.grains <= 100_000:
        raise InputError("--grains", f"must be in [1, 1e5], got {args.grains}")
    if args.out is not None:
        check_output_dir(args.out)
    stage = transport_stage(scene)
    base = {"effects": list(scene.effect_names), "bed_model": scene.bed["model"], "seed": seed,
            "integrator": model.method, "transport": stage}
    if stage["ustar_ratio"] <= 1.0:
        return {**base, **pooled_statistics([], scene.flow["ustar"]), "below_threshold": True,
                "message": (f"U* = {scene.flow['ustar']:.4g} m/s is below the threshold of motion "
                            f"U*c = {stage['ustar_critical']:.4g} m/s (Soulsby & Whitehouse 1997): no saltation")}
    bar = Progress(args.grains * (n + 1), "hops", enabled=not args.json)
    sequences = [run_hops(model, n, rng, progress=lambda i, g=g: bar.update(g * (n + 1) + i))
                 for g, rng in enumerate(grain_generators(seed, args.grains))]
    result = {**base, **pooled_statistics(sequences, scene.flow["ustar"]), "below_threshold": False,
              "published_fits": hop_fits(scene.grain["diameter"], scene.grain["density"] / scene.fluid["density"],
                                         scene.fluid["viscosity"], scene.flow["ustar"], scene.fluid["gravity"])}
    if args.out is not None:
        # the plotted trajectory: grain 0 once more with its stream, recorded (smaller steps,
        # so it can differ from the statistics' run in the last digits)
        recorded = run_hops(model, n, grain_generators(seed, 1)[0], record=True)
        with atomic_directory(args.out) as tmp:
            write_json(tmp / "summary.json", result)
            write_json(tmp / "provenance.json", provenance(Path(scene.source) if scene.source else None, seed))
            write_trajectory_vtk(tmp / "trajectory.vtk", recorded.hops)
            plot_trajectory(tmp / "trajectory.png", recorded.hops, model.diameter,
                            title=f"{len(recorded.hops)} hops, {', '.join(scene.effect_names)}; "
                                  f"bed {scene.bed['model']}")
        result["out"] = str(args.out)
    return result


def render(r: dict) -> str:
    if r["below_threshold"]:
        return r["message"]

    def fmt(value, spec):
        return "n/a" if value is None else format(value, spec)

    rows = [(k, fmt(r[k]["mean"], ".4g"), fmt(r[k]["std"], ".3g"))
            for k in ("length_D", "height_D", "duration_s", "velocity_ustar", "impact_angle_deg")]
    head = (f"{r['hops']} rebound-launched hops of {r['hops_simulated']} ({r['grains']} grain(s)), "
            f"bed '{r['bed_model']}', seed {r['seed']}, U*/U*c = {r['transport']['ustar_ratio']:.2f}, "
            f"deposits {r['deposits']}, failed launches {r['failed_launches']}")
    text = head + "\n" + format_table(("quantity", "mean", "std"), rows)
    fits = r["published_fits"]
    text += (f"\npublished fits: van Rijn (1984) length {fits['van_rijn']['length_D']:.3g} D, height "
             f"{fits['van_rijn']['height_D']:.3g} D, velocity {fits['van_rijn']['velocity_ustar']:.3g} U*; "
             f"Sklar & Dietrich (2004) height {fits['sklar_dietrich']['height_D']:.3g} D, velocity "
             f"{fits['sklar_dietrich']['velocity_ustar']:.3g} U*")
    if "out" in r:
        text += f"\nwritten: {r['out']}/summary.json, trajectory.png, trajectory.vtk"
    return text
