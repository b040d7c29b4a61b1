"""``saltation hops`` at compiled speed: threads, bounded runs, progress, one pass for --out."""
import json

import meshio
import numpy as np
import pytest

from lagrangian_model import compiled_sequences as sequences
from scripts import progress
from scripts.commands import hops as hops_command
from support import run_cli


def test_one_and_two_threads_give_byte_identical_summaries(capsys, tmp_path):
    for threads in (1, 2):
        code, _, _ = run_cli(capsys, "hops", "--hops", "25", "--grains", "4", "--seed", "8", "--threads", str(threads),
                             "--out", str(tmp_path / f"t{threads}"))
        assert code == 0
    assert (tmp_path / "t1" / "summary.json").read_bytes() == (tmp_path / "t2" / "summary.json").read_bytes()
    assert json.loads((tmp_path / "t2" / "provenance.json").read_text())["threads"] == 2


@pytest.mark.parametrize("argv, field", [
    (["--threads", "0"], "--threads"),
    (["--threads", "100000"], "--threads"),
    (["--grains", "100000", "--hops", "10000000"], "--grains x --hops"),
    (["--grains", "2000", "--hops", "100000"], "--grains x --hops"),
    (["--grains", "0"], "--grains"),
])
def test_run_sizes_outside_the_bounds_are_refused(capsys, argv, field):
    code, out, err = run_cli(capsys, "hops", *argv)
    assert code == 2 and out == "" and field in err and err.count("\n") == 1


def test_long_runs_report_progress_on_stderr_even_with_json(capsys, monkeypatch):
    monkeypatch.setattr(progress, "SHOW_AFTER_S", 0.0)
    monkeypatch.setattr(progress, "LINE_EVERY_S", 0.0)
    code, out, err = run_cli(capsys, "hops", "--json", "--hops", "40", "--grains", "2")
    assert code == 0 and json.loads(out)["hops_simulated"] == 82
    lines = err.splitlines()
    assert lines and all(line.startswith("hops: ") for line in lines)
    assert lines[-1].startswith("hops: 82/82 (100 %)")
    code, out, err = run_cli(capsys, "hops", "--json", "--hops", "40", "--quiet")
    assert code == 0 and err == ""


def test_short_runs_stay_silent(capsys):
    code, _, err = run_cli(capsys, "hops", "--json", "--hops", "5")
    assert code == 0 and err == ""


def test_out_records_the_trajectory_in_the_statistics_pass(capsys, tmp_path, monkeypatch):
    calls = []
    simulate = sequences.simulate

    def counting(*args, **kwargs):
        calls.append(kwargs.get("record_trajectory"))
        return simulate(*args, **kwargs)

    monkeypatch.setattr(sequences, "simulate", counting)
    out = tmp_path / "r"
    code, _, _ = run_cli(capsys, "hops", "--hops", "50", "--seed", "2", "--out", str(out))
    assert code == 0 and calls == [True]
    summary = json.loads((out / "summary.json").read_text())
    mesh = meshio.read(out / "trajectory.vtk")
    hop_index = mesh.point_data["hop"]
    assert sorted(set(hop_index)) == list(range(20)) + list(range(31, 51))   # first and last 20 hops
    first = mesh.points[hop_index == 0]
    # the plotted first hop is the one in the statistics, to round-off
    assert first[-1, 0] - first[0, 0] == pytest.approx(summary["first_hop"]["length_m"], rel=1e-12)
    times = mesh.point_data["time_s"]
    assert np.all(np.diff(times[hop_index == 40]) > 0) and times[hop_index == 40][0] > times[hop_index == 19][-1]


def test_a_seed_gives_the_same_streams_with_the_scipy_reference_loop(capsys):
    # scipy integrators run the Python reference loop; each grain draws from the same stream
    argv = ["hops", "--json", "--hops", "12", "--grains", "2", "--seed", "4", "--rtol", "1e-10"]
    compiled = json.loads(run_cli(capsys, *argv)[1])
    reference = json.loads(run_cli(capsys, *argv, "--integrator", "scipy_rk45")[1])
    assert reference["hops"] == compiled["hops"] and reference["deposits"] == compiled["deposits"]
    for key in ("length_D", "height_D", "duration_s"):
        assert reference[key]["mean"] == pytest.approx(compiled[key]["mean"], rel=1e-5)


# With a scipy integrator (the Python reference loop) ``hops`` is bounded as the compiled run is: it
# once recorded every hop of grain 0 for --out (61 hops in the VTK file for --hops 60) and accepted
# --hops 10000000, about 47 hours of Python loop.
def test_scipy_out_records_only_the_first_and_last_hops(capsys, tmp_path):
    out = tmp_path / "sc"
    code, _, err = run_cli(capsys, "hops", "--integrator", "scipy_rk45", "--hops", "50", "--seed", "2", "--quiet",
                           "--out", out)
    assert code == 0, err
    hop_index = meshio.read(out / "trajectory.vtk").point_data["hop"]
    assert sorted(set(hop_index)) == list(range(20)) + list(range(31, 51))   # as the compiled path


@pytest.mark.parametrize("argv", [["--hops", "10000000"], ["--hops", "1000", "--grains", "100"]])
def test_scipy_run_sizes_above_the_reference_limit_are_refused_before_any_work(capsys, monkeypatch, argv):
    monkeypatch.setattr(hops_command, "run_hops", lambda *a, **k: pytest.fail("the reference loop ran"))
    code, out, err = run_cli(capsys, "hops", "--integrator", "scipy_lsoda", *argv)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "--grains x --hops" in err and f"{sequences.MAX_REFERENCE_HOPS:.0e}" in err


def test_the_compiled_limit_is_unchanged():
    sequences.check_run_size(999, 100, 1)                      # 1e5 hops: compiled, fine
    with pytest.raises(Exception, match="scipy reference loop"):
        sequences.check_run_size(999, 101, 1, reference=True)
