"""``saltation transport CASE``: the bed-load rate Q*(theta) of the model's ensemble, clear water
and coupled to the flow, beside the published laws (``lagrangian_model.transport``).

The ``[transport]`` table of the case sets the Shields numbers (or U* list), the closure, the
coupling and the ensemble sizes. With ``--out DIR``: ``summary.json``, ``provenance.json`` and
plots: ``q_star.png`` (Q* against theta, log axes, beside every law), ``moving_grains.png``
(n_m and <u_p> against the excess Shields number) and, coupled, ``profiles.png`` (coupled
against clear-water U(y); beside it tau_f and tau_p over the depth), the directory
appearing only when complete. Exit 3 when the coupling does not converge.

``--workers N`` (a local Dask cluster of N processes) or ``--scheduler tcp://host:port`` (a
running Dask scheduler; ``scripts.sweep.cluster``) computes the Shields numbers' points in
parallel, one task each (single-threaded): each point's ensembles and fixed point are
independent of the others', every ensemble is seeded, so the numbers are those of a serial run.
"""
from __future__ import annotations

from pathlib import Path

from lagrangian_model.compiled_sequences import available_cores
from lagrangian_model.errors import InputError, RunError, SaltationError

from lagrangian_model.transport.curve import REFERENCE_LAWS, transport_curve
from lagrangian_model.transport.options import transport_options
from scripts.output import atomic_directory, check_output_dir, provenance, write_json
from scripts.progress import Progress
from scripts.scene_options import load_scene, require_step
from scripts.tables import format_table
from scripts.sweep.cluster import check_scheduler_address, dask_client
from scripts.workflow.transport_figures import write_plots

MAX_WORKERS = 1024

HELP = "bed-load transport rate Q*(theta) of the saltating ensemble, clear water and coupled, against published laws"


def add_arguments(parser) -> None:
    parser.add_argument("case", type=Path, help="case directory or case.toml with a [transport] table")
    parser.add_argument("--no-coupling", action="store_true", help="clear water only (overrides transport.coupling)")
    parser.add_argument("--threads", type=int, default=None, help="threads of each ensemble (default: the cores)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="points in parallel on a local Dask cluster of this many worker processes")
    where.add_argument("--scheduler", default=None,
                       help="points in parallel on a running Dask scheduler (tcp://host:port)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    parser.add_argument("--out", type=Path, default=None, help="write summary, provenance and plots here")


def run(args) -> dict:
    scene = load_scene(args.case)
    require_step(scene, "model", "saltation transport")
    if "transport" not in scene.run["steps"]:   # a model case without a [transport] table: its defaults
        scene = scene.replace({"run": {"steps": [*scene.run["steps"], "transport"]}, "transport": {}})
    if args.no_coupling:
        scene = scene.replace({"transport": {"coupling": False}})
    if args.threads is not None:
        from lagrangian_model.compiled_sequences import check_run_size
        check_run_size(1, 1, args.threads)
    parallel = args.workers is not None or args.scheduler is not None
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise InputError("--workers", f"must be in [1, {MAX_WORKERS}], got {args.workers}")
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    if parallel and args.threads is not None:
        raise InputError("--threads", "each Dask task runs its point on one thread: give --threads or "
                                      "--workers/--scheduler, not both")
    if args.out is not None:
        check_output_dir(args.out)
    opts = transport_options(scene)
    bar = Progress(opts.points if opts.ustar is None else len(opts.ustar), "points", quiet=args.quiet)
    run_points = dask_points(args.workers, args.scheduler) if parallel else None
    result = transport_curve(scene, args.threads, progress=lambda done, total: bar.update(done),
                             run_points=run_points)
    if args.out is not None:
        with atomic_directory(args.out) as tmp:
            result["files"] = ["summary.json", "provenance.json", *write_plots(tmp, result)]
            write_json(tmp / "summary.json", result)
            write_json(tmp / "provenance.json", provenance(Path(scene.source) if scene.source else None,
                                                           scene.run["seed"], {"threads": args.threads, "workers": args.workers,
                                                                                "scheduler": args.scheduler}))
        result["out"] = str(args.out)
    return result


def _point_on_worker(scene, theta, opts):
    """One point on a Dask worker, single-threaded."""
    from lagrangian_model.transport.point import transport_point

    return transport_point(scene, theta, opts, threads=1)


def dask_points(workers: int | None, scheduler: str | None):
    """A ``run_points`` for ``transport_curve``: every point a Dask task, on a local cluster of
    ``workers`` processes (at most one per point) or on ``scheduler``; a point's error is
    raised again naming its Shields number."""
    def run_points(scene, thetas, opts, progress):
        from dask.distributed import as_completed
        from distributed.scheduler import KilledWorker

        local = None if scheduler else min(workers or available_cores(), len(thetas))
        with dask_client(local, scheduler) as (client, _):
            futures = {client.submit(_point_on_worker, scene, theta, opts, pure=False): i
                       for i, theta in enumerate(thetas)}
            points = [None] * len(thetas)
            try:
                for done, future in enumerate(as_completed(futures), start=1):
                    i = futures[future]
                    try:
                        points[i] = future.result()
                    except KilledWorker:
                        raise RunError(f"theta {thetas[i]:.4g}: the Dask workers running it died (out of memory?)") from None
                    except InputError as exc:
                        raise InputError(exc.field, f"theta {thetas[i]:.4g}: {str(exc)[len(exc.field) + 2:]}") from None
                    except SaltationError as exc:
                        raise type(exc)(f"theta {thetas[i]:.4g}: {exc}") from None
                    if progress is not None:
                        progress(done, len(thetas))
            finally:
                client.cancel([f for f in futures if not f.done()])
        return points
    return run_points


def _fmt(x, spec=".3g"):
    return "-" if x is None else format(x, spec)


def render(r: dict) -> str:
    head = ("theta", "theta/theta_c", "Q* clear", "Q* coupled", *(f"/{n}" for n in ("WP", "MPM")), "n_m (1/m^2)",
            "u_p/U*", "F drag/bed", "iter")
    rows = []
    for p in r["points"]:
        cw, cp = p.get("clear_water"), p.get("coupled")
        final = cp or cw
        rows.append((f"{p['shields']:.4g}", f"{p['shields'] / p['shields_critical']:.3g}",
                     _fmt(cw and cw["Q_star"]["value"]), _fmt(cp and cp["Q_star"]["value"]),
                     *(_fmt(p.get(f"ratio_to_{n}")) for n in REFERENCE_LAWS),
                     _fmt(final and final["n_m"]["value"], ".4g"), _fmt(final and final["u_p_ustar"]),
                     _fmt(final and final["force_bed_impulse_N"]["value"] / final["force_drag_integral_N"]["value"],
                          ".4f"),
                     _fmt(p.get("coupling", {}).get("iterations"), "d")))
    text = [f"{r['case']}: {r['closure']} closure, coupling {'on' if r['coupling'] else 'off'}, threshold "
            f"{r['threshold']} (theta_c = {r['points'][0]['shields_critical']:.4g})", format_table(head, rows)]
    for label, fit in (("Q*", r["fit"]), ("Q* clear water", r["fit_clear_water"])):
        if fit:
            text.append(f"fit {label} = {fit['prefactor']:.3g} (theta - theta_c)^{fit['exponent']:.3f} "
                        f"over {fit['points']} points")
    for p in r["points"]:
        if "reason" in p:
            text.append(f"theta {p['shields']:.4g}: Q* = 0, {p['reason']}")
    text.append(f"Q* rises with theta: {'yes' if r['monotonic'] else 'NO'}; {r['seconds_per_point']:.2f} s per point")
    if r.get("out"):
        text.append(f"written: {r['out']}")
    return "\n".join(text)
