"""``saltation dem-transport CASE``: two-way coupled bedload of a mobile DEM bed (LIGGGHTS) under a
1-D fluid column, its transport rate Q* and Shields number, with bedload laws beside them; the
grains' VTK, the column's VTK and the plots of the ``dem_transport`` step go into its run directory."""
from __future__ import annotations

import tempfile
from pathlib import Path

HELP = ("pour and settle a mobile bed in a bi-periodic box, drive it with a two-way coupled fluid column "
        "(LIGGGHTS through its library) and report Q*(t), its steady mean, the profiles and the Shields number")

OPTIONS = {"--duration": "dem.bed.duration", "--average-from": "dem.bed.average_from", "--slope": "flow.slope",
           "--seed": "run.seed", "--np": "dem.np", "--fluctuations": "dem.coupling.fluctuations"}


def add_arguments(parser) -> None:
    parser.add_argument("case", nargs="?", default=None,
                        help="mobile-bed case: a directory holding case.toml, or the file; run.steps names dem_transport "
                             "(default cases/dem_bedload_6mm)")
    parser.add_argument("--duration", type=float, default=None, help="simulated transport, s (default: dem.bed)")
    parser.add_argument("--average-from", type=float, default=None,
                        help="steady means from this time, s (default: dem.bed)")
    parser.add_argument("--slope", type=float, default=None, help="bed slope, rad (default: flow.slope)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the bed (default: run.seed)")
    parser.add_argument("--np", type=int, default=None,
                        help="MPI ranks of the LIGGGHTS library session (default: dem.np)")
    parser.add_argument("--fluctuations", default=None,
                        help="turbulent fluctuations at the grains: none | random_walk (default: dem.coupling)")


def bedload_laws(shields: float) -> dict:
    """Q* of Meyer-Peter & Mueller (1948) and of Wong & Parker (2006) at the Shields number
    ``shields``, each with its own fixed threshold (0 below it)."""
    from lagrangian_model.transport.laws import transport_rate

    return {name: transport_rate(name, shields, 0.0) for name in ("meyer_peter_mueller", "wong_parker")}


def run(args) -> dict:
    from dem_validation import two_way
    from dem_validation.config import REPO_ROOT, load_bedload_case
    from scripts.workflow.dem_transport_step import write_outputs

    case_dir = Path(args.case or REPO_ROOT / "cases" / "dem_bedload_6mm")
    changes = {key: getattr(args, flag.lstrip("-").replace("-", "_")) for flag, key in OPTIONS.items()}
    cfg, bed = load_bedload_case(case_dir, {k: v for k, v in changes.items() if v is not None})
    # the LIGGGHTS logs of this run, kept for reading: not a keyed run-store entry, so not in the store
    workdir = Path(tempfile.mkdtemp(prefix=f"saltation-dem-transport-{case_dir.name}-seed{bed.seed}-"))
    result = two_way.run(cfg, bed, workdir)
    result.update({"case": str(case_dir), "run_dir": str(workdir), "seed": bed.seed, "slope_rad": bed.slope,
                   "laws_at_shields_depth": bedload_laws(result["shields_depth"]),
                   "laws_at_shields": bedload_laws(result["shields"])})
    result["files"] = [name for name, _ in write_outputs(workdir, result, f"{case_dir.name}, seed {bed.seed}")]
    return result


def _mean(stat: dict) -> str:
    return "-" if stat["mean"] is None else f"{stat['mean']:.3g} +- {stat['se']:.2g}"


def render(result: dict) -> str:
    q = result["q_star"]
    b = result["balance_pa"]
    laws = result["laws_at_shields_depth"]
    lines = [f"two-way coupled bed: {result['grains']['mobile']} mobile + {result['grains']['fixed']} fixed grains, "
             f"dt {result['dt_s']:.3g} s, coupling every {result['coupling_steps']} steps, "
             f"{result['wall_time_s']:.3g} s wall (transport {result['timing_s']['transport']:.3g} s, "
             f"{result['timing_s']['coupling'] / result['timing_s']['transport']:.0%} of it in the coupling)",
             f"Q* = {q['mean']:.4g} +- {q['error']:.2g} (block-averaged, {q['blocks']} blocks over {result['window_s']:.3g} s)",
             f"Shields: fluid weight above the bed surface (rho g h S) {result['shields_depth']:.4g}; fluid + grain "
             f"stress there {result['shields']:.4g}; fluid stress only {result['shields_fluid']:.4g}",
             f"  at rho g h S: Meyer-Peter & Mueller Q* = {laws['meyer_peter_mueller']:.4g}; "
             f"Wong & Parker Q* = {laws['wong_parker']:.4g}",
             f"momentum balance (Pa): driving {b['driving']:.4g} = d/dt {b['momentum_rate']:.3g} + tau_f(bottom) "
             f"{b['tau_f_bottom']:.4g} + tau_p(bottom) {b['tau_p_bottom']:.4g}; residual {b['residual']:.2g}",
             f"hops: {result['hops']['hops']}, length {_mean(result['hops']['length_D'])} D, height "
             f"{_mean(result['hops']['height_D'])} D, speed {_mean(result['hops']['velocity_ustar'])} U*",
             f"run directory (logs, {', '.join(result['files'])}): {result['run_dir']}"]
    return "\n".join(lines)
