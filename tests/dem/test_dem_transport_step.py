"""``saltation run`` of a mobile-bed case (the CI bed, shortened): the dem_transport step's
summary, its console lines and its outputs."""
from __future__ import annotations

import json
import re

import pytest

from support import CASES, run_cli

pytestmark = pytest.mark.liggghts


@pytest.fixture(scope="module")
def short_case(tmp_path_factory):
    """cases/dem_bedload_ci with 0.02 s of transport, averaged from 0."""
    text = (CASES / "dem_bedload_ci" / "case.toml").read_text()
    text = re.sub(r"(?m)^duration = .*$", "duration = 0.02", text)
    text = re.sub(r"(?m)^average_from = .*$", "average_from = 0.0", text)
    case = tmp_path_factory.mktemp("case") / "dem_bedload_ci"
    case.mkdir()
    (case / "case.toml").write_text(text)
    return case


def test_a_mobile_bed_run_prints_its_shields_number_not_the_log_law_stage(short_case, tmp_path, capsys):
    code, out, err = run_cli(capsys, "run", short_case, "--out", tmp_path / "r")
    assert code == 0, err
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    bed = summary["dem_transport"]
    assert "U*/U*c =" not in out
    assert f"mobile bed: Shields number {bed['shields_depth']:.3f}" in out
    assert f"{bed['shields']:.3f} (fluid + grain stress at it)" in out
