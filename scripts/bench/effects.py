"""``saltation bench effects``: what each optional effect changes in the hop statistics, and what it costs.

Scenes: ``cases/lee_hsu_run4`` (Run 4, D = 2.47 mm), ``cases/fine_sand_0p2mm`` and
``cases/gravel_15mm``, each loaded as ``saltation hops --case`` loads it (the command's scene
options, e.g. ``--rtol``, apply to all three). For each scene the rows are its default effect
set (the seed's: drag, lift, added_mass, gravity), that set plus each optional effect alone,
and plus all of them together. The optional effects are every effect in the registry
(``lagrangian_model.effects.EFFECTS``) outside the default set, followed by the requested ones
(``REQUESTED``: basset, magnus, turbulence); one of those not in the registry gives
a row marked "not available", and "all" then holds the ones that are.

Each row runs ``--grains`` grains of ``--hops`` hops (``sequences.simulate``, one thread, the
scene's seed or ``--seed``: every row draws from the same streams) and reports, for hop length
(D), height (D) and velocity (U*), the mean over the saltation hops and its standard error,
as every report gives them: the run's moments pooled by ``lagrangian_model.hop_quantities``
(grains as the independent replicates, since hops of one grain are correlated: for grain means
m_g of n_g hops, pooled mean m and N hops in all, SE^2 = sum n_g (m_g - m)^2 / ((G - 1) N);
``se_from`` says which estimate a row has).

The change relative to the default row, r = m/m0 - 1, carries the propagated error
SE_r = |m/m0| sqrt((SE/m)^2 + (SE0/m0)^2), which treats the two rows as independent; they
share the random streams, so this overstates the uncertainty of a small change (conservative).
The cost factor is the wall time per simulated hop (the compiled calls only, after a warm-up
that compiles the scene's program) relative to the default row of the same scene, measured in
this run; ``hops_per_s`` is its inverse. The machine and its load are in the result.

A row whose run fails (a hop its integrator cannot finish: IntegrationError) is reported as
"failed" with the message, and the study goes on.

With turbulence in the registry, its rows also give the mean flight duration over the
fluctuation's time scale T_L (the limit of the per-flight forcing, effects/turbulence.py).
"""
from __future__ import annotations

import argparse
import csv
import math
import os
from pathlib import Path

import numpy as np

from lagrangian_model import compiled_sequences as sequences
from lagrangian_model import hop_quantities
from lagrangian_model.effects import EFFECTS
from lagrangian_model.errors import InputError, IntegrationError
from scripts.bench import save, scene_defaults
from scripts.bench.throughput import machine
from scripts.output import check_output_dir
from scripts.progress import Progress
from scripts.scene_options import model_from_args
from scripts.tables import format_table

HELP = "what each optional effect changes in the hop statistics of three scenes, and what it costs"
# its own scenes and effect sets: no --case, no --effects
OPTIONS = {"--grains": 64, "--hops": 400, "--seed": None, "--quiet": False, **scene_defaults("--case", "--effects")}
REPO = Path(__file__).resolve().parents[2]
SCENES = ("lee_hsu_run4", "fine_sand_0p2mm", "gravel_15mm")
REQUESTED = ("basset", "magnus", "turbulence")
QUANTITIES = ("length_D", "height_D", "velocity_ustar")
MAX_HOPS = 100_000
MAX_GRAINS = 10_000
CSV_NAME, PNG_NAME = "effects.csv", "effects.png"


def optional_effects(default: tuple[str, ...], registered) -> list[str]:
    """The optional effects of a scene: registered ones outside its default set (registry order),
    then the requested ones not registered (yet)."""
    extra = [e for e in registered if e not in default]
    return extra + [e for e in REQUESTED if e not in default and e not in extra]


def row_sets(default: tuple[str, ...], registered) -> list[tuple[str, tuple[str, ...], bool]]:
    """(label, effect names, available) of each row: the default set, + each optional effect, + all
    of the registered optional ones (not available when none is registered)."""
    extra = optional_effects(default, registered)
    rows = [("default", tuple(default), True)]
    rows += [(f"+{e}", (*default, e), e in registered) for e in extra]
    present = tuple(e for e in extra if e in registered)
    rows.append(("all", (*default, *present), bool(present)))
    return rows


def row_statistics(moments: hop_quantities.Moments) -> dict:
    """``{"mean", "se", "se_from"}`` of each of ``QUANTITIES`` and the duration (s), from a run's
    pooled hop-quantity moments (``hop_quantities.statistics``)."""
    stats = hop_quantities.statistics(moments)
    return {name: {k: stats[name][k] for k in ("mean", "se", "se_from")} for name in (*QUANTITIES, "duration_s")}


def relative_change(mean, se, mean0, se0) -> tuple[float | None, float | None]:
    """(m/m0 - 1, its propagated standard error), None where a value is missing or m0 = 0."""
    if None in (mean, se, mean0, se0) or mean0 == 0.0 or mean == 0.0:
        return None, None
    ratio = mean / mean0
    return ratio - 1.0, abs(ratio) * math.sqrt((se / mean) ** 2 + (se0 / mean0) ** 2)


def _scene_args(args, scene_name: str, names: tuple[str, ...] | None):
    """A copy of the command's arguments that loads one scene (as ``hops --case``) with these
    effects (None: the case's own)."""
    copy = argparse.Namespace(**vars(args))
    copy.case = REPO / "cases" / scene_name
    copy.effects = None if names is None else ",".join(names)
    copy.command = "bench effects"
    return copy


def _default_names(args, scene_name: str) -> tuple[str, ...]:
    return model_from_args(_scene_args(args, scene_name, None)).scene.effect_names


def measure_row(args, scene_name: str, names: tuple[str, ...], hops: int, grains: int, seed: int | None) -> dict:
    """One row: the hop statistics and timing of ``grains`` x ``hops`` hops with effects ``names``."""
    model = model_from_args(_scene_args(args, scene_name, names))
    seed = model.scene.run["seed"] if seed is None else seed
    sequences.simulate(model, 1, seed, 1, threads=1)                    # compile the program, warm up
    run = sequences.simulate(model, hops, seed, grains, threads=1)
    row = {"hops": run.statistics["hops"], "hops_simulated": run.statistics["hops_simulated"],
           "seed": seed, "integrator": model.method, "seconds": run.seconds}
    row.update(row_statistics(run.moments))
    row["seconds_per_hop"] = run.seconds / max(row["hops_simulated"], 1)
    row["hops_per_s"] = row["hops_simulated"] / run.seconds if run.seconds > 0 else None
    if "turbulence" in names:
        t_l = next(e for e in model.effects if e.name == "turbulence").time_scale_s()
        row["turbulence_time_scale_s"] = t_l
        duration = row["duration_s"]["mean"]
        row["flight_over_time_scale"] = duration / t_l if duration is not None else None
    return row


def compare(rows: list[dict]) -> None:
    """Add each available row's change relative to the first (default) row and its cost factor."""
    base = rows[0]
    if "failed" in base:
        return
    base["relative_change"] = {q: {"value": 0.0, "se": None} for q in QUANTITIES}   # the reference itself
    base["cost_factor"] = 1.0
    for r in rows[1:]:
        if not r["available"] or "failed" in r:
            continue
        r["relative_change"] = {q: dict(zip(("value", "se"), relative_change(
            r[q]["mean"], r[q]["se"], base[q]["mean"], base[q]["se"]))) for q in QUANTITIES}
        r["cost_factor"] = r["seconds_per_hop"] / base["seconds_per_hop"] if base["seconds_per_hop"] > 0 else None


def effects_bench(args, hops: int, grains: int, seed: int | None, quiet: bool = False) -> dict:
    """Every row of every scene (module docstring), measured in one run."""
    registered = list(EFFECTS)
    plan = [(s, row_sets(_default_names(args, s), registered)) for s in SCENES]
    total = sum(len(rows) for _, rows in plan)
    bar = Progress(total, "effect rows", quiet=quiet)
    scenes, done = [], 0
    result = {"benchmark": "effects", "machine": machine(), "hops_per_grain": hops, "grains": grains,
              "threads": 1, "optional_effects": sorted({e for _, rows in plan for _, names, _ in rows[1:-1]
                                                        for e in names[-1:]}),
              "not_available": [e for e in REQUESTED if e not in registered], "scenes": scenes}
    for scene_name, sets in plan:
        rows = []
        for label, names, available in sets:
            row = {"row": label, "effects": list(names), "available": available}
            if available:
                try:
                    row.update(measure_row(args, scene_name, names, hops, grains, seed))
                except IntegrationError as exc:          # the row fails, the study goes on
                    row["failed"] = str(exc)
            rows.append(row)
            done += 1
            bar.update(done)
        compare(rows)
        scenes.append({"scene": scene_name, "case": f"cases/{scene_name}", "rows": rows})
    result["machine"]["load_average_at_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    return result


def _status(r: dict) -> str:
    """"not available", "failed: <why>" or "yes"."""
    if not r["available"]:
        return "not available"
    return f"failed: {r['failed']}" if "failed" in r else "yes"


def _reason(r: dict) -> str:
    """A failure's reason without where it happened and what to do about it."""
    return r["failed"].split(": ", 1)[-1].split(" (", 1)[0]


def _num(x, spec=".6g"):
    return "" if x is None else format(x, spec)


CSV_HEADER = ("scene", "row", "effects", "available", "hops",
              *(f"{q}_{k}" for q in QUANTITIES for k in ("mean", "se", "rel_change", "rel_change_se")),
              "seconds_per_hop", "cost_factor", "hops_per_s", "flight_over_time_scale")


def write_csv(result: dict, path: Path) -> None:
    """One line per (scene, row); empty cells where a row is not available."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_HEADER)
        for s in result["scenes"]:
            for r in s["rows"]:
                if not r["available"] or "relative_change" not in r:
                    w.writerow([s["scene"], r["row"], " ".join(r["effects"]), _status(r)]
                               + [""] * (len(CSV_HEADER) - 4))
                    continue
                cells = []
                for q in QUANTITIES:
                    rc = r["relative_change"][q]
                    cells += [_num(r[q]["mean"]), _num(r[q]["se"]), _num(rc["value"]), _num(rc["se"])]
                w.writerow([s["scene"], r["row"], " ".join(r["effects"]), "yes", r["hops"], *cells,
                            _num(r["seconds_per_hop"]), _num(r["cost_factor"]), _num(r["hops_per_s"]),
                            _num(r.get("flight_over_time_scale"))])


def plot(result: dict, path: Path) -> None:
    """Per scene, grouped bars of the relative change (%) of length, height and velocity with one
    standard error, one bar per optional row; a last panel with the cost factors."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = result["scenes"]
    fig, axes = plt.subplots(1, len(scenes) + 1, figsize=(4.2 * (len(scenes) + 1), 3.8))
    labels = [r["row"] for r in scenes[0]["rows"][1:]]
    width = 0.8 / max(len(labels), 1)
    x = np.arange(len(QUANTITIES))
    for ax, s in zip(axes, scenes):
        for i, r in enumerate(s["rows"][1:]):
            pos = x - 0.4 + (i + 0.5) * width
            if "relative_change" not in r:
                for p in pos:
                    ax.text(p, 0.0, "n/a" if not r["available"] else "failed", rotation=90, ha="center",
                            va="bottom", fontsize=7)
                continue
            vals = [100 * (r["relative_change"][q]["value"] or 0.0) for q in QUANTITIES]
            errs = [100 * (r["relative_change"][q]["se"] or 0.0) for q in QUANTITIES]
            ax.bar(pos, vals, width, yerr=errs, capsize=2, label=r["row"], color=f"C{i}")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xticks(x, ["length", "height", "velocity"])
        ax.set(ylabel="change vs default, %", title=s["scene"])
        ax.legend(fontsize=7)
    ax = axes[-1]
    for i, r_label in enumerate(labels):
        rows = [next(r for r in s["rows"] if r["row"] == r_label) for s in scenes]
        pos = np.arange(len(scenes)) - 0.4 + (i + 0.5) * width
        if not any("cost_factor" in r for r in rows):
            for p, r in zip(pos, rows):
                ax.text(p, 1.0, "failed" if r["available"] else "n/a", rotation=90, ha="center", va="bottom",
                        fontsize=7)
            continue
        ax.bar(pos, [r.get("cost_factor") or 0.0 for r in rows], width, label=r_label, color=f"C{i}")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xticks(np.arange(len(scenes)), [s["scene"] for s in scenes], rotation=15, fontsize=7)
    ax.set(ylabel="wall time per hop / default", title="cost factor")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def check_arguments(args) -> tuple[int, int]:
    """(hops, grains) of the bench, refusing sizes out of range."""
    if not 1 <= args.hops <= MAX_HOPS:
        raise InputError("--hops", f"must be in [1, {MAX_HOPS}], got {args.hops}")
    if not 2 <= args.grains <= MAX_GRAINS:
        raise InputError("--grains", f"must be in [2, {MAX_GRAINS}] (the standard errors need two grains), "
                                     f"got {args.grains}")
    return args.hops, args.grains


def run(args) -> dict:
    """``saltation bench effects``: measure, then write effects.csv, effects.json, effects.png and
    provenance.json into ``--out``/effects."""
    hops, grains = check_arguments(args)
    for scene_name in SCENES:          # every scene with the scene options, before any work
        _default_names(args, scene_name)
    out = check_output_dir(args.out / "effects")
    result = effects_bench(args, hops, grains, args.seed, quiet=args.quiet or args.json)
    return save(out, "effects", result, _write_table_and_plot, seed=args.seed,
                extra={"scenes": [f"cases/{s}" for s in SCENES]})


def _write_table_and_plot(result: dict, tmp: Path) -> list[str]:
    write_csv(result, tmp / CSV_NAME)
    plot(result, tmp / PNG_NAME)
    return [CSV_NAME, PNG_NAME]


def render(r: dict) -> str:
    """The table of every scene's rows."""
    text = [f"{r['grains']} grains x {r['hops_per_grain']} hops per row, 1 thread; "
            f"load {r['machine']['load_average_1_5_15'][0]:.2f} at start (cost factors hold within this run)"]
    for s in r["scenes"]:
        rows = []
        for row in s["rows"]:
            if "relative_change" not in row:
                rows.append((row["row"], "failed (below)" if "failed" in row else "not available", "", "", "", ""))
                continue
            cells = []
            for q in QUANTITIES:
                rc = row["relative_change"][q]
                change = "" if row["row"] == "default" or rc["value"] is None else \
                    f" ({100 * rc['value']:+.1f} +- {100 * rc['se']:.1f} %)"
                cells.append(f"{_num(row[q]['mean'], '.4g')} +- {_num(row[q]['se'], '.2g')}{change}")
            rows.append((row["row"], *cells, _num(row["cost_factor"], ".2f"), _num(row["hops_per_s"], ".4g")))
        text += ["", s["scene"] + ":", format_table(("effects", "length, D", "height, D", "velocity, U*",
                                                     "cost factor", "hops/s"), rows)]
        text += [f"{row['row']} failed: {_reason(row)}" for row in s["rows"] if "failed" in row]
        ratio = [row.get("flight_over_time_scale") for row in s["rows"] if row.get("flight_over_time_scale")]
        if ratio:
            text.append(f"turbulence: mean flight duration / T_L = {ratio[0]:.3g} (its fluctuation is a smooth "
                        "function of time over each flight; see effects/turbulence.py for the limit)")
    text.append(f"written: {r['out']}/" + ", ".join(r["files"]))
    return "\n".join(text)
