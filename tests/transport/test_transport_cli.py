"""``saltation transport``: bad input refused naming the key, below-threshold points, outputs."""
import json

import pytest

from scripts.workflow.transport_step import without_times
from support import CASES, run_cli, run_json

BASE = (CASES / "transport_run4" / "case.toml").read_text().split("[transport]")[0]


def _case(tmp_path, transport: str):
    path = tmp_path / "case.toml"
    path.write_text(BASE + "[transport]\n" + transport)
    return path


@pytest.mark.parametrize("transport, key", [
    ("shields_max = -0.1\n", "transport.shields_max"),
    ("points = 0\n", "transport.points"),
    ("closure = 'bagnold'\n", "transport.closure"),
    ("ustar = [0.05, 0.04]\n", "transport.ustar"),
    ("ustar = [0.05]\npoints = 3\n", "transport.points"),
    ("shields_ratio_min = 50.0\nshields_max = 0.2\n", "transport.shields_max"),
    ("relaxation = 0.0\n", "transport.relaxation"),
    ("grains = 1\n", "transport.grains"),
    ("hop = 3\n", "transport.hop"),
    ("closure = 'entrainment_deposition'\ncoupling = false\nustar = [0.05]\n", "bed.entrainment"),
])
def test_bad_input_is_refused_naming_the_key(tmp_path, capsys, transport, key):
    code, out, err = run_cli(capsys, "transport", _case(tmp_path, transport), "--out", tmp_path / "out")
    assert code == 2, err
    assert key in err and out == ""
    assert not (tmp_path / "out").exists()


def test_a_flow_that_is_not_a_log_law_is_refused_naming_flow_kind(tmp_path, capsys):
    """A Shields sweep sets U* of the log law; a table profile is one flow at one U*."""
    (tmp_path / "p.csv").write_text("y_m,U_m_s\n0.001,0.2\n0.01,0.5\n0.05,0.7\n")
    text = BASE.replace('kind = "loglaw"', 'kind = "table"\ntable = "p.csv"', 1)
    assert text != BASE
    (tmp_path / "case.toml").write_text(text + "[transport]\nustar = [0.05]\n")
    code, out, err = run_cli(capsys, "transport", tmp_path / "case.toml", "--out", tmp_path / "out")
    assert code == 2 and out == "" and not (tmp_path / "out").exists()
    assert "flow.kind" in err and "'table'" in err and len(err.strip().splitlines()) == 1, err


def test_below_threshold_is_zero_with_the_reason_and_rate_rises(tmp_path, capsys):
    case = _case(tmp_path, "ustar = [0.03, 0.045, 0.06, 0.075]\ncoupling = false\nhops = 20\ngrains = 8\nsampled_grains = 3\n")
    r = run_json(capsys, "transport", case, "--out", tmp_path / "out", "--quiet")
    low = r["points"][0]
    assert low["Q_star"] == 0.0 and "at or below theta_c" in low["reason"] and "clear_water" not in low
    q = [p["Q_star"] for p in r["points"]]
    assert all(b > a for a, b in zip(q, q[1:])) and r["monotonic"]
    assert r["fit"]["points"] == 3
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert {"summary.json", "provenance.json", "q_star.png", "moving_grains.png"} <= set(files)
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["points"][1]["Q_star"] == q[1]
    # each moving point beside every law, with its ratio to Wong & Parker and MPM
    p = r["points"][2]
    assert len(p["laws"]) == 8 and p["ratio_to_wong_parker"] == pytest.approx(p["Q_star"] / p["laws"]["wong_parker"])
    assert p["clear_water"]["closure"] == "momentum"


def test_table_names_the_closure_and_coupling(tmp_path, capsys):
    case = _case(tmp_path, "ustar = [0.05]\ncoupling = false\nhops = 10\ngrains = 4\nsampled_grains = 2\n")
    code, out, err = run_cli(capsys, "transport", case, "--quiet")
    assert code == 0, err
    assert "momentum closure, coupling off" in out and "Q* rises with theta: yes" in out


def test_a_directory_of_user_files_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep")
    monkeypatch.setattr("scripts.commands.transport.transport_curve", lambda *a, **k: pytest.fail("ran"))
    code, _, err = run_cli(capsys, "transport", CASES / "transport_run4", "--out", out)
    assert code == 2 and "--out" in err
    assert (out / "notes.txt").read_text() == "keep"


def test_points_on_a_dask_cluster_give_the_serial_numbers(tmp_path, capsys):
    # two coupled points, each its own task on a local cluster of two processes: the same seeded
    # ensembles and fixed points, so the same numbers as one after the other
    case = _case(tmp_path, "ustar = [0.06, 0.09]\nhops = 8\ngrains = 4\nsampled_grains = 2\n"
                           "max_iterations = 6\ntolerance = 0.05\n")
    serial = run_json(capsys, "transport", case, "--quiet", "--threads", "1")
    parallel = run_json(capsys, "transport", case, "--quiet", "--workers", "2")
    assert all(p["Q_star"] > 0.0 and "coupling" in p for p in serial["points"])
    assert without_times(parallel["points"]) == without_times(serial["points"])


@pytest.mark.parametrize("argv, key", [
    (("--workers", "0"), "--workers"),
    (("--scheduler", "localhost:8786"), "--scheduler"),
    (("--workers", "2", "--threads", "2"), "--threads"),
])
def test_bad_parallel_options_are_refused(tmp_path, capsys, argv, key):
    case = _case(tmp_path, "ustar = [0.06]\ncoupling = false\n")
    code, out, err = run_cli(capsys, "transport", case, "--quiet", *argv)
    assert code == 2 and key in err and out == ""


def test_a_point_failing_on_a_dask_worker_names_its_shields_number(tmp_path, capsys):
    case = _case(tmp_path, "ustar = [0.09]\nhops = 8\ngrains = 4\nsampled_grains = 2\nmax_iterations = 1\n")
    code, out, err = run_cli(capsys, "transport", case, "--quiet", "--workers", "1")
    assert code == 3 and out == "", err
    assert "theta 0.2" in err and "not converged after 1 iterations" in err
