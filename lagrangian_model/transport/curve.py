"""The transport curve of a case: Q* at the ``[transport]`` table's Shields numbers, the fitted
exponent against the excess Shields number, monotonicity, and the cost per point.

Shields numbers: ``transport.ustar`` converted, or ``points`` geometrically spaced from
``shields_ratio_min`` x theta_c (the case's criterion) to ``shields_max``.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InputError
from ..threshold import transport_stage
from .laws import LAWS
from .options import transport_options
from .point import shields_of, transport_point

REFERENCE_LAWS = ("wong_parker", "meyer_peter_mueller")   # the ratios reported for every point


def shields_numbers(scene, opts) -> list[float]:
    """The Shields numbers of the curve (module docstring)."""
    if opts.ustar is not None:
        return [shields_of(scene, u) for u in opts.ustar]
    theta_c = transport_stage(scene)["shields_critical"]
    low = opts.shields_ratio_min * theta_c
    if not low <= opts.shields_max:
        raise InputError("transport.shields_max", f"{opts.shields_max:g} is below the lowest Shields number "
                                                  f"shields_ratio_min x theta_c = {low:.4g}")
    if opts.points == 1:
        return [low]
    return [float(x) for x in np.geomspace(low, opts.shields_max, opts.points)]


def power_fit(excess, q_star) -> dict | None:
    """Least-squares fit of log Q* = log a + b log(theta - theta_c) over the points with Q* > 0:
    {exponent b, prefactor a, points}; None for fewer than 2 such points."""
    pts = [(x, q) for x, q in zip(excess, q_star) if x > 0 and q > 0]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    b, log_a = np.polyfit(x, y, 1)
    return {"exponent": float(b), "prefactor": float(math.exp(log_a)), "points": len(pts)}


def serial_points(scene, thetas, opts, threads=None, progress=None) -> list[dict]:
    """``point.transport_point`` at each Shields number in turn; ``progress(done, total)`` after each."""
    points = []
    for i, theta in enumerate(thetas):
        points.append(transport_point(scene, theta, opts, threads))
        if progress is not None:
            progress(i + 1, len(thetas))
    return points


def transport_curve(scene, threads=None, progress=None, run_points=None) -> dict:
    """Every point of the case's curve (``point.transport_point``), with the ratios of Q* to
    REFERENCE_LAWS, the fitted exponents (clear water and coupled), whether Q* rises with theta,
    and the wall time per point (s). ``progress(done, total)`` after each point.
    ``run_points(scene, thetas, opts, progress)`` computes the points (each independent of the
    others: its clear-water ensemble and its own fixed point), in the order of ``thetas``;
    None: one after the other here, on ``threads`` threads each."""
    opts = transport_options(scene)
    thetas = shields_numbers(scene, opts)
    t0 = time.perf_counter()
    if run_points is None:
        points = serial_points(scene, thetas, opts, threads, progress)
    else:
        points = run_points(scene, thetas, opts, progress)
    for p in points:
        for name in REFERENCE_LAWS:
            law = p["laws"][name]
            p[f"ratio_to_{name}"] = p["Q_star"] / law if law > 0 else None
    seconds = time.perf_counter() - t0
    excess = [p["excess_shields"] for p in points]
    moving = [p for p in points if "clear_water" in p]
    q = [p["Q_star"] for p in points]
    out = {"case": str(scene.source), "grain": {"diameter_m": scene.grain["diameter"],
                                                "density_kg_m3": scene.grain["density"]},
           "closure": opts.closure, "coupling": opts.coupling, "points": points,
           "threshold": transport_stage(scene)["criterion_source"],
           "fit": power_fit(excess, q),
           "fit_clear_water": power_fit([p["excess_shields"] for p in moving],
                                        [p["clear_water"]["Q_star"]["value"] for p in moving]),
           "monotonic": all(b > a or a == b == 0.0 for a, b in zip(q, q[1:])),
           "seconds": seconds, "seconds_per_point": seconds / len(points),
           "laws": {n: {"source": law.source, "formula": law.formula,
                        "threshold": "fixed" if law.theta_c is not None else "the case's"} for n, law in LAWS.items()}}
    return out
