"""The ``model`` step: the model ensemble of the case (``run.hops``, ``run.grains``, ``run.seed``),
a run-store entry of kind ``model-ensemble``.

The entry is keyed on the scene's model tables (grain, fluid, flow, initial, effects, bed,
integrator), the ensemble's size and seed, the profile's parameters (a table or an OpenFOAM
profile enters by its numbers), a hash of the model package and of the modules here that compute
the entry, and the numba and numpy versions. It holds the pooled statistics, the per-hop samples,
grain 0's kept trajectories and the forces along its first hop, so that a rerun neither
integrates nor compiles anything. The run's outputs are always read back from the entry, so a
fresh and a reused run give the same numbers. Its summary tables are ``hops`` (the pooled
statistics) and ``hop`` (the first hop from the initial condition); its outputs the trajectory
(plot and VTK), the forces along the first hop and the hop histograms.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from lagrangian_model import run_store
from lagrangian_model.hop_quantities import NAMES as SAMPLES
from lagrangian_model.io import plot_trajectory, write_trajectory_vtk
from lagrangian_model.quantities import BED_EXCHANGE, FIRST_HOP, HOP_STATISTICS
from lagrangian_model.validity import require_saltation

from .ensemble import EnsembleRun, simulate_ensemble
from .forces import hop_forces
from .step import Step, dotted, moments

KIND = "model-ensemble"
MODEL_TABLES = ("grain", "fluid", "flow", "initial", "effects", "bed", "integrator")
HERE = Path(__file__).resolve().parent
MODEL_PACKAGE = HERE.parent.parent / "lagrangian_model"


def check(scene) -> None:
    """The scene is one of saltation (InputError naming flow.ustar if the grain rests or is suspended)."""
    require_saltation(scene)


def _code() -> str:
    digest = hashlib.sha256(run_store.code_hash(MODEL_PACKAGE).encode())
    for name in ("ensemble.py", "forces.py", "model_step.py"):
        digest.update((HERE / name).read_bytes())
    return digest.hexdigest()[:16]


def store_step(scene, profile) -> run_store.Step:
    """The run-store step of the scene's ensemble in ``profile`` (None: the analytic log law)."""
    import numba

    tables = scene.to_dict()
    inputs = {"scene": {name: tables[name] for name in MODEL_TABLES},
              "ensemble": {k: scene.run[k] for k in ("hops", "grains", "seed")},
              "profile": None if profile is None else {"kind": type(profile).__name__, "params": profile.params}}
    return run_store.step(KIND, inputs, code=_code(), solvers={"numba": numba.__version__, "numpy": np.__version__})


def _build(scene, profile, update, work: Path) -> None:
    from lagrangian_model.model import SaltationModel

    from lagrangian_model.integrators.accuracy import select, with_integrator

    model = SaltationModel(scene, profile=profile)
    # integrator.accuracy, its measurements kept in the run store
    choice = select(model, scene.run["grains"], scene.run["hops"], scene.run["seed"], store=True)
    model = with_integrator(model, choice["method"], choice["rtol"])
    run = simulate_ensemble(model, scene.run["hops"], scene.run["seed"], scene.run["grains"],
                            scene.run["threads"] or None, progress=update)
    first = dict(run.trajectory)[0]
    forces = hop_forces(model, first)
    arrays = {f"sample_{k}": v for k, v in run.samples.items()}
    arrays.update(trajectory_index=np.array([k for k, _ in run.trajectory]),
                  trajectory_rows=np.concatenate([rows for _, rows in run.trajectory]),
                  trajectory_offsets=np.cumsum([0] + [len(rows) for _, rows in run.trajectory]),
                  forces_t=forces["t"], forces_x=forces["x"], forces_y=forces["y"],
                  **{f"force_{name}": f for name, f in forces["forces"].items()})
    np.savez(work / "ensemble.npz", **arrays)
    meta = {"statistics": {**run.statistics, "integrator": {k: v for k, v in choice.items() if k != "points"}},
            "seconds": run.seconds, "forces": list(forces["forces"])}
    (work / "ensemble.json").write_text(json.dumps(meta, indent=2, sort_keys=True, allow_nan=False) + "\n")


def load(path: Path) -> tuple[EnsembleRun, dict]:
    """The ensemble and the first hop's forces kept in the entry at ``path``."""
    meta = json.loads((path / "ensemble.json").read_text())
    with np.load(path / "ensemble.npz") as a:
        offsets, rows = a["trajectory_offsets"], a["trajectory_rows"]
        trajectory = [(int(k), rows[offsets[i]:offsets[i + 1]]) for i, k in enumerate(a["trajectory_index"])]
        samples = {k: a[f"sample_{k}"] for k in SAMPLES}
        forces = {"t": a["forces_t"], "x": a["forces_x"], "y": a["forces_y"],
                  "forces": {name: a[f"force_{name}"] for name in meta["forces"]}}
    return EnsembleRun(meta["statistics"], samples, trajectory, meta["seconds"]), forces


def run(state, update) -> tuple[bool, str, str]:
    """Run (or reuse) the ensemble; fills ``state.ensemble`` and ``state.forces``."""
    scene = state.scene
    step = store_step(scene, state.profile)
    path, reused = run_store.fetch(step, lambda work: _build(scene, state.profile, update, work))
    state.ensemble, state.forces = load(path)
    stats = state.ensemble.statistics
    when = "when stored" if reused else "now"
    return reused, str(path), (f"{stats['hops']} rebound-launched hops of {stats['hops_simulated']} "
                               f"({stats['grains']} grain(s), seed {scene.run['seed']}), "
                               f"{stats['deposits']} deposits; simulated in {state.ensemble.seconds:.2f} s {when}; "
                               f"{stats['integrator']['method']} rtol {stats['integrator']['rtol']:.3g} "
                               f"({stats['integrator']['why']})")


def summary(state) -> dict:
    """``hops`` (the ensemble's pooled statistics) and ``hop`` (its first hop; None if it failed)."""
    stats = state.ensemble.statistics
    return {"hops": stats, "hop": {k: stats["first_hop"][k] for k in FIRST_HOP} if stats["first_hop"] else None}


def write(state, out: Path, title: str) -> list:
    """The trajectory (PNG and VTK), the forces along the first hop and the hop histograms."""
    from .figures import forces, hop_histograms

    plot_trajectory(out / "trajectories.png", state.ensemble.trajectory, state.scene.grain["diameter"], title)
    forces(out / "forces.png", state.forces, title)
    hop_histograms(out / "hop_histograms.png", state.ensemble.samples, state.summary["published_fits"],
                   f"{title} (model)")
    write_trajectory_vtk(out / "trajectories.vtk", state.ensemble.trajectory)
    return [("trajectories.png", "grain 0's first hops, and the first ones to scale over the bed grains"),
            ("forces.png", "each named effect's force along the first hop from the initial condition; "
                           "added mass is shown as the inertial reaction -C_m rho V du/dt"),
            ("hop_histograms.png", "hop length, height and velocity of the model's rebound-launched hops, with "
                                   "van Rijn's (1984) and Sklar & Dietrich's (2004) fits"),
            ("trajectories.vtk", None)]


STEP = Step(name="model", run=run, check=check, needs=("flow",), kind=KIND, state=("ensemble", "forces"),
            summary=summary, quantities=(*moments("hops", HOP_STATISTICS), *dotted("hops", BED_EXCHANGE),
                                         *dotted("hop", FIRST_HOP)),
            report_tables=(("hops", "model ensemble"),), write=write)
