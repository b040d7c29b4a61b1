"""The `saltation` contract for hop, hops and bench (DESIGN §7), and bad input."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from scripts.cli import main

REPO = Path(__file__).resolve().parents[2]


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_hop_json_keys(capsys):
    code, out, err = run_cli(capsys, "hop", "--json")
    assert code == 0 and err == ""
    r = json.loads(out)
    for key in ("length_m", "height_m", "duration_s", "length_D", "height_D", "n_rhs", "effects"):
        assert key in r
    assert r["effects"] == ["drag", "lift", "added_mass", "gravity"]
    assert r["length_D"] == pytest.approx(r["length_m"] / 2.47e-3)
    assert r["height_D"] > 0 and r["n_rhs"] > 10


def test_options_override_the_case(capsys):
    _, out, _ = run_cli(capsys, "hop", "--json", "--lift-coefficient", "0.5", "--log-law-B", "8.5")
    high = json.loads(out)
    _, out, _ = run_cli(capsys, "hop", "--json")
    base = json.loads(out)
    assert high["height_D"] != base["height_D"]


def test_hops_json_keys_and_reproducible(capsys, tmp_path):
    argv = ["hops", "--json", "--hops", "15", "--seed", "3"]
    _, out1, _ = run_cli(capsys, *argv)
    _, out2, _ = run_cli(capsys, *argv)
    assert out1 == out2
    r = json.loads(out1)
    assert r["hops"] == 15
    for key in ("length_D", "height_D", "duration_s", "velocity_ustar"):
        assert set(r[key]) == {"mean", "std"} and math.isfinite(r[key]["mean"])


def test_hops_writes_complete_outputs_byte_identical(capsys, tmp_path):
    for name in ("a", "b"):
        code, _, _ = run_cli(capsys, "hops", "--hops", "5", "--seed", "2", "--out", str(tmp_path / name))
        assert code == 0
    for f in ("summary.json", "trajectory.png", "trajectory.vtk", "provenance.json"):
        assert (tmp_path / "a" / f).stat().st_size > 0
    assert (tmp_path / "a" / "summary.json").read_bytes() == (tmp_path / "b" / "summary.json").read_bytes()
    import meshio
    mesh = meshio.read(tmp_path / "a" / "trajectory.vtk")
    assert mesh.points.shape[1] == 3 and "velocity_m_s" in mesh.point_data


def test_hops_below_threshold_says_so(capsys):
    code, out, _ = run_cli(capsys, "hops", "--json", "--ustar", "0.01")
    r = json.loads(out)
    assert code == 0 and r["below_threshold"] and r["hops"] == 0
    assert "below the threshold" in r["message"]


@pytest.mark.parametrize("argv, field", [
    (["hop", "--diameter", "-1"], "grain.diameter"),
    (["hop", "--effects", "drag,foo"], "effects.names"),
    (["hop", "--ustar", "nan"], "flow.ustar"),
    (["hop", "--slope", "0.3"], "flow.slope"),
    (["hop", "--diameter", "abc"], "--diameter"),
    (["hop", "--integrator", "euler"], "integrator.method"),
    (["hops", "--hops", "0"], "--hops"),
])
def test_bad_input_one_line_exit_2(capsys, argv, field):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and field in err
    if field == "effects.names":
        assert "valid: " in err and "lift" in err


@pytest.mark.parametrize("text, field", [
    ("[grain\ndiameter = 1", "not valid TOML"),
    ("[grain]\ndiamter = 1e-3\n", "grain.diamter"),
    ("[flow]\nustar = -1.0\n", "flow.ustar"),
])
def test_broken_case_file_writes_nothing(capsys, tmp_path, text, field):
    (tmp_path / "case.toml").write_text(text)
    out_dir = tmp_path / "results"
    code, out, err = run_cli(capsys, "hops", "--case", str(tmp_path), "--out", str(out_dir))
    assert code == 2 and field in err
    assert not out_dir.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"]


def test_console_script_has_no_traceback_on_bad_input():
    exe = Path(sys.executable).with_name("saltation")
    proc = subprocess.run([str(exe), "hop", "--diameter", "-1"], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "grain.diameter" in proc.stderr
    assert proc.stdout == ""


def test_hops_ensemble_of_grains_pools_independent_streams(capsys):
    _, out, _ = run_cli(capsys, "hops", "--json", "--hops", "10", "--grains", "3", "--seed", "4")
    r = json.loads(out)
    assert r["grains"] == 3 and r["hops"] == 30
    _, out1, _ = run_cli(capsys, "hops", "--json", "--hops", "10", "--grains", "1", "--seed", "4")
    one = json.loads(out1)
    # grain 0 of the ensemble is the single-grain run: same first stream from the same seed
    assert one["first_hop"] == r["first_hop"]
    assert one["length_D"] != r["length_D"]
