"""``saltation hops``: continuous saltation, N successive hops with the scene's bed model.

With ``--out DIR`` it also writes ``summary.json``, ``provenance.json``, a trajectory plot
(``trajectory.png``) and a VTK file of the trajectory (``trajectory.vtk``); the directory
appears only when complete.
"""
from __future__ import annotations

from pathlib import Path

from lagrangian_model.errors import InputError
from lagrangian_model.hops import grain_generators, pooled_statistics, run_hops
from lagrangian_model.io import plot_trajectory, write_trajectory_vtk
from lagrangian_model.threshold import transport_stage
from scripts.output import atomic_directory, provenance, write_json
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
    if n < 1:
        raise InputError("--hops", f"must be >= 1, got {n}")
    if seed < 0:
        raise InputError("--seed", f"must be >= 0, got {seed}")
    if args.grains < 1:
        raise InputError("--grains", f"must be >= 1, got {args.grains}")
    stage = transport_stage(scene)
    base = {"effects": list(scene.effect_names), "bed_model": scene.bed["model"], "seed": seed,
            "integrator": model.method, "transport": stage}
    if stage["ustar_ratio"] <= 1.0:
        return {**base, "hops": 0, "below_threshold": True,
                "message": (f"U* = {scene.flow['ustar']:.4g} m/s is below the threshold of motion "
                            f"U*c = {stage['ustar_critical']:.4g} m/s (Soulsby & Whitehouse 1997): no saltation")}
    bar = Progress(args.grains * (n + 1), "hops", enabled=not args.json)
    sequences = []
    for g, rng in enumerate(grain_generators(seed, args.grains)):
        # the first grain's trajectory is recorded for the plot and the VTK file
        record = args.out is not None and g == 0
        sequences.append(run_hops(model, n, rng, record=record,
                                  progress=lambda i, g=g: bar.update(g * (n + 1) + i)))
    seq = sequences[0]
    result = {**base, **pooled_statistics(sequences, scene.flow["ustar"]), "below_threshold": False}
    if args.out is not None:
        with atomic_directory(args.out) as tmp:
            write_json(tmp / "summary.json", result)
            write_json(tmp / "provenance.json", provenance(Path(scene.source) if scene.source else None, seed))
            write_trajectory_vtk(tmp / "trajectory.vtk", seq.hops)
            plot_trajectory(tmp / "trajectory.png", seq.hops, model.diameter,
                            title=f"{len(seq.hops)} hops, {', '.join(scene.effect_names)}; bed {scene.bed['model']}")
        result["out"] = str(args.out)
    return result


def render(r: dict) -> str:
    if r["below_threshold"]:
        return r["message"]
    rows = [(k, f"{r[k]['mean']:.4g}", f"{r[k]['std']:.3g}")
            for k in ("length_D", "height_D", "duration_s", "velocity_ustar", "impact_angle_deg")]
    head = (f"{r['hops']} hops after the first ({r['grains']} grain(s)), bed '{r['bed_model']}', seed {r['seed']}, "
            f"U*/U*c = {r['transport']['ustar_ratio']:.2f}, deposits {r['deposits']}")
    text = head + "\n" + format_table(("quantity", "mean", "std"), rows)
    if "out" in r:
        text += f"\nwritten: {r['out']}/summary.json, trajectory.png, trajectory.vtk"
    return text
