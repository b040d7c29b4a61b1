"""`saltation sweep` on Dask: the 3 x 3 case sweep on a local cluster and on an existing
scheduler, identical results for 1 and 2 workers, resume after an interrupted sweep and after a
killed worker, bad sweep files."""
from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scripts.cli import main
from scripts.sweep import blocks as sweep_blocks
from scripts.sweep.cluster import dask_client, run_blocks
from scripts.sweep.spec import load_study
from scripts.sweep.table import row

REPO = Path(__file__).resolve().parents[2]
RUN4 = REPO / "cases" / "lee_hsu_run4"
CI_SWEEP = REPO / "cases" / "sweep_run4_stage.toml"
# 2 points x 4 grains x 1001 hops, one grain per block: 8 blocks of ~0.2-0.5 s each
# blocks long enough (about 0.5 s each) that an interrupt sent when the first is stored finds
# others still running; at 1000 hops a block took 0.07 s and a whole sweep could end first
LONGER = f"""case = "{RUN4}"
block_hops = 8001
[set]
"run.hops" = 8000
"run.grains" = 4
[grid]
"transport.ustar_ratio" = [1.5, 2.0]
"""


def _interruptible():
    """In the child before it starts: SIGINT at its default, so that Python turns it into
    KeyboardInterrupt there (an ignored SIGINT would be inherited, and a Python started with
    SIGINT ignored keeps ignoring it: Ctrl-C would do nothing)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def saltation(*argv, store: Path, **kwargs):
    """The command line in a new process with its own run store, interruptible by SIGINT."""
    env = dict(os.environ, SALTATION_RUNS=str(store))
    return subprocess.Popen([sys.executable, "-m", "scripts.cli", *map(str, argv)], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_interruptible, **kwargs)


def finished(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err
    return json.loads(out), err


@pytest.fixture(scope="module")
def ci_sweeps(tmp_path_factory):
    """The 3 x 3 case sweep on a local cluster of 2 workers, on an existing scheduler with 1
    worker (separate stores), and again on the first store."""
    from dask.distributed import LocalCluster

    base = tmp_path_factory.mktemp("ci-sweep")
    two = finished(saltation("sweep", CI_SWEEP, "--workers", 2, "--json", "--out", base / "two", store=base / "s2"))
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as cluster:
        one = finished(saltation("sweep", CI_SWEEP, "--scheduler", cluster.scheduler_address, "--json",
                                 "--out", base / "one", store=base / "s1"))
    again = finished(saltation("sweep", CI_SWEEP, "--json", "--out", base / "again", store=base / "s2"))
    return base, two, one, again


def test_the_case_sweep_runs_on_a_local_cluster(ci_sweeps):
    base, (two, err), _, _ = ci_sweeps
    assert two["points"] == 9 and two["workers"] == 2
    assert two["blocks"] == {"total": 18, "computed": 18, "reused": 0}
    assert "Dask" in err   # the dashboard's address, or why there is none, on stderr
    with open(two["table"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 9
    assert {(r["grain.diameter"], r["transport.ustar_ratio"]) for r in rows} == {
        (d, s) for d in ("0.00136", "0.00247", "0.005") for s in ("1.3", "1.8", "2.5")}
    for r in rows:
        assert int(r["grains"]) == 8 and int(r["hops"]) > 0 and float(r["length_D_mean"]) > 0
    # hop length grows with the stage at each diameter, as every published fit says
    for d in ("0.00136", "0.00247", "0.005"):
        lengths = [float(r["length_D_mean"]) for r in rows if r["grain.diameter"] == d]
        assert lengths == sorted(lengths)
    out = Path(two["out"])
    assert {p.name for p in out.iterdir()} >= {"study.json", "table.csv", "table.json", "stage.png", "provenance.json"}
    study = json.loads((out / "study.json").read_text())
    assert len(study["points"]) == 9 and study["definition"]["grid"]["transport.ustar_ratio"] == [1.3, 1.8, 2.5]
    assert all(len(p["blocks"]) == 2 for p in study["points"])


def test_one_and_two_workers_give_the_same_bytes(ci_sweeps):
    base, (two, _), (one, _), _ = ci_sweeps
    assert one["workers"] == 1 and one["blocks"]["computed"] == 18   # on the existing scheduler
    for name in ("table.csv", "table.json"):
        assert (Path(one["out"]) / name).read_bytes() == (Path(two["out"]) / name).read_bytes()


def test_points_in_the_run_store_are_not_recomputed(ci_sweeps):
    base, (two, _), _, (again, _) = ci_sweeps
    assert again["blocks"] == {"total": 18, "computed": 0, "reused": 18} and again["workers"] == 0
    assert (Path(again["out"]) / "table.csv").read_bytes() == (Path(two["out"]) / "table.csv").read_bytes()


def reference_rows(study):
    """The table rows computed block by block in this process (results as the store keeps them)."""
    rows = []
    for p in study.points:
        parts = [json.loads(json.dumps(sweep_blocks.compute_block(b)[0]))
                 for b in sweep_blocks.plan_blocks(p.index, p.scene, study.block_hops)]
        rows.append(json.loads(json.dumps(row(p, sweep_blocks.pool(parts, p.scene.flow["ustar"])))))
    return rows


@pytest.fixture(scope="module")
def longer(tmp_path_factory):
    path = tmp_path_factory.mktemp("longer") / "longer.toml"
    path.write_text(LONGER)
    study = load_study(path)
    return path, study, reference_rows(study)


def stored_blocks(store: Path) -> int:
    folder = store / sweep_blocks.BLOCK_KIND
    return len([n for n in os.listdir(folder) if not n.startswith(".")]) if folder.is_dir() else 0


@pytest.mark.slow
def test_an_interrupted_sweep_resumes_from_what_is_done(longer, tmp_path):
    path, study, expected = longer
    store = tmp_path / "store"
    proc = saltation("sweep", path, "--workers", 2, "--json", "--out", tmp_path / "out", store=store)
    deadline = time.monotonic() + 240
    while stored_blocks(store) == 0 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    stored_when_sent = stored_blocks(store)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (f"{stored_when_sent} of 8 blocks stored when SIGINT was sent", err)
    assert not (tmp_path / "out").exists()
    done = stored_blocks(store)
    assert 1 <= done < 8, "interrupted with some blocks done and some not"
    resumed, _ = finished(saltation("sweep", path, "--workers", 2, "--json", "--out", tmp_path / "out", store=store))
    assert resumed["blocks"] == {"total": 8, "computed": 8 - done, "reused": done}
    assert json.loads((tmp_path / "out" / "table.json").read_text())["rows"] == expected


@pytest.mark.slow
def test_a_killed_worker_costs_only_its_block(longer, tmp_path, monkeypatch):
    from dask.distributed import get_task_stream

    _, study, expected = longer
    monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / "store"))
    blocks = [b for p in study.points for b in sweep_blocks.plan_blocks(p.index, p.scene, study.block_hops)]
    killed, stored_at_kill = [], []
    with dask_client(2) as (client, _):
        workers = client.run(os.getpid)          # address -> pid
        before = set(workers.values())

        def kill_one(block):
            if not killed:   # after the first block: the other worker is busy with its own
                pid = sorted(before)[0]
                stored_at_kill.append(block.name)
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

        with get_task_stream(client) as stream:
            results = run_blocks(client, blocks, lambda b: f"point {b.point}", on_done=kill_one)
        client.wait_for_workers(2, timeout=60)   # compiled blocks may all be done before the nanny is back
        after = set(client.run(os.getpid).values())
    assert killed and killed[0] not in after and len(after) == 2, "the nanny replaced the killed worker"
    # A block runs again only if the killed worker had finished it but its result had not reached
    # the client yet (Dask keeps results in the worker's memory until gathered): never one the
    # sweep had already stored.
    dead = next(a for a, p in workers.items() if p == killed[0])
    finishes = {}
    for task in stream.data:
        finishes.setdefault(task["key"].split("-", 2)[-1], []).append(task["worker"])
    assert sorted(finishes) == sorted(b.name for b in blocks)
    for name, where in finishes.items():
        if len(where) > 1:
            assert len(where) == 2 and where[0] == dead, (name, where)
            assert name not in stored_at_kill, f"{name} was stored and ran again"
    rows = [json.loads(json.dumps(row(p, sweep_blocks.pool([results[b.name][0] for b in blocks if b.point == p.index], p.scene.flow["ustar"]))))
            for p in study.points]
    assert rows == expected


@pytest.mark.parametrize("body, message", [
    ('gird = {}', "gird: unknown key (did you mean 'grid'?)"),
    ('[grid]\n"grain.diamter" = [1e-3]', "grid.grain.diamter: is not a key of the case schema"),
    ('[grid]\n"grain.diameter" = []', "grid.grain.diameter: is empty"),
    ('[grid]\n"grain.diameter" = 1e-3', "grid.grain.diameter: must list the axis values"),
    ('[set]\n"bed.friction" = 0.3\n[grid]\n"bed.friction" = [0.4]', "grid.bed.friction: is also given in set"),
    ('[grid]\n"flow.ustar" = [0.05]\n"transport.ustar_ratio" = [1.5]', "conflicts with grid.transport.ustar_ratio"),
    ('[set]\nbed = {friction = 0.3}\n[grid]\n"bed.friction" = [0.4]', "grid.bed.friction: is also given in set"),
    ('[grid]\n"bed.friction" = [0.4, 0.4]', "lists 0.4 twice"),
    ('[zip]\n"bed.restitution" = [0.5, 0.6]\n"bed.friction" = [0.3]', "zipped lists must have one length"),
    ('[grid]\n"transport.ustar_ratio" = [1.5, 0.8]', "point 1 (transport.ustar_ratio = 0.8): flow.ustar: "),
    ('[grid]\n"bed.restitution" = [0.5, 1.5]', "point 1 (bed.restitution = 1.5): bed.restitution: must be"),
    ('block_hops = 0', "block_hops: must be a whole number in [1,"),
])
def test_bad_sweep_files_exit_2_naming_the_key(tmp_path, capsys, body, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'case = "{RUN4}"\n{body}\n')
    code = main(["sweep", str(path), "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.startswith("saltation sweep: error: bad.toml: ") and message in err, err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv, message", [
    (["no-such-file.toml"], "SPEC: no sweep file at"),
    ([str(CI_SWEEP), "--workers", "0"], "--workers: must be in [1, 1024]"),
])
def test_bad_options_exit_2(capsys, argv, message):
    code = main(["sweep", *argv])
    _, err = capsys.readouterr()
    assert code == 2 and message in err, err


def test_a_failing_block_stops_the_sweep_naming_its_point(tmp_path):
    path = tmp_path / "failing.toml"
    path.write_text(f'case = "{RUN4}"\n[set]\n"run.hops" = 2\n"run.grains" = 1\n'
                    '[grid]\n"integrator.t_max" = [10.0, 0.01]\n')
    proc = saltation("sweep", path, "--workers", 1, "--json", "--out", tmp_path / "out", store=tmp_path / "store")
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 3 and out == ""
    assert "point 1 (integrator.t_max = 0.01), point-1-grains-0-0: " in err, err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_an_unreachable_scheduler_exits_2(tmp_path):
    proc = saltation("sweep", CI_SWEEP, "--scheduler", "tcp://127.0.0.1:9", "--out", tmp_path / "out",
                     store=tmp_path / "store")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "--scheduler: cannot reach a Dask scheduler at tcp://127.0.0.1:9" in err, err
