"""``saltation calibrate``'s inputs: a target table that is not a clean table of measured runs,
conditions out of saltation, names and output directories that cannot be written, all refused
in one line (exit 2) before any model run; the evaluation budget counts the Jacobian; the
progress of a long fit is on stderr per model ensemble."""
from __future__ import annotations

import json

import pytest

from lagrangian_model import calibration as cal
from scripts import progress
from scripts.commands import calibrate as command
from support import CASES, run_cli

RUN4 = CASES / "lee_hsu_run4"
HEADER = "D,s,U*,L\n"
GOOD = "0.002,2.65,0.05,0.02\n"


@pytest.fixture
def no_model_run(monkeypatch):
    """Fail the test if anything reaches a model ensemble or the fit."""
    def ran(*a, **k):
        pytest.fail("a model ensemble ran")
    monkeypatch.setattr(cal, "model_numbers", ran)
    monkeypatch.setattr(cal, "calibrate", ran)


def _refused(capsys, tmp_path, *argv) -> str:
    code, out, err = run_cli(capsys, "calibrate", RUN4, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "Traceback" not in err and not (tmp_path / "out").exists()
    return err


@pytest.mark.parametrize("body, message", [
    (HEADER + GOOD + "0.002,2.65,0.001,0.02\n", "runs.csv line 3: D = 0.002 m, s = 2.65, U* = 0.001 m/s: flow.ustar: "
                                                "U* = 0.001 m/s is at or below the threshold of motion"),
    (HEADER + GOOD + "0.0001,2.65,0.5,0.002\n", "runs.csv line 3: D = 0.0001 m, s = 2.65, U* = 0.5 m/s: flow.ustar: "
                                                "w_s/(kappa U*) = 0.0389 < 1"),
    (HEADER + "0.002,,0.05,0.02\n", "runs.csv line 2: s is missing"),
    (HEADER + "\n" + GOOD + "0.002, ,0.05,0.02\n", "runs.csv line 4: s is missing"),
    (HEADER + "0.002\n", "runs.csv line 2: s is missing (the row has 1 of the 4 columns)"),
    ("D,s,U*,L,L\n0.002,2.65,0.05,0.02,0.03\n", "runs.csv line 1: column 'L' is given twice"),
    ("D,s,U*,L,D\n0.002,2.65,0.05,0.02,0.003\n", "runs.csv line 1: column 'D' is given twice"),
    (HEADER + GOOD + "0.002,2.65,0.05,0.02,9\n", "runs.csv line 3: 5 values for the 4 columns of the header"),
    ("D,\ufeffs,U*,L\n" + GOOD, r"runs.csv line 1: unknown column '\ufeffs'"),
    ("\ufeffD,s,U*,L\n0.002,x,0.05,0.02\n", "runs.csv line 2: s = 'x' is not a number"),
    (HEADER + '0.002,"2.65\n', "runs.csv line"),
    (HEADER + "0.002,2.65,0.05,nan\n", "runs.csv line 2: L is not finite"),
])
def test_a_bad_target_table_is_refused_naming_its_line(capsys, tmp_path, no_model_run, body, message):
    table = tmp_path / "runs.csv"
    table.write_text(body, encoding="utf-8")
    err = _refused(capsys, tmp_path, "--target", table, "--out", tmp_path / "out")
    assert f"--target: {message}" in err


def test_a_byte_order_mark_before_the_header_is_read_as_no_mark(tmp_path):
    plain, marked = tmp_path / "plain.csv", tmp_path / "marked.csv"
    plain.write_text(HEADER + GOOD, encoding="utf-8")
    marked.write_text(HEADER + GOOD, encoding="utf-8-sig")
    assert marked.read_bytes().startswith(b"\xef\xbb\xbfD,")
    rows = [command.read_table(p) for p in (plain, marked)]
    assert [{k: v for k, v in r.items() if k not in ("where", "source")} for r in rows[1]] == \
           [{"D": 0.002, "s": 2.65, "U*": 0.05, "L": 0.02, "H": None, "U": None}]
    assert rows[1][0]["where"] == "marked.csv line 2"


def test_a_table_of_more_rows_than_the_limit_is_refused_at_the_first_row_over(capsys, tmp_path, no_model_run):
    table = tmp_path / "runs.csv"
    table.write_text(HEADER + GOOD * (command.MAX_ROWS + 1))
    err = _refused(capsys, tmp_path, "--target", table, "--out", tmp_path / "out")
    assert f"runs.csv line {command.MAX_ROWS + 2}: more than {command.MAX_ROWS} rows" in err


@pytest.mark.parametrize("argv, message", [
    (["--name", "a" * 250], "--name: is 250 bytes long, more than 200"),
    (["--name", "é" * 101], "--name: is 202 bytes long"),
    (["--name", "a\nb"], "--name: must be a plain file name"),
    (["--out", "FILE/out"], "--out: cannot write"),
    (["--parameters", "C_L,e", "--max-evaluations", "2"], "--max-evaluations: must be at least 3 for 2 parameter(s)"),
])
def test_names_outputs_and_budgets_are_checked_before_any_work(capsys, tmp_path, no_model_run, argv, message):
    (tmp_path / "FILE").write_text("a file, not a directory\n")
    argv = [str(tmp_path / a) if a.startswith("FILE") else a for a in argv]
    out = [] if "--out" in argv else ["--out", tmp_path / "out"]
    err = _refused(capsys, tmp_path, "--target", "sklar_dietrich", *out, *argv)
    assert message in err


def test_max_evaluations_counts_the_jacobians_evaluations(capsys, tmp_path, monkeypatch):
    ensembles = []
    real = cal.model_numbers

    def counted(*a, **k):
        ensembles.append(1)
        return real(*a, **k)

    monkeypatch.setattr(cal, "model_numbers", counted)
    code, out, err = run_cli(capsys, "calibrate", RUN4, "--target", "sklar_dietrich", "--parameters", "C_L,e",
                             "--hops", "5", "--grains", "4", "--max-evaluations", "5", "--out", tmp_path / "out",
                             "--json")
    assert code == 0, err
    record = json.loads(out)
    # one condition (the case's own): one ensemble per evaluation, the Jacobian's two included
    assert 3 <= len(ensembles) <= 5 and record["evaluations"] == len(ensembles)
    assert record["settings"]["max_evaluations"] == 5 and "counted" in record["settings"]["jacobian"]


def test_the_help_says_the_jacobian_is_counted(capsys):
    with pytest.raises(SystemExit):
        run_cli(capsys, "calibrate", "--help")
    assert "Jacobian's (one per parameter) included" in " ".join(capsys.readouterr().out.split())


def test_a_long_fit_shows_its_progress_per_model_ensemble_on_stderr(capsys, tmp_path, monkeypatch):
    """Per ensemble, not per evaluation: a table of many rows shows progress within one
    evaluation. (With --json stderr stays quiet, as before.)"""
    rows = 30
    table = tmp_path / "runs.csv"
    table.write_text(HEADER + GOOD * rows)
    monkeypatch.setattr(progress, "SHOW_AFTER_S", 0.0)
    monkeypatch.setattr(progress, "LINE_EVERY_S", 0.0)
    # a model whose hop length grows with C_L: every ensemble is instant, the fit is real
    monkeypatch.setattr(cal, "model_numbers", lambda scene, *a, **k: {
        "length_D": 10.0 * (1.0 + scene.effects["lift"]["coefficient"]), "height_D": None, "velocity_ustar": None,
        "moving_velocity_ustar": None})
    code, out, err = run_cli(capsys, "calibrate", RUN4, "--target", table, "--parameters", "C_L",
                             "--max-evaluations", "4", "--out", tmp_path / "out")
    assert code == 0, err
    assert "model ensembles" not in out and "C_L" in out       # the progress is on stderr only
    lines = [line for line in err.splitlines() if line.startswith("model ensembles")]
    assert lines[0].startswith(f"model ensembles ({rows} per evaluation, at most): 1/{4 * rows} ")
    assert lines[-1].startswith(f"model ensembles ({rows} per evaluation, at most): {4 * rows}/{4 * rows} ")


CALIBRATE_MINE = ("--target", "sklar_dietrich", "--hops", "2", "--grains", "2", "--parameters", "C_L",
                  "--max-evaluations", "2", "--threads", "1", "--name", "mine", "--json")


@pytest.mark.parametrize("existing", ["mine.toml", "mine.json"])
def test_calibrate_refuses_an_existing_file_before_any_fit(tmp_path, capsys, monkeypatch, existing):
    """``--out DIR --name NAME`` never replaces a file already there (it once did, after the fit, exit 0)."""
    out = tmp_path / "cal"
    out.mkdir()
    (out / existing).write_text("mine\n")
    monkeypatch.setattr(cal, "calibrate", lambda *a, **k: pytest.fail("the fit ran"))
    code, stdout, err = run_cli(capsys, "calibrate", RUN4, *CALIBRATE_MINE, "--out", out)
    assert code == 2 and stdout == ""
    assert err.count("\n") == 1 and "--name" in err and str(out / existing) in err
    assert sorted(p.name for p in out.iterdir()) == [existing]
    assert (out / existing).read_text() == "mine\n"


def test_a_file_that_appears_during_the_fit_is_not_replaced(tmp_path, capsys, monkeypatch):
    """The final step links, never renames over: a file written while the fit ran is kept."""
    out = tmp_path / "cal"
    real = cal.calibrate

    def fit_while_the_user_writes(*a, **k):
        out.mkdir(exist_ok=True)
        (out / "mine.json").write_text("mine\n")
        return real(*a, **k)

    monkeypatch.setattr(cal, "calibrate", fit_while_the_user_writes)
    code, _, err = run_cli(capsys, "calibrate", RUN4, *CALIBRATE_MINE, "--out", out)
    assert code == 2 and err.count("\n") == 1 and str(out / "mine.json") in err
    assert sorted(p.name for p in out.iterdir()) == ["mine.json"]
    assert (out / "mine.json").read_text() == "mine\n"
