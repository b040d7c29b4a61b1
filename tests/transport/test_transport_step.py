"""The ``transport`` step of ``saltation run``: its summary table and its plots in the result."""
import json
import shutil

from support import CASES, run_cli


def test_a_run_of_a_transport_case_has_the_bedload_table_and_its_plots(tmp_path, capsys):
    case = tmp_path / "case"
    shutil.copytree(CASES / "transport_run4", case)
    text = (case / "case.toml").read_text()
    for key, value in (("points", 2), ("hops", 6), ("grains", 4), ("sampled_grains", 2)):
        text = "\n".join(f"{key} = {value}" if line.startswith(f"{key} = ") else line for line in text.splitlines())
    (case / "case.toml").write_text(text.replace("coupling = true", "coupling = false") + "\n")
    code, _, err = run_cli(capsys, "run", case, "--hops", "4", "--grains", "2", "--out", tmp_path / "out")
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    bedload = summary["bedload"]
    assert bedload["closure"] == "momentum" and bedload["coupling"] is False and len(bedload["points"]) == 2
    assert bedload["points"][1]["Q_star"] > bedload["points"][0]["Q_star"] > 0.0
    assert not any("seconds" in key for point in bedload["points"] for key in point)
    for i, point in enumerate(bedload["points"]):   # the points a [reference] names, by index
        assert bedload[f"point_{i}"]["shields"] == point["shields"]
        assert bedload[f"point_{i}"]["Q_star"] == {"mean": point["Q_star"], "se": point["clear_water"]["Q_star"]["se"]}
        assert bedload[f"point_{i}"]["Q_star"]["se"] > 0.0
    assert "point_2" not in bedload
    verdicts = {c["quantity"]: c["verdict"] for c in summary["comparisons"]}
    assert verdicts["bedload.point_1.shields"] == "FAIL"    # two points: point 1 is at theta = 0.5 now
    assert verdicts["bedload.point_3.Q_star.mean"] == "FAIL"   # a named quantity the run did not produce
    for name in ("q_star.png", "moving_grains.png"):
        assert (tmp_path / "out" / name).stat().st_size > 0
        assert name in (tmp_path / "out" / "report.html").read_text()
