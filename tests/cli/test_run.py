"""``saltation run CASE``: the command contract, the run store, reproducibility, overrides,
the quantities a ``[reference]`` may name, and the faults (missing programs, failed
steps, broken cases, a kill mid-way)."""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lagrangian_model import run_store
from scripts.output import RESULT_MARKER, is_result
from scripts.scene_options import load_scene
from scripts.workflow import graph, summary
from scripts.workflow.steps import step_names
from scripts.progress import StepProgress
from support import CASES, REPO, run_cli, run_json

RUN4 = ["run", str(CASES / "lee_hsu_run4"), "--hops", "4", "--grains", "1"]   # the case's 32 x 200 cut to one grain
QUANTITIES = step_names().quantities
MODEL_OUTPUTS = {"summary.json", "provenance.json", "report.html", "trajectories.png", "forces.png",
                 "hop_histograms.png", "trajectories.vtk"}


def complete_entries(root: Path) -> list[Path]:
    """Every complete run-store entry under ``root`` (directories holding the store's marker)."""
    return [p.parent for p in Path(root).rglob(run_store.MARKER)]


def test_run_gives_the_contract_keys_and_writes_every_output(capsys, tmp_path):
    import meshio

    out = tmp_path / "run4"
    r = run_json(capsys, *RUN4, "--out", out)
    assert {"case", "steps", "statistics", "comparisons", "verdict", "out"} <= set(r)
    assert r["case"] == "lee_hsu_run4" and r["out"] == str(out)
    assert [s["name"] for s in r["steps"]] == ["flow", "model", "compare"]
    assert all({"name", "cached", "seconds"} <= set(s) for s in r["steps"])
    assert r["statistics"]["hops_simulated"] == 5 and r["statistics"] == r["hops"]   # the launch and 4 more
    names = {c["quantity"] for c in r["comparisons"]}
    assert names == set(load_scene(CASES / "lee_hsu_run4").reference)
    assert all({"quantity", "model", "reference", "ratio", "tolerance", "pass"} <= set(c) for c in r["comparisons"])
    assert r["verdict"] == ("pass" if all(c["pass"] for c in r["comparisons"]) else "fail")
    assert is_result(out) and {p.name for p in out.iterdir()} == MODEL_OUTPUTS | {RESULT_MARKER}
    written = json.loads((out / "summary.json").read_text())
    assert written["comparisons"] == r["comparisons"] and written["verdict"] == r["verdict"]
    track = meshio.read(out / "trajectories.vtk")
    assert track.cells[0].type == "line" and set(track.point_data) == {"time_s", "velocity_m_s", "hop"}
    assert track.point_data["hop"].min() == 0 and track.point_data["hop"].max() == 4
    provenance = json.loads((out / "provenance.json").read_text())
    assert provenance["case_sha256"] and provenance["seed"] == 1 and provenance["scene"]["run"]["hops"] == 4
    assert [s["name"] for s in provenance["steps"]] == ["flow", "model", "compare"]


def test_readable_output_ends_with_the_verdict(capsys, tmp_path):
    code, out, err = run_cli(capsys, *RUN4, "--out", tmp_path / "r")
    assert code == 0, err
    last = out.strip().splitlines()
    assert last[-2].startswith("verdict: PASS") or last[-2].startswith("verdict: FAIL")
    assert last[-1] == f"report: {tmp_path / 'r'}/report.html"


def test_an_unchanged_rerun_reuses_the_store_and_gives_the_same_bytes(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / "store"))
    first = run_json(capsys, *RUN4, "--out", tmp_path / "a")
    again = run_json(capsys, *RUN4, "--out", tmp_path / "b")
    assert [s["cached"] for s in first["steps"]] == [False, False, False]
    model = next(s for s in again["steps"] if s["name"] == "model")
    assert model["cached"] and model["entry"]
    # every step with a store entry was reused; the others (analytic log law, compare) store nothing
    assert all(s["cached"] for s in again["steps"] if s["entry"])
    assert (tmp_path / "a" / "summary.json").read_bytes() == (tmp_path / "b" / "summary.json").read_bytes()
    monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / "fresh-store"))   # computed afresh: the same bytes
    run_json(capsys, *RUN4, "--out", tmp_path / "c")
    assert (tmp_path / "a" / "summary.json").read_bytes() == (tmp_path / "c" / "summary.json").read_bytes()


def test_scene_and_run_options_reach_the_steps(capsys, tmp_path):
    base = run_json(capsys, *RUN4, "--out", tmp_path / "base")
    changed = run_json(capsys, *RUN4, "--ustar", "0.06", "--seed", "7", "--out", tmp_path / "changed")
    assert changed["seed"] == 7 and changed["hops"]["hops"] == 4
    assert changed["transport"]["ustar_ratio"] == pytest.approx(base["transport"]["ustar_ratio"] * 0.06 / 0.075)
    assert not next(s for s in changed["steps"] if s["name"] == "model")["cached"]
    assert changed["hops"]["length_D"] != base["hops"]["length_D"]


@pytest.mark.parametrize("case, argv, expected", [
    ("dem_saltation", ["--ustar", "0.07", "--restitution", "0.5"], {"ustar": 0.07, "restitution": 0.5}),
    ("dem_impact", ["--restitution", "0.5", "--friction", "0.3", "--seed", "4"], {"e": 0.5, "f": 0.3, "seed": 4}),
])
def test_scene_options_reach_the_dem_steps(case, argv, expected):
    """The options are applied once to the case; the DEM steps read their inputs from that scene."""
    from dem_validation.config import saltation_view
    from scripts.cli import build_parser
    from scripts.commands.run import scene_of
    from scripts.workflow.dem_impact_step import _spec

    scene = scene_of(build_parser(only="run").parse_args(["run", str(CASES / case), *argv]))
    if case == "dem_saltation":
        view = saltation_view(scene)
        assert (view.ustar, view.restitution) == (expected["ustar"], expected["restitution"])
    else:
        spec = _spec(scene)
        assert (spec.e, spec.f, scene.run["seed"]) == (expected["e"], expected["f"], expected["seed"])


@pytest.mark.parametrize("group", ["hops.", "hop.", "transport.", "near_bed."])
def test_every_model_quantity_is_at_its_path(capsys, tmp_path, group):
    """The names a [reference] entry may use (the steps' declarations) resolve to numbers."""
    r = run_json(capsys, *RUN4, "--out", tmp_path / "q")
    names = [q for q in QUANTITIES if q.startswith(group)]
    assert names and all(isinstance(summary.lookup(r, q), float) for q in names), \
        [q for q in names if summary.lookup(r, q) is None]


def test_forces_along_the_first_hop_add_up_to_mass_times_acceleration():
    """Each effect's force (from its own kernel) summed with the added-mass reaction is rho_s V a,
    a taken from the model's right-hand side at every recorded point."""
    from lagrangian_model.model import SaltationModel
    from scripts.workflow.forces import hop_forces

    model = SaltationModel(load_scene(CASES / "lee_hsu_run4"))
    hop = model.hop(record=True)
    forces = hop_forces(model, hop.trajectory)
    assert list(forces["forces"]) == ["drag", "lift", "added_mass", "gravity"]
    total = sum(forces["forces"].values())
    mass = model.scene.grain["density"] * math.pi * model.diameter**3 / 6.0
    accel = np.array([model.acceleration(row[1:5])[2:4] for row in hop.trajectory])
    np.testing.assert_allclose(total, mass * accel, rtol=1e-12, atol=1e-15)
    weight = (model.scene.grain["density"] - 1000.0) * 9.81 * math.pi * model.diameter**3 / 6.0
    np.testing.assert_allclose(forces["forces"]["gravity"][:, 1], -weight, rtol=1e-12)


@pytest.mark.openfoam
def test_an_openfoam_case_runs_its_flow_step_and_writes_the_profile(capsys, tmp_path, openfoam_binaries):
    import meshio

    out = tmp_path / "of"
    r = run_json(capsys, "run", CASES / "lee_hsu_run4_openfoam", "--hops", "3", "--out", out)
    assert [s["name"] for s in r["steps"]] == ["flow", "model", "compare"]
    assert r["steps"][0]["entry"] and r["profile"]["ustar"] == pytest.approx(0.075, rel=2e-3)
    assert {"profile.png", "openfoam_flow.vtu"} <= {p.name for p in out.iterdir()}
    assert "U" in meshio.read(out / "openfoam_flow.vtu").cell_data
    assert all(isinstance(summary.lookup(r, q), float) for q in QUANTITIES if q.startswith("profile."))
    text = (out / "summary.json").read_text()
    assert "run_dir" not in text and "wall_time" not in text and str(tmp_path) not in text


def _small_dem_saltation():
    """The dem_saltation case with three grains for 0.25 s (a run of a few seconds, some hops)."""
    scene = load_scene(CASES / "dem_saltation")
    return scene.replace({"dem": {"saltation": {"grains": 3, "duration": 0.25}}})


@pytest.mark.liggghts
@pytest.mark.parametrize("case", ["dem_impact", "dem_saltation"])
def test_dem_steps_give_their_quantities_and_particles(tmp_path, liggghts_binary, case):
    import meshio

    from scripts.workflow import outputs

    scene = load_scene(CASES / case) if case == "dem_impact" else _small_dem_saltation()
    if case == "dem_impact":
        scene = scene.replace({"dem": {"impact": {"impacts": 20}}})
    steps = graph.plan(scene)
    graph.check(scene, steps)
    state = graph.execute(scene, steps, StepProgress(enabled=False))
    result = state.summary
    assert all(isinstance(summary.lookup(result, q), float) for q in QUANTITIES if q.startswith(case + "."))
    outputs.write(tmp_path, state, result, outputs.provenance_record(state, 0.0))
    particles = meshio.read(tmp_path / f"{case}_particles.vtk")
    moving = particles.point_data["type"] == 2
    assert moving.sum() == (20 if case == "dem_impact" else 3)
    assert (particles.point_data["type"] == 1).sum() > 0
    np.testing.assert_allclose(particles.point_data["diameter_m"], scene.grain["diameter"])


def _path_without(tmp_path: Path, program: str) -> str:
    """A PATH with every program of the system's bin directories except ``program``."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for directory in ("/usr/local/bin", "/usr/bin", "/bin"):
        for entry in os.scandir(directory) if os.path.isdir(directory) else []:
            if entry.name != program and not (bin_dir / entry.name).exists():
                (bin_dir / entry.name).symlink_to(entry.path)
    return str(bin_dir)


@pytest.mark.parametrize("case, program, package", [("lee_hsu_run4_openfoam", "blockMesh", "openfoam"),
                                                     ("dem_impact", "liggghts", "liggghts")])
def test_a_missing_solver_names_its_debian_package(capsys, tmp_path, monkeypatch, case, program, package):
    monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / "store"))   # nothing reusable: the solver must run
    monkeypatch.setenv("PATH", _path_without(tmp_path, program))
    code, out, err = run_cli(capsys, "run", CASES / case, "--out", tmp_path / "out")
    assert code == 3 and out == "" and err.count("\n") == 1, err
    assert program in err and f"Debian package {package}" in err.replace("'", "")
    assert not (tmp_path / "out").exists() and complete_entries(tmp_path / "store") == []


def _broken_copy(tmp_path: Path, case: str, template: str, old: str, new: str) -> Path:
    copy = tmp_path / case
    shutil.copytree(CASES / case, copy)
    if case == "lee_hsu_run4_openfoam":
        shutil.copytree(CASES / "channel_boundaryfoam", tmp_path / "channel_boundaryfoam")
    path = tmp_path / template
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return copy


@pytest.mark.parametrize("case, template, old, new, program", [
    pytest.param("lee_hsu_run4_openfoam", "channel_boundaryfoam/system/blockMeshDict", "vertices", "vertexes",
                 "blockMesh", marks=pytest.mark.openfoam),
    pytest.param("dem_impact", "dem_impact/impact.in.template", "run             ${steps}",
                 "no_such_command 1\nrun             ${steps}", "liggghts", marks=pytest.mark.liggghts),
])
def test_a_failed_step_stops_the_run_naming_its_log_and_is_never_stored(capsys, tmp_path, monkeypatch, request, case,
                                                                        template, old, new, program):
    request.getfixturevalue("openfoam_binaries" if program == "blockMesh" else "liggghts_binary")
    monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / "store"))
    broken = _broken_copy(tmp_path, case, template, old, new)
    for attempt in range(2):    # the failure is not kept as a result: a second run fails the same way
        code, out, err = run_cli(capsys, "run", broken, "--out", tmp_path / "out")
        assert code == 3 and out == "" and err.count("\n") == 1, err
        log = Path(err.strip().rsplit(" ", 1)[1])
        assert log.is_file() and ".failed" in str(log), err
        assert not (tmp_path / "out").exists() and complete_entries(tmp_path / "store") == []


@pytest.mark.parametrize("edit, field", [
    (lambda t: t.replace("[grain]", "[grain]\ncolour = 1"), "grain.colour"),
    (lambda t: t.replace("ustar = 0.075", "ustar = 0.03"), "flow.ustar"),        # below the threshold
    (lambda t: t.replace('steps = ["flow", "model", "compare"]', 'steps = ["model"]'), "run.steps"),
    (lambda t: t.replace("[flow]", "[flow"), "case"),
    (lambda t: t.replace('"hops.height_D.mean"', '"hops.heigth_D.mean"'), "reference.hops.heigth_D.mean"),
])
def test_a_broken_case_is_one_line_exit_2_and_nothing_written(capsys, tmp_path, monkeypatch, edit, field):
    case = tmp_path / "cases" / "broken"
    case.mkdir(parents=True)
    (case / "case.toml").write_text(edit((CASES / "lee_hsu_run4" / "case.toml").read_text()))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    code, out, err = run_cli(capsys, "run", case)
    assert code == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert f"{field}:" in err
    assert list(work.iterdir()) == []


def test_two_different_cases_are_refused(capsys, tmp_path):
    code, out, err = run_cli(capsys, "run", CASES / "lee_hsu_run4", "--case", CASES / "gravel_15mm")
    assert code == 2 and "--case:" in err


def _hidden_work_dirs(parent: Path, name: str) -> list[Path]:
    return [p for p in parent.iterdir() if p.name.startswith(f".{name}.saltation-tmp-")]


@pytest.mark.parametrize("moment", ["during the model step", "while the outputs are written"])
def test_a_run_killed_mid_way_leaves_no_result_that_looks_complete(tmp_path, moment):
    """SIGKILL at a chosen moment: the target is absent (no half result), the store holds no
    entry of the step that was running (the model's, when killed in it), and the next run
    cleans up and finishes."""
    env = dict(os.environ, SALTATION_RUNS=str(tmp_path / "store"))
    target = tmp_path / "results" / "run4"

    def command(hops: str) -> list[str]:
        return [sys.executable, "-m", "scripts.cli", "run", str(CASES / "lee_hsu_run4"), "--hops", hops,
                "--out", str(target), "--json"]

    in_model = moment == "during the model step"
    proc = subprocess.Popen(command("100000" if in_model else "30"), cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if in_model:
                started = any((tmp_path / "store").glob("model-ensemble/.*.tmp-*"))
            else:
                started = target.parent.is_dir() and _hidden_work_dirs(target.parent, target.name)
            if started:
                time.sleep(1.0 if in_model else 0.0)   # well inside the integration
                break
            time.sleep(0.002)
        assert proc.poll() is None, "the run ended before the moment to kill it"
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not target.exists()
    kinds = {p.parent.name for p in complete_entries(tmp_path / "store")}
    # integrator.accuracy's measurements, taken at the start of the model step, may be complete
    assert kinds <= {"integrator-pilot"} if in_model else kinds == {"integrator-pilot", "model-ensemble"}
    done = subprocess.run(command("3"), cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert is_result(target) and not _hidden_work_dirs(target.parent, target.name)
