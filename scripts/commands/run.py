"""``saltation run CASE``: the whole workflow of a case, its comparisons, and a result directory.

The case's ``run.steps`` run as a small graph of the registered steps
(``scripts/workflow/steps.py``): flow (log law, table or OpenFOAM) -> model ensemble -> the DEM
cross-checks the case names -> comparisons with its ``[reference]``; the summary is built once,
as they run. Scene options override the case once and reach every step. Each expensive step is
a run-store entry, so an unchanged rerun does no solver or model work (each step says whether
it was reused). Outputs go to ``results/<case>/`` (or ``--out``) under the output
contract: ``summary.json``, ``provenance.json``, figures, VTK files and ``report.html``; a case
run from inside its directory (``run .``, ``run case.toml``) is named after that directory.
The exit code is 0 for a finished run whatever its verdict (``saltation regress`` is the gate).
"""
from __future__ import annotations

import time
from pathlib import Path

from lagrangian_model.errors import InputError

HELP = ("run a case's steps (flow, model ensemble, DEM cross-checks, comparisons with [reference]) and write "
        "summary.json, provenance.json, figures, VTK and report.html")

# option -> (schema path, help): the run table's numbers, overridden like the scene options
RUN_OPTIONS = {"--hops": ("run.hops", "hops per grain after the first (default: run.hops)"),
               "--grains": ("run.grains", "grains of the model ensemble (default: run.grains)"),
               "--seed": ("run.seed", "seed of every random stream (default: run.seed)"),
               "--threads": ("run.threads", "parallel workers, 0 = one per core (default: run.threads)")}


def add_arguments(parser) -> None:
    """CASE, the scene options, the run numbers and ``--out``."""
    from scripts.scene_options import add_scene_arguments

    parser.add_argument("case_dir", nargs="?", type=Path, default=None, metavar="CASE",
                        help="case directory or case.toml (default cases/lee_hsu_run4)")
    add_scene_arguments(parser)
    for flag, (_, text) in RUN_OPTIONS.items():
        parser.add_argument(flag, type=int, default=None, help=text)
    parser.add_argument("--out", type=Path, default=None,
                        help="result directory (default results/<case>): a new directory or an earlier result")


def scene_of(args):
    """The case of CASE (or ``--case``) with the scene and run options applied once, validated."""
    from scripts.scene_options import SEED_CASE, apply_options, scene_from_args

    if args.case_dir is not None and args.case is not None and args.case_dir != args.case:
        raise InputError("--case", f"two cases given: CASE {args.case_dir} and --case {args.case}")
    # a run is of a case: without one, the seed's named set (the demo, with its [reference])
    args.case = next((c for c in (args.case, args.case_dir) if c is not None), SEED_CASE)
    scene = scene_from_args(args)
    options = {flag: (path, getattr(args, flag[2:])) for flag, (path, _) in RUN_OPTIONS.items()
               if getattr(args, flag[2:]) is not None}
    return apply_options(scene, options)


def run(args) -> dict:
    """Check everything, run the steps, write the result; its JSON object."""
    from scripts.output import check_output_dir, write_result
    from scripts.workflow import graph, outputs, summary
    from scripts.progress import StepProgress

    scene = scene_of(args)
    steps = graph.plan(scene)
    graph.check(scene, steps)
    name = summary.case_name(scene)
    target = check_output_dir(args.out if args.out is not None else Path("results") / name)
    start = time.perf_counter()
    with StepProgress(enabled=not args.json) as bars:
        state = graph.execute(scene, steps, bars)
        result = state.summary
        with bars.step("outputs"):
            record = outputs.provenance_record(state, time.perf_counter() - start)
            write_result(target, "--out", lambda tmp: outputs.write(tmp, state, result, record))
    return {**result, "statistics": result.get("hops"), "steps": [r.as_dict() for r in state.records],
            "out": str(target)}


def render(r: dict) -> str:
    """Steps, statistics, comparisons and a one-line verdict."""
    from scripts.tables import format_table
    from scripts.workflow.steps import REGISTRY
    from scripts.workflow.summary import moments_of

    lines = [f"saltation run {r['case']} (seed {r['seed']})"]
    steps = [(s["name"], "reused" if s["cached"] else ("ran" if s["entry"] else "ran, nothing to store"),
              f"{s['seconds']:.2f}", s["detail"]) for s in r["steps"]]
    lines += [format_table(("step", "result", "seconds", "detail"), steps), ""]
    if "dem_transport" in r:   # a mobile bed: its Shields number is its momentum balance's, not the log law's
        bed = r["dem_transport"]
        lines += [f"mobile bed: Shields number {bed['shields_depth']:.3f} (fluid weight above the bed surface, "
                  f"rho g h S), {bed['shields']:.3f} (fluid + grain stress at it); the log law's U*/U*c is not used", ""]
    else:
        lines += [f"U*/U*c = {r['transport']['ustar_ratio']:.3f}", ""]
    for name in r["steps_run"]:   # each step's statistics tables, as it declares them
        for table, title in REGISTRY[name].report_tables:
            if not r.get(table):
                continue
            counts, moments = moments_of(r[table])
            lines += [f"{title}: " + ", ".join(f"{k} {v}" for k, v in counts.items()),
                      format_table(("quantity", "mean", "std"), [(k, _fmt(m), _fmt(s)) for k, m, s in moments]), ""]
    if r["comparisons"]:
        rows = [(c["quantity"], c["origin"], c.get("shown") or _fmt(c["model"]), _fmt(c["reference"]), _fmt(c["ratio"], ".3f"),
                 ("+-" if c["rule"] == "absolute" else "x/") + _fmt(c["tolerance"]), "known disagreement" if c["verdict"] == "known" else c["verdict"])
                for c in r["comparisons"]]
        lines += [format_table(("quantity", "origin", "model +- SE", "reference", "ratio", "tolerance", "verdict"), rows),
                  "a reference passes when its tolerance band overlaps model +- 2 SE"]
        lines += [f"known disagreement, {c['quantity']}: {c['known_disagreement']}" for c in r["comparisons"]
                  if c["verdict"] == "known"] + [""]
    n = len(r["comparisons"])
    failed = sum(not c["pass"] for c in r["comparisons"])
    reused = sum(s["cached"] for s in r["steps"])
    known = sum(c["verdict"] == "known" for c in r["comparisons"])
    verdict = {"pass": f"PASS ({n - known} of {n} comparisons within tolerance"
                       + (f", {known} known disagreement{'s' if known > 1 else ''})" if known else ")"),
               "fail": f"FAIL ({failed} of {n} comparisons outside tolerance)",
               "unchecked": "UNCHECKED (" + ("the case has no [reference] numbers" if "compare" in r["steps_run"]
                                             else "run.steps names no compare step") + ")"}[r["verdict"]]
    lines.append(f"verdict: {verdict}; {reused} of {len(r['steps'])} steps reused from the run store")
    lines.append(f"report: {r['out']}/report.html")
    return "\n".join(lines)


def _fmt(value, spec: str = ".4g") -> str:
    return "n/a" if value is None else format(value, spec)
