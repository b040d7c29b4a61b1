"""``integrator.accuracy``: the cheapest integrator and tolerance whose error an ensemble cannot see.

The target is the integration error of the mean hop length relative to the ensemble's own
statistical error: error <= accuracy x SE (default 0.1: the integration error is a tenth of
the standard error of the mean, so it adds 0.5 % to the total in quadrature). The choice is
made from accuracy-cost measurements on the scene itself, in three parts:

1. a pilot ensemble (``PILOT_GRAINS`` grains x ``PILOT_HOPS`` hops at rtol ``PILOT_RTOL``)
   gives real launch states and the relative SE of the mean hop length per grain mean; the
   run's relative SE is that scaled by sqrt(pilot grains / run grains) (the grains' means are
   independent; a grain's hops are correlated, so the hops within a grain are not counted as
   independent), times sqrt(pilot hops / run hops) for the longer grains (an estimate: the
   SE the run reports afterwards is the measured one);
2. every adaptive compiled method (dopri5, rosenbrock) over the ladder ``RTOLS`` integrates
   first hops from ``N_LAUNCHES`` of those launch states; the error is the RMS relative
   hop-length error against dopri5 at rtol 1e-13 (an upper bound of the error of the mean,
   which is what the target is about: systematic errors do not average out, so the bound is
   kept), the cost the mean RHS evaluations per hop (deterministic; the RHS dominates a hop's
   time, docs/performance.md), counting rosenbrock's Jacobian differences;
3. the cheapest (method, rtol) whose error is within the target is chosen; a method named in
   the case (``integrator.method`` given) restricts the choice to it; an ``integrator.rtol``
   given explicitly wins outright (nothing is measured). A target that no point reaches is
   refused (InputError on ``integrator.accuracy``) naming the smallest error reached.

Integration errors follow the tolerance (the seams of the right-hand side are located,
core.py), so the ladder is monotone in practice and its half-decade spacing is the resolution
of the choice.

The measurements of parts 1 and 2 (the pilot's relative SE and the points) depend on the scene,
its profile and the seed, not on the run's size or on ``integrator.method``, ``rtol`` and
``accuracy`` (which only pick among the points). With ``store`` they are kept in the run store
(kind ``integrator-pilot``, keyed on exactly those inputs, the package's code and the numba
and numpy versions), so a rebuild of the model ensemble, also one of another size or target,
reuses them instead of measuring again.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import InputError

RTOLS = [10.0 ** (-k / 2) for k in range(4, 21)]   # 1e-2 .. 1e-10, half decades
METHODS = ("dopri5", "rosenbrock")
PILOT_GRAINS, PILOT_HOPS, PILOT_RTOL = 8, 20, 1e-8
N_LAUNCHES = 12
REFERENCE_RTOL = 1e-13
STORE_KIND = "integrator-pilot"
CHOOSING = ("method", "rtol", "accuracy")   # integrator options that pick among the points, not measure them


def pilot(model, seed: int) -> tuple[np.ndarray, float]:
    """(launch states, relative SE of the mean hop length per grain mean x sqrt(grains)) of a
    pilot ensemble of the scene: the states (rows [x, y, u, v, effect states...]) are the
    rebound launches of its hops; the second number is std(grain means) / mean (-)."""
    from ..compiled_sequences import G_MEAN, H_LAUNCH_U, H_LAUNCH_V, H_LAUNCH_Y, simulate
    run = simulate(with_integrator(model, "dopri5", PILOT_RTOL), PILOT_HOPS, seed, PILOT_GRAINS, threads=1,
                   keep_records=True)
    rec = run.records[:, 1:].reshape(-1, run.records.shape[-1])
    rec = rec[np.isfinite(rec[:, H_LAUNCH_Y])]
    picks = rec[np.linspace(0, len(rec) - 1, N_LAUNCHES).astype(int)]
    extra = model.initial_state()[4:]
    states = np.array([np.concatenate([[0.0, r[H_LAUNCH_Y], r[H_LAUNCH_U], r[H_LAUNCH_V]], extra]) for r in picks])
    means = run.grains[:, G_MEAN]   # length/D: the first quantity of the grains' running means
    return states, float(np.std(means, ddof=1) / np.mean(means))


def with_integrator(model, method: str, rtol: float):
    """The model of the same scene and profile with ``integrator.method`` and ``rtol`` set."""
    return type(model)(model.scene.replace({"integrator": {"method": method, "rtol": rtol}}), profile=model.profile)


def measure(model, states) -> list[dict]:
    """Accuracy-cost points ``{method, rtol, error, rhs_per_hop}`` of each method x rtol
    (``error`` None where the hop failed) from the launch ``states``."""
    ref = np.array([model.hop(s, method="dopri5", rtol=REFERENCE_RTOL).length_m for s in states])
    points = []
    for method in METHODS:
        for rtol in RTOLS:
            try:
                hops = [model.hop(s, method=method, rtol=rtol) for s in states]
            except Exception as exc:   # an integration failure is a point with no error, not a crash
                points.append({"method": method, "rtol": rtol, "error": None, "rhs_per_hop": None,
                               "failure": str(exc)[:120]})
                continue
            lengths = np.array([h.length_m for h in hops])
            points.append({"method": method, "rtol": rtol,
                           "error": float(np.sqrt(np.mean(((lengths - ref) / ref) ** 2))),
                           "rhs_per_hop": float(np.mean([h.n_rhs for h in hops]))})
    return points


def measurements(model, seed: int) -> tuple[float, list[dict]]:
    """(relative SE of the mean hop length per grain mean x sqrt(grains), accuracy-cost points) of
    the scene: the pilot (:func:`pilot`) and the points measured from its launches (:func:`measure`)."""
    states, se_grain = pilot(model, seed)
    return se_grain, measure(model, states)


def store_step(model, seed: int):
    """The run-store step of the scene's :func:`measurements`: keyed on the model's tables (the
    integrator's without the options in ``CHOOSING``; not ``run``, whose sizes only scale the
    target), its profile and ``seed``."""
    import numba

    from .. import compile_cache, run_store
    from ..scene import MODEL_TABLES

    tables = model.scene.to_dict()
    scene = {name: tables[name] for name in MODEL_TABLES if name not in ("integrator", "run")}
    scene["integrator"] = {k: v for k, v in tables["integrator"].items() if k not in CHOOSING}
    inputs = {"scene": scene, "seed": seed,
              "profile": {"kind": type(model.profile).__name__, "params": model.profile.params}}
    return run_store.step(STORE_KIND, inputs, code=compile_cache.code_hash(),
                          solvers={"numba": numba.__version__, "numpy": np.__version__})


def stored_measurements(model, seed: int) -> tuple[float, list[dict]]:
    """:func:`measurements`, measured once per :func:`store_step` key and then read from the run store."""
    from .. import run_store

    def build(work: Path) -> None:
        se_grain, points = measurements(model, seed)
        data = {"relative_se_per_grain": se_grain, "points": points}
        (work / "pilot.json").write_text(json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n")

    path, _ = run_store.fetch(store_step(model, seed), build)
    data = json.loads((path / "pilot.json").read_text())
    return data["relative_se_per_grain"], data["points"]


def choose(points: list[dict], target: float, method: str | None = None) -> dict | None:
    """The cheapest point (fewest RHS per hop) with error <= ``target`` (of ``method`` only if
    given), or None."""
    ok = [p for p in points if p["error"] is not None and p["error"] <= target and method in (None, p["method"])]
    return min(ok, key=lambda p: (p["rhs_per_hop"], -p["rtol"])) if ok else None


def select(model, grains: int, hops: int, seed: int, store: bool = False) -> dict:
    """The integrator choice of a run of ``grains`` x ``hops`` (see the module docstring):
    ``{method, rtol, chosen_by, why, target_error, relative_se, points}``; ``store``: the
    measurements come from the run store (:func:`stored_measurements`)."""
    integ = model.scene.integrator
    given = model.scene.case.integrator.model_fields_set
    if "rtol" in given:
        return {"method": integ["method"], "rtol": integ["rtol"], "chosen_by": "integrator.rtol",
                "why": f"integrator.rtol = {integ['rtol']:g} given: it wins over integrator.accuracy",
                "target_error": None, "relative_se": None, "points": []}
    if integ["method"] not in METHODS:
        return {"method": integ["method"], "rtol": integ["rtol"], "chosen_by": "integrator.method",
                "why": f"integrator.method = {integ['method']} has no accuracy-cost ladder (only {', '.join(METHODS)}): "
                       f"its rtol {integ['rtol']:g}", "target_error": None, "relative_se": None, "points": []}
    se_grain, points = (stored_measurements if store else measurements)(model, seed)
    relative_se = se_grain / math.sqrt(grains) * math.sqrt(PILOT_HOPS / max(hops, 1))
    target = integ["accuracy"] * relative_se
    only = integ["method"] if "method" in given else None
    best = choose(points, target, only)
    if best is None:
        reached = [p for p in points if p["error"] is not None and only in (None, p["method"])]
        top = min(reached, key=lambda p: p["error"])
        raise InputError("integrator.accuracy",
                         f"{integ['accuracy']:g} x the ensemble's relative SE {relative_se:.3g} = {target:.3g} is not "
                         f"reachable: the smallest hop-length error measured is {top['error']:.3g} ({top['method']}, "
                         f"rtol {top['rtol']:g}), i.e. integrator.accuracy >= {top['error'] / relative_se:.3g}")
    why = (f"cheapest of {', '.join([only] if only else METHODS)} x rtol 1e-2..1e-10 with a hop-length error "
           f"{best['error']:.2g} <= {integ['accuracy']:g} x SE ({relative_se:.3g} relative, for {grains} grains x "
           f"{hops} hops) = {target:.2g}: {best['rhs_per_hop']:.0f} RHS per hop")
    return {"method": best["method"], "rtol": best["rtol"], "chosen_by": "integrator.accuracy", "why": why,
            "target_error": target, "relative_se": relative_se, "error": best["error"], "points": points}
