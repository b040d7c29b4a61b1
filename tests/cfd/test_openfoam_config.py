"""The [openfoam] table: strict keys, clear errors (no OpenFOAM needed)."""
from __future__ import annotations

from pathlib import Path

import pytest

from lagrangian_model.errors import InputError, RunError
from scripts.openfoam.config import load_channel_case, validate_openfoam_section
from scripts.openfoam.runner import rough_omega_wall, run_step

CASES = Path(__file__).resolve().parents[2] / "cases"


@pytest.mark.parametrize("name", ["channel_boundaryfoam", "channel_simplefoam"])
def test_shipped_cases_validate(name):
    case = load_channel_case(CASES / name)
    assert case.ustar == 0.075 and case.depth == 0.0464


@pytest.mark.parametrize("table,field", [
    ({"solver": "simpleFoam", "cels": 40}, "openfoam.cels"),
    ({"turbulence": "kEpsilon"}, "openfoam.solver"),
    ({"solver": "pisoFoam"}, "openfoam.solver"),
    ({"solver": "simpleFoam", "turbulence": "SpalartAllmaras"}, "openfoam.turbulence"),
    ({"solver": "simpleFoam", "cells": 2}, "openfoam.cells"),
    ({"solver": "simpleFoam", "cells": 40.5}, "openfoam.cells"),
    ({"solver": "simpleFoam", "cells": True}, "openfoam.cells"),
    ({"solver": "simpleFoam", "ks": -1e-3}, "openfoam.ks"),
    ({"solver": "simpleFoam", "ks": "1mm"}, "openfoam.ks"),
    ({"solver": "simpleFoam", "relax_U": 1.5}, "openfoam.relax_U"),
    ({"solver": "simpleFoam", "fit_band": [0.2, 0.03]}, "openfoam.fit_band"),
    ({"solver": "boundaryFoam", "cells_x": 4}, "openfoam.cells_x"),
])
def test_bad_table_names_the_key(table, field):
    with pytest.raises(InputError) as info:
        validate_openfoam_section(table)
    assert info.value.field == field
    assert str(info.value).startswith(field)


def test_defaults():
    config = validate_openfoam_section({"solver": "boundaryFoam"})
    assert config.turbulence == "kEpsilon" and config.cells_x == 1 and config.fit_band == (0.03, 0.2)


def test_wilcox_rough_omega():
    # ks+ = 92.6: S_R = 100/ks+, omega_w = U*^2 S_R / nu
    assert rough_omega_wall(0.075, 1.235e-3, 1e-6) == pytest.approx(0.075**2 * 100 / 92.625 / 1e-6)
    # ks+ = 10: S_R = (50/ks+)^2
    assert rough_omega_wall(0.01, 1e-3, 1e-6) == pytest.approx(0.01**2 * 25.0 / 1e-6)


def test_missing_binary_names_the_debian_package(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(RunError, match="Debian package openfoam"):
        run_step(tmp_path, "blockMesh", [], "log.blockMesh", 10.0)


def test_scene_may_link_a_channel_case(tmp_path):
    """A saltation scene names the channel case in [flow] openfoam_case (an absolute path here)."""
    (tmp_path / "case.toml").write_text(
        f'[flow]\nkind = "openfoam"\nopenfoam_case = "{(CASES / "channel_simplefoam").as_posix()}"\n')
    case = load_channel_case(tmp_path)
    assert case.directory == (CASES / "channel_simplefoam").resolve()
    assert case.openfoam.solver == "simpleFoam" and case.nu == 1.0e-6


def test_scene_without_openfoam_table_or_link(tmp_path):
    (tmp_path / "case.toml").write_text('[flow]\nkind = "openfoam"\n')
    with pytest.raises(InputError, match="openfoam_case"):
        load_channel_case(tmp_path)


@pytest.mark.parametrize("edit, field", [
    (("viscosity = 1.0e-6", "viscosty = 1.0e-6"), "fluid.viscosty"),
    (("[fluid]", "[bogus]\nx = 1\n\n[fluid]"), "bogus"),
])
def test_scene_tables_of_a_channel_case_are_strict(tmp_path, edit, field):
    import shutil
    from pathlib import Path

    from lagrangian_model.errors import InputError
    from scripts.openfoam.config import load_channel_case

    case = tmp_path / "case"
    shutil.copytree(Path(__file__).resolve().parents[2] / "cases" / "channel_boundaryfoam", case)
    toml = case / "case.toml"
    toml.write_text(toml.read_text().replace(*edit, 1))
    with pytest.raises(InputError) as info:
        load_channel_case(case)
    assert info.value.field == field
