"""every bad input is one line on stderr, exit 2, nothing written and no solver run.

Each case here failed before the case schema (a traceback, exit 0 or 3, or a wrong key named).
"""
import shutil
import warnings
from pathlib import Path

import pytest

from scripts.cli import main
from support import CASES, REPO


def refused(capsys, argv, *words, monkeypatch=None):
    """Run the command; assert exit 2, one stderr line holding ``words``, nothing on stdout."""
    try:
        code = main(argv)
    except SystemExit as exc:        # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


@pytest.fixture(autouse=True)
def _no_solver(monkeypatch, tmp_path):
    """Any LIGGGHTS or OpenFOAM process would be a failure of these tests: make one impossible."""
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / "runs"))
    monkeypatch.chdir(tmp_path)


DEM_IMPACT = ["dem-impact", "--json", "--impacts", "10"]


@pytest.mark.parametrize("argv, words", [
    (DEM_IMPACT + ["--speed", "1e308"], ("--speed (dem.impact.speed)", "(0, 50] m/s")),
    (DEM_IMPACT + ["--speed", "1e6"], ("--speed (dem.impact.speed)",)),
    (DEM_IMPACT + ["--speed", "40"], ("--speed (dem.impact.speed)", "Hertz overlap")),
    (DEM_IMPACT + ["--f", "1e308"], ("--f (bed.friction)",)),
    (DEM_IMPACT + ["--e", "0.06"], ("--e (bed.restitution)", "0.22")),
    (DEM_IMPACT + ["--e", "0.04"], ("--e (bed.restitution)",)),
    (DEM_IMPACT + ["--theta-in", "1e-308"], ("--theta-in (dem.impact.theta_in_deg)",)),
    (["dem-impact", "--json", "--impacts", "1000000000"], ("--impacts (dem.impact.impacts)",)),
    (DEM_IMPACT + ["--jobs", "-1"], ("--jobs (run.threads)",)),
    (["dem-hops", "--json", "--ustar", "1e300"], ("--ustar (flow.ustar)",)),
    (["dem-hops", "--json", "--ustar", "1e-300"], ("--ustar (flow.ustar)", "[1e-12, 10] m/s")),
    (["dem-hops", "--json", "--ustar", "1e-9"], ("flow.ustar", "threshold of motion")),
    (["dem-hops", "--json", "--grains", "1000000000"], ("--grains (dem.saltation.grains)",)),
    (["dem-hops", "--json", "--duration", "1e300"], ("--duration (dem.saltation.duration)",)),
    (["dem-hops", "--json", "--duration", "99"], ("dem.saltation.duration", "steps")),
    # dem-compare's options have dem-impact's ranges (an earlier review, gap 4: these reached LIGGGHTS)
    (["dem-compare", "--out", "dc", "--impacts", "1000000000"], ("--impacts (dem.impact.impacts)",)),
    (["dem-compare", "--out", "dc", "--jobs", "1000000000"], ("--jobs (run.threads)",)),
    (["dem-compare", "--out", "dc", "--theta-in", "30,1e-308"], ("--theta-in (dem.impact.theta_in_deg)", "[0.5, 90]")),
    (["dem-compare", "--out", "dc", "--impacts", "5"], ("--impacts (dem.impact.impacts)", ">= 10")),
])
def test_dem_options_are_bounded_before_any_run(capsys, argv, words):
    refused(capsys, argv, *words)
    assert not Path("runs").exists()


@pytest.mark.parametrize("argv, words", [
    (["hop", "--case", str(CASES / "dem_impact")], ("has no model scene", "run.steps")),
    (["hop", "--dt", "1e-308"], ("--dt (integrator.dt)",)),
    (["hop", "--diameter", "1e-308"], ("--diameter (grain.diameter)",)),
    (["hop", "--roughness", "1e-308"], ("--roughness (flow.roughness)",)),
    (["hop", "--roughness", "1000"], ("--roughness (flow.roughness)",)),
    (["hop", "--diameter", "1e-5", "--roughness", "1.235e-3"], ("flow.roughness", "below 0.25 D")),
    (["hop", "--ustar", "1e300"], ("--ustar (flow.ustar)",)),
    # found by the fuzz: 1e-309 overflowed the suspension number w_s/(kappa U*) to inf, 5e-324 divided by 0
    (["hop", "--ustar", "1e-309"], ("--ustar (flow.ustar)", "[1e-12, 10] m/s")),
    (["hop", "--ustar", "5e-324"], ("--ustar (flow.ustar)",)),
    (["hop", "--effects", "drag," + "x" * 10_000], ("--effects (effects.names[1])", "characters")),
    (["dem-impact", "--case", str(CASES / "lee_hsu_run4")], ("dem", "no [dem] table")),
])
def test_model_options_and_cases(capsys, argv, words):
    err = refused(capsys, argv, *words)
    assert len(err) < 500


def test_a_start_below_the_bed_moving_down_is_refused_before_compiling(capsys, tmp_path):
    case = tmp_path / "low"
    case.mkdir()
    (case / "case.toml").write_text("[initial]\nheight_D = 0.4\nv_ustar = -1.0\n")
    refused(capsys, ["hop", "--case", str(case)], "initial.height_D", "inside the bed")


def test_an_openfoam_case_that_does_not_exist_is_reported_under_its_key(capsys, tmp_path):
    case = tmp_path / "c"
    case.mkdir()
    (case / "case.toml").write_text('[flow]\nkind = "openfoam"\nopenfoam_case = "/nonexistent"\n')
    refused(capsys, ["hop", "--case", str(case)], "flow.openfoam_case", "/nonexistent")


@pytest.mark.parametrize("content, words", [
    (b"\x00\xff\xfe binary", ("not UTF-8",)),
    (b"\xef\xbb\xbf[flow]\n", ("byte-order mark",)),
    (b"a = " + b"{b = " * 3000 + b"1" + b"}" * 3000, ("nested too deeply",)),
])
def test_profile_on_a_broken_case_file(capsys, tmp_path, content, words):
    case = tmp_path / "c"
    shutil.copytree(CASES / "channel_boundaryfoam", case)
    (case / "case.toml").write_bytes(content)
    refused(capsys, ["profile", str(case), "--json"], *words)


def test_zero_lift_and_friction_are_valid_dem_saltation_inputs(tmp_path):
    """[saltation] rejected 0 for lift_coefficient and friction."""
    from dem_validation.config import load_saltation_case

    case = tmp_path / "c"
    shutil.copytree(CASES / "dem_saltation", case)
    toml = case / "case.toml"
    text = toml.read_text().replace("coefficient = 0.2 ", "coefficient = 0.0 ").replace("friction = 0.4 ", "friction = 0.0 ")
    toml.write_text(text)
    _, flow = load_saltation_case(case)
    assert flow.lift_coefficient == 0.0 and flow.friction == 0.0


def test_one_vocabulary_no_saltation_table(tmp_path):
    """The [saltation] table and its second names are gone: the same keys as every case."""
    from lagrangian_model.errors import InputError
    from dem_validation.config import load_saltation_case

    case = tmp_path / "c"
    shutil.copytree(CASES / "dem_saltation", case)
    toml = case / "case.toml"
    toml.write_text(toml.read_text() + "\n[saltation]\nfluid_density = 1000.0\n")
    with pytest.raises(InputError, match="did you mean 'reference'|valid keys here"):
        load_saltation_case(case)
    _, flow = load_saltation_case(CASES / "dem_saltation")
    assert flow.B == 5.3 and flow.roughness == pytest.approx(1.235e-3)


@pytest.mark.parametrize("table", ["", "y_m,U_m_s\n", "y_m,U_m_s\n\n  \n"], ids=["empty", "header", "blank-rows"])
def test_an_empty_flow_table_is_one_line_without_warnings(tmp_path, capsys, table):
    """An empty or header-only ``flow.table`` CSV (numpy's loadtxt once added a UserWarning of two
    more stderr lines to the error)."""
    case = tmp_path / "e"
    case.mkdir()
    (case / "case.toml").write_text('[flow]\nkind = "table"\ntable = "p.csv"\n')
    (case / "p.csv").write_text(table)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        refused(capsys, ["hop", "--case", str(case)], "flow.table", "no data rows")
    assert [str(w.message) for w in caught] == []
