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


def test_a_mobile_bed_run_prints_its_shields_number_and_writes_its_outputs(short_case, tmp_path, capsys):
    import meshio

    code, out, err = run_cli(capsys, "run", short_case, "--out", tmp_path / "r")
    assert code == 0, err
    result = tmp_path / "r"
    summary = json.loads((result / "summary.json").read_text())
    bed = summary["dem_transport"]
    assert "U*/U*c =" not in out
    assert f"mobile bed: Shields number {bed['shields_depth']:.3f}" in out
    assert f"{bed['shields']:.3f} (fluid + grain stress at it)" in out

    grains = meshio.read(result / "dem_transport_grains.vtk")
    n = bed["grains"]["mobile"] + bed["grains"]["fixed"]
    assert grains.points.shape == (n, 3)
    assert set(grains.point_data) >= {"id", "type", "radius_m", "velocity_m_s"}
    assert (grains.point_data["type"] == 2).sum() == bed["grains"]["mobile"]
    fixed = grains.point_data["type"] == 1
    assert not grains.point_data["velocity_m_s"][fixed].any()        # the rough bottom does not move
    assert grains.point_data["velocity_m_s"][~fixed].any()
    column = meshio.read(result / "dem_transport_column.vtk")
    cells = len(column.points) - 1
    assert set(column.point_data) == {"tau_f_pa", "tau_p_pa"}
    assert column.point_data["tau_f_pa"][-1] == 0.0                   # the free surface
    assert {name: len(v[0]) for name, v in column.cell_data.items()} == {
        "phi": cells, "phi_mobile": cells, "u_p_m_s": cells, "u_f_m_s": cells}

    hops = bed["hops"]
    assert 0 <= hops["hops"] <= hops["flights"] and hops["ustar_m_s"] > 0.0
    page = (result / "report.html").read_text()
    assert "two-way coupled mobile bed" in page and "hops of the mobile grains" in page
    assert f"{bed['q_star']['mean']:.4g} +- {bed['q_star']['error']:.2g}" in page
    for name in ("dem_transport_q_star.png", "dem_transport_profiles.png"):
        assert (result / name).is_file() and f"<b>{name}</b>" in page
    assert "<code>dem_transport_grains.vtk</code>" in page
