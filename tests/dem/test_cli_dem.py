"""``saltation dem-impact --json`` with a real (small) LIGGGHTS ensemble."""
from __future__ import annotations

import json

import pytest

from scripts.cli import main

pytestmark = pytest.mark.liggghts


def test_dem_impact_json_contract(liggghts_binary, capsys):
    code = main(["dem-impact", "--json", "--theta-in", "30", "--speed", "1", "--e", "0.9", "--f", "0",
                 "--impacts", "20", "--seed", "3", "--jobs", "2"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["impacts"] == 20
    for key in ("speed_ratio", "vx_ratio", "vy_ratio", "angle_deg"):
        assert set(result[key]) == {"mean", "std"}
    assert 0.85 < result["speed_ratio"]["mean"] < 1.0
    assert result["model"]["per_impact_rms"]["coulomb"] < 0.01


def test_dem_hops_json(liggghts_binary, capsys):
    code = main(["dem-hops", "--json", "--grains", "3", "--duration", "0.15", "--seed", "2"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["grains"] == 3 and result["hops"] >= 1
    assert result["length_D"]["mean"] > 0.0 and result["velocity_ustar"]["mean"] > 0.0
    # the Lagrangian model of the same scene, side by side
    model = result["model"]
    assert model["hops"] >= 200 and model["effects"] == ["drag", "lift", "gravity"]
    assert 1.0 < model["length_D"]["mean"] < 100.0 and model["velocity_ustar"]["mean"] > 0.0


def test_dem_hops_bad_input_exits_2(capsys):
    assert main(["dem-hops", "--json", "--grains", "0"]) == 2
