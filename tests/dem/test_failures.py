"""Failure paths: missing LIGGGHTS, a broken input script, bad configuration and CLI input."""
from __future__ import annotations

import pytest

from dem_validation.config import validate
from dem_validation.runner import run_liggghts
from dem_validation.templates import render
from lagrangian_model.errors import InputError, RunError
from scripts.cli import main


def test_missing_liggghts_names_the_debian_package(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    script = tmp_path / "x.in"
    script.write_text("units si\n")
    with pytest.raises(RunError, match="Debian package 'liggghts'"):
        run_liggghts(script)


@pytest.mark.liggghts
def test_broken_script_raises_with_log_path(liggghts_binary, tmp_path):
    script = tmp_path / "broken.in"
    script.write_text("units si\nno_such_command 1 2 3\n")
    with pytest.raises(RunError) as info:
        run_liggghts(script)
    log = tmp_path / "broken.screen"
    assert str(log) in str(info.value)
    assert "ERROR" in log.read_text(errors="replace")


@pytest.mark.parametrize("table, field", [
    ({"no_such_key": 1}, "dem.no_such_key"),
    ({"bed_motion": "floating"}, "dem.bed_motion"),
    ({"youngs_modulus": 1e6}, "dem.youngs_modulus"),
    ({"diameter": -1.0}, "dem.diameter"),
    ({"rotation": 1}, "dem.rotation"),
    ({"poured": {"width": 2.0}}, "dem.poured.width"),
])
def test_config_errors_name_the_field(table, field):
    with pytest.raises(InputError) as info:
        validate(table)
    assert info.value.field == field


def test_template_placeholders_must_match_values(tmp_path):
    template = tmp_path / "t.template"
    template.write_text("run ${steps}\n")
    with pytest.raises(InputError, match="no value for steps"):
        render(template, {}, tmp_path / "out.in")
    with pytest.raises(InputError, match="no placeholder for dt"):
        render(template, {"steps": 1, "dt": 1e-6}, tmp_path / "out.in")


@pytest.mark.parametrize("argv", [
    ["--theta-in", "0", "--e", "0.6", "--f", "0.4"],
    ["--theta-in", "95", "--e", "0.6", "--f", "0.4"],
    ["--theta-in", "30", "--e", "1.5", "--f", "0.4"],
    ["--theta-in", "30", "--e", "0.6", "--f", "-1"],
    ["--theta-in", "30", "--e", "0.6", "--f", "0.4", "--impacts", "0"],
    ["--theta-in", "30", "--e", "0.6", "--f", "0.4", "--speed", "-1"],
    ["--theta-in", "30", "--e", "0.6", "--f", "0.4", "--bed", "sand"],
    ["--theta-in", "abc", "--e", "0.6", "--f", "0.4"],
])
def test_cli_bad_input_exits_2(argv, capsys):
    try:
        code = main(["dem-impact", "--json", *argv])
    except SystemExit as exc:       # argparse's own errors
        code = exc.code
    assert code == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "error" in captured.err and "Traceback" not in captured.err
