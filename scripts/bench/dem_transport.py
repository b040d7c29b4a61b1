"""Cost and accuracy of the two-way coupled mobile bed: ``saltation bench dem-transport``.

On a mobile-bed case (``--case``, default cases/dem_bedload_ci; cases/dem_bedload_6mm for the
6 mm bed) it runs, from the stored settled bed:

- the coupled bed (``dem_validation.two_way``) for ``DURATION`` s of transport, and LIGGGHTS
  alone on the same settled bed (its weight along the slope, no fluid) for the same steps, in
  one run and in runs of one coupling interval each with the coupling's gathers of x and v: the
  wall seconds per grain-step of each, and the coupling's share of the coupled run (the seconds
  outside LIGGGHTS's runs and transfers);
- what accuracy costs: the coupled run at coupling intervals ``INTERVALS`` times the case's and
  Young's moduli ``STIFFNESS`` times the case's, each with its run's mean Q* and mean streamwise
  grain velocity (a short-run proxy: the bed is still spinning up) beside the case's setting,
  and its wall seconds.

The first coupled run warms the compiled drag loop and is not timed. Timings depend on the
machine's load (recorded); they are not asserted anywhere.
"""
from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from lagrangian_model.errors import InputError, RunError
from scripts.bench import save
from scripts.bench.throughput import machine
from scripts.output import REPO_ROOT, check_output_dir

HELP = ("wall seconds per grain-step of the two-way coupled mobile bed against LIGGGHTS alone, the "
        "coupling's share, and Q* against coupling interval and grain stiffness")
OPTIONS = {"--case": None, "--quiet": False}
DEFAULT_CASE = REPO_ROOT / "cases" / "dem_bedload_ci"
DURATION = 0.1                      # s of transport per run
INTERVALS = (0.25, 0.5, 1.0, 1.5)   # coupling interval, times the case's
STIFFNESS = (1.0, 4.0)              # Young's modulus, times the case's


def _load(case, changes: dict):
    from dem_validation.config import load_bedload_case

    return load_bedload_case(Path(case), {"dem.bed.duration": DURATION, "dem.bed.average_from": 0.0, **changes})


def _grains(result: dict) -> int:
    g = result["grains"]
    return g["mobile"] + g["fixed"]


def coupled(case, changes: dict) -> dict:
    """One coupled run of ``DURATION`` s with the case's keys ``changes``: its timings (s), cost per
    grain-step (s), mean Q* and mean streamwise velocity of the mobile grains (m/s); or its error."""
    from dem_validation import two_way

    cfg, bed = _load(case, changes)
    with tempfile.TemporaryDirectory(prefix="saltation-bench-dem-transport-") as work:
        try:
            r = two_way.run(cfg, bed, Path(work))
        except RunError as exc:
            return {"changes": changes, "error": str(exc)}
    q = np.asarray(r["series"]["q_star"])
    grain_steps = r["steps"] * _grains(r)
    scale = math.sqrt((bed.density_ratio - 1.0) * bed.gravity * bed.diameter**3)
    area = r["box_m"][0] * r["box_m"][1]
    return {"changes": changes, "dt_s": r["dt_s"], "coupling_interval_s": r["coupling_interval_s"],
            "coupling_steps": r["coupling_steps"],
            "steps": r["steps"], "grains": _grains(r), "timing_s": r["timing_s"],
            "seconds_per_grain_step": r["timing_s"]["transport"] / grain_steps,
            "coupling_share": r["timing_s"]["coupling"] / r["timing_s"]["transport"],
            "q_star_mean": float(q.mean()),
            "grain_velocity_m_s": float(q.mean() * scale * area / (r["grains"]["mobile"] * bed.grain_volume))}


def liggghts_alone(case, steps: int, every: int | None = None) -> dict:
    """LIGGGHTS on the case's settled bed, its full weight along the slope and its submerged
    weight normal to it, no fluid: ``steps`` steps of the coupled run's dt, timed (s), in one run
    or (``every``) in runs of ``every`` steps each followed by a gather of x and v."""
    from dem_validation import fluid_forcing, mobile_bed, two_way

    cfg, bed = _load(case, {})
    dt = mobile_bed.time_step(cfg, two_way.design_speed(bed))
    with tempfile.TemporaryDirectory(prefix="saltation-bench-dem-alone-") as work:
        lmp, types = mobile_bed.open_settled(cfg, bed, Path(work), dt)
        with lmp:
            lmp.commands([fluid_forcing.hydrostatic_gravity_command("grains", bed.gravity, bed.density,
                                                                     bed.fluid_density, bed.slope)])
            lmp.run(0, True)
            t0 = time.perf_counter()
            if every is None:
                lmp.run(steps)
            else:
                for _ in range(steps // every):
                    lmp.batch([("run", (every,)), ("gather", ("x",)), ("gather", ("v",))])
            seconds = time.perf_counter() - t0
    return {"steps": steps, "every": every, "grains": len(types), "seconds": seconds,
            "seconds_per_grain_step": seconds / (steps * len(types))}


def run(args) -> dict:
    """``saltation bench dem-transport``: dem_transport.json and provenance.json into ``--out``/dem-transport."""
    import sys

    from dem_validation.config import load_bedload_case

    case = Path(args.case) if args.case else DEFAULT_CASE
    cfg, bed = load_bedload_case(case)        # InputError naming the field, before any work
    out = check_output_dir(args.out / "dem-transport")

    def say(text):
        if not args.quiet:
            print(text, file=sys.stderr, flush=True)

    say("warm-up run (compiles the drag loop)")
    coupled(case, {})
    say("coupled run at the case's settings")
    base = coupled(case, {})
    if "error" in base:
        raise InputError("--case", f"the case's own coupled run failed: {base['error']}")
    say(f"LIGGGHTS alone, {base['steps']} steps")
    alone = liggghts_alone(case, base["steps"])
    say(f"LIGGGHTS alone, {base['steps']} steps in runs of {base['coupling_steps']}")
    chunked = liggghts_alone(case, base["steps"], base["coupling_steps"])
    sweep = []
    for factor in INTERVALS:
        for stiff in STIFFNESS:
            say(f"coupling interval x{factor:g}, Young's modulus x{stiff:g}")
            row = base if factor == 1.0 and stiff == 1.0 else coupled(
                case, {"dem.coupling.interval": factor * bed.coupling_interval,
                       "dem.youngs_modulus": stiff * cfg.youngs_modulus})
            row = {**row, "interval_factor": factor, "stiffness_factor": stiff}
            if "error" not in row:
                row["q_star_relative_to_case"] = row["q_star_mean"] / base["q_star_mean"] - 1.0
                row["seconds_relative_to_case"] = row["timing_s"]["transport"] / base["timing_s"]["transport"]
            sweep.append(row)
    result = {"benchmark": "dem-transport", "machine": machine(), "case": str(case), "duration_s": DURATION,
              "coupled": base, "liggghts_alone": alone, "liggghts_alone_in_intervals": chunked,
              "coupled_over_alone": base["seconds_per_grain_step"] / alone["seconds_per_grain_step"],
              "sweep": sweep}
    return save(out, "dem_transport", result, case=case / "case.toml" if case.is_dir() else case, seed=bed.seed)


def render(r: dict) -> str:
    """The cost rows, then one row per coupling interval and stiffness."""
    c, a, b = r["coupled"], r["liggghts_alone"], r["liggghts_alone_in_intervals"]
    lines = [f"{r['case']}: {c['grains']} grains, {c['steps']} steps of {c['dt_s']:.3g} s ({r['duration_s']:g} s)",
             f"coupled:        {c['seconds_per_grain_step'] * 1e6:.3g} us per grain-step "
             f"({c['timing_s']['transport']:.2f} s; coupling {c['coupling_share']:.0%} of it)",
             f"LIGGGHTS alone: {a['seconds_per_grain_step'] * 1e6:.3g} us per grain-step ({a['seconds']:.2f} s); "
             f"coupled / alone {r['coupled_over_alone']:.2f}",
             f"LIGGGHTS alone in runs of {b['every']} steps with gathers: {b['seconds_per_grain_step'] * 1e6:.3g} us "
             f"per grain-step ({b['seconds']:.2f} s)",
             "interval  stiffness  interval_s  dt_s      Q*_mean   dQ*/Q*   v_grain_m_s  seconds  x case"]
    for row in r["sweep"]:
        head = f"x{row['interval_factor']:<8g} x{row['stiffness_factor']:<9g}"
        if "error" in row:
            lines.append(f"{head} refused: {row['error'].split(':', 1)[0]}")
            continue
        lines.append(f"{head} {row['coupling_interval_s']:<11.3g} {row['dt_s']:<9.3g} {row['q_star_mean']:<9.4g} "
                     f"{row['q_star_relative_to_case']:<+8.3f} {row['grain_velocity_m_s']:<12.4g} "
                     f"{row['timing_s']['transport']:<8.2f} {row['seconds_relative_to_case']:.2f}")
    return "\n".join(lines) + f"\nwritten: {r['out']}"
