"""The ``transport`` step of ``saltation run``: the case's bed-load curve Q*(theta) from its
``[transport]`` table (``lagrangian_model.transport.curve``), clear water and coupled to the
flow as the table says. Not stored in the run store: the ensembles are re-run (seconds per point).
Its summary table is ``bedload`` (``transport`` is the flow's threshold table): the fits, every
point, and for a ``[reference]`` the first REFERABLE_POINTS points by their index in the case's
Shields range (0: the lowest), ``bedload.point_<i>.shields`` and ``bedload.point_<i>.Q_star``
({mean, se}: the final Q*, coupled where the coupling is on, and its standard error).
"""
from __future__ import annotations

from pathlib import Path

from lagrangian_model.transport.curve import shields_numbers, transport_curve
from lagrangian_model.transport.options import transport_options

from .step import Step

REFERABLE_POINTS = 10   # points a [reference] may name (bedload.point_0 ... point_9)

PLOT_CAPTIONS = {
    "q_star.png": "Q*(theta) of the model beside the published bed-load laws",
    "moving_grains.png": "moving grains per bed area and their mean velocity against the excess Shields number",
    "profiles.png": "coupled and clear-water velocity profiles, and the fluid and grain stress over the depth",
}


def check(scene) -> None:
    """The Shields numbers of the ``[transport]`` table exist (InputError naming the key), before any run."""
    shields_numbers(scene, transport_options(scene))


def run(state, update) -> tuple[bool, None, str]:
    """Fill ``state.transport_curve`` with the curve; (cached, entry, detail)."""
    scene = state.scene
    state.transport_curve = transport_curve(scene, scene.run["threads"] or None, progress=update)
    r = state.transport_curve
    fit = r["fit"]
    moving = sum(1 for p in r["points"] if p["Q_star"] > 0)
    detail = (f"{len(r['points'])} Shields numbers ({moving} with transport), {r['closure']} closure, coupling "
              f"{'on' if r['coupling'] else 'off'}"
              + (f": Q* = {fit['prefactor']:.3g} (theta - theta_c)^{fit['exponent']:.3f}" if fit else ""))
    return False, None, detail


def without_times(value):
    """``value`` without its wall times (a summary holds the same bytes for the same case and seed)."""
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items() if "seconds" not in k}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def summary(state) -> dict:
    """``bedload``: closure, coupling, the fits, monotonicity and every point (no wall times)."""
    r = state.transport_curve
    keep = ("closure", "coupling", "threshold", "fit", "fit_clear_water", "monotonic", "points")
    table = {k: r[k] for k in keep if k in r}
    for i, p in enumerate(r["points"][:REFERABLE_POINTS]):
        table[f"point_{i}"] = {"shields": p["shields"], "Q_star": final_q_star(p)}
    return {"bedload": without_times(table)}


def final_q_star(point: dict) -> dict:
    """{mean, se} of a point's final Q* (coupled if it was coupled, else clear water); se 0 where
    Q* = 0 was decided without an ensemble (below threshold, no balance)."""
    final = point.get("coupled") or point.get("clear_water")
    se = final["Q_star"]["se"] if final and final["Q_star"]["value"] == point["Q_star"] else 0.0
    return {"mean": point["Q_star"], "se": se}


def write(state, out: Path, title: str) -> list:
    """The transport plots (``saltation transport``'s) into ``out``."""
    from .transport_figures import write_plots

    return [(name, PLOT_CAPTIONS.get(name)) for name in write_plots(out, state.transport_curve)]


STEP = Step(name="transport", run=run, check=check, tables=("transport",), state=("transport_curve",),
            summary=summary, quantities=("bedload.fit.exponent", "bedload.fit.prefactor",
                                         "bedload.fit_clear_water.exponent",
                                         *(f"bedload.point_{i}.{q}" for i in range(REFERABLE_POINTS)
                                           for q in ("shields", "Q_star.mean"))),
            write=write)
