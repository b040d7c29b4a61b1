"""``saltation bench dem-transport`` on the CI bed, shrunk to a few coupling intervals: it runs the
coupled bed, LIGGGHTS alone and the interval/stiffness rows, writes its JSON and renders them
(timings are not asserted: benchmarks measure, tests do not)."""
from __future__ import annotations

import json

import pytest

from scripts.bench import dem_transport
from support import CASES, run_cli


def test_a_case_that_is_not_a_mobile_bed_is_refused_before_any_run(capsys, tmp_path, monkeypatch):
    def fail(*args):
        raise AssertionError("a run started before the case was checked")
    monkeypatch.setattr(dem_transport, "coupled", fail)
    code, out, err = run_cli(capsys, "bench", "dem-transport", "--case", CASES / "dem_impact", "--out", tmp_path / "b")
    assert code == 2 and out == "" and "run.steps" in err and "not a mobile-bed case" in err
    assert not (tmp_path / "b").exists()


@pytest.mark.liggghts
def test_a_tiny_bench_runs_and_renders(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(dem_transport, "DURATION", 0.008)
    monkeypatch.setattr(dem_transport, "INTERVALS", (0.5, 1.0, 40.0))
    monkeypatch.setattr(dem_transport, "STIFFNESS", (1.0,))
    code, out, err = run_cli(capsys, "bench", "dem-transport", "--quiet", "--out", tmp_path / "b")
    assert code == 0, err
    r = json.loads((tmp_path / "b" / "dem-transport" / "dem_transport.json").read_text())
    c = r["coupled"]
    assert c["steps"] == r["liggghts_alone"]["steps"] == r["liggghts_alone_in_intervals"]["steps"]
    assert c["grains"] == r["liggghts_alone"]["grains"] > 0
    assert 0.0 < c["coupling_share"] < 1.0
    assert c["timing_s"]["liggghts"] + c["timing_s"]["coupling"] == pytest.approx(c["timing_s"]["transport"])
    half, case, long = r["sweep"]
    assert case["q_star_relative_to_case"] == 0.0 and case["seconds_relative_to_case"] == 1.0
    assert half["coupling_interval_s"] == pytest.approx(0.5 * case["coupling_interval_s"], rel=0.05)
    assert half["q_star_mean"] > 0.0 and half["steps"] == pytest.approx(case["steps"], rel=0.1)
    # 40 times the case's interval is beyond the drag response time the coupling allows
    assert "dem.coupling.interval" in long["error"]
    lines = out.splitlines()
    assert lines[0].startswith(f"{CASES / 'dem_bedload_ci'}: {c['grains']} grains")
    assert any(line.startswith("x40") and "refused: dem.coupling.interval" in line for line in lines)
    assert sum(line.startswith("x0.5 ") or line.startswith("x1 ") for line in lines) == 2
