"""Fuzzing the inputs of ``saltation calibrate`` (its table of measured runs) and ``saltation
sweep`` (its sweep file: axes of every size and kind of value, and ``--scheduler``). Every input
either reaches the command's work (the fit, the blocks: stopped there by the test) or is refused
with one line on stderr, exit 2; never a traceback, never a model run before the checks end."""
from __future__ import annotations

import json
import math
import re

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from lagrangian_model import calibration as cal
from scripts.commands import calibrate as calibrate_command
from scripts.commands import sweep as sweep_command
from scripts.sweep import spec
from support import CASES, run_cli

RUN4 = CASES / "lee_hsu_run4"
FUZZ = settings(max_examples=120, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


class Reached(Exception):
    """The command got past every check to its work."""


def _reached(*a, **k):
    raise Reached


def _outcome(capsys, *argv) -> str:
    """'work' when the command got to its work, else 'refused' after checking the refusal."""
    try:
        code, out, err = run_cli(capsys, *argv)
    except Reached:
        capsys.readouterr()
        event("reached the work")
        return "work"
    assert code == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err, (code, err)
    assert err.startswith(f"saltation {argv[0]}: error: ") and len(err) < 2000, err
    event("refused: " + err.split(": error: ", 1)[1].split(":", 1)[0][:30])
    return "refused"


# ---- calibrate: tables of measured runs -------------------------------------------------------

magnitudes = st.builds(lambda sign, exp, mantissa: sign * mantissa * 10.0 ** exp,
                       st.sampled_from([1.0, -1.0]), st.integers(-320, 308), st.floats(1.0, 9.99))
# D, s and U* of grains that saltate (U*/U*c about 1.3-2.5), the measured numbers of any size
plausible = {"D": st.sampled_from([1.36e-3, 2.47e-3, 3e-3]), "s": st.sampled_from([2.5, 2.65]),
             "U*": st.sampled_from([0.06, 0.075, 0.09]),
             "L": st.floats(1e-3, 0.5), "H": st.floats(1e-4, 0.05), "U": st.floats(0.05, 3.0)}
odd_cells = st.one_of(st.just(""), st.just(" "), st.sampled_from(["nan", "inf", "-inf", "1e999", "0x10", "1_0", "--1"]),
                      magnitudes.map(repr), st.text(max_size=12))


@st.composite
def tables(draw):
    """The text of a CSV table: a header of known, unknown, repeated or missing columns (with or
    without a byte-order mark), rows of plausible or odd cells, too long or too short. About half
    are clean tables of plausible runs with one flaw or none."""
    clean = draw(st.booleans())
    if clean:
        measured = draw(st.lists(st.sampled_from(["L", "H", "U", "source"]), min_size=1, max_size=4, unique=True))
        columns = draw(st.permutations(["D", "s", "U*", *measured]))
    else:
        columns = draw(st.lists(st.sampled_from([*calibrate_command.TABLE_COLUMNS, "d", "U* ", "x", "\ufeffD"]),
                                min_size=0, max_size=8))
        if draw(st.booleans()):
            columns = [c for c in ("D", "s", "U*") if c not in columns] + columns
    odd_one = 20 if clean else 3      # one cell in this many is odd
    rows = []
    for _ in range(draw(st.integers(0 if not clean else 1, 4))):
        cells = []
        for c in columns:
            good = plausible.get(c.strip())
            if c == "source":
                cells.append(draw(st.text("abc ,\"", max_size=8)))
            elif good is not None and draw(st.integers(0, odd_one)):
                cells.append(repr(draw(good)))
            else:
                cells.append(draw(odd_cells))
        if draw(st.integers(0, 4 * odd_one)) == 0:
            cells = cells[:draw(st.integers(0, len(cells)))] + draw(st.lists(odd_cells, max_size=2))
        rows.append(cells)

    def line(cells):
        return ",".join(json.dumps(c) if ("," in c or '"' in c or "\n" in c) and (clean or draw(st.booleans())) else c
                        for c in cells)
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    end = draw(st.sampled_from(["", newline, newline, '"'] if not clean else ["", newline]))
    text = newline.join([line(columns), *(line(r) for r in rows)]) + end
    return ("\ufeff" if draw(st.booleans()) else "") + text


@pytest.fixture
def stop_at_the_fit(monkeypatch):
    """The fit and any model ensemble end the command: what is checked is all before them."""
    monkeypatch.setattr(cal, "calibrate", _reached)
    monkeypatch.setattr(cal, "model_numbers", _reached)


@FUZZ
@given(text=tables())
def test_calibrate_target_table_fuzz(stop_at_the_fit, capsys, tmp_path_factory, text):
    root = tmp_path_factory.mktemp("table")
    table = root / "runs.csv"
    table.write_text(text, encoding="utf-8", newline="")
    outcome = _outcome(capsys, "calibrate", RUN4, "--target", table, "--out", root / "out")
    assert not (root / "out").exists()
    if outcome == "work":    # a table that reaches the fit is one the reader takes whole
        rows = calibrate_command.read_table(table)
        assert rows and all(all(math.isfinite(r[k]) for k in ("D", "s", "U*")) for r in rows)


@FUZZ
@given(data=st.binary(max_size=300))
def test_calibrate_target_bytes_fuzz(stop_at_the_fit, capsys, tmp_path_factory, data):
    root = tmp_path_factory.mktemp("bytes")
    table = root / "runs.csv"
    table.write_bytes(b"D,s,U*,L\n" + data)
    _outcome(capsys, "calibrate", RUN4, "--target", table, "--out", root / "out")
    assert not (root / "out").exists()


# ---- sweep: sweep files and schedulers --------------------------------------------------------

KEYS = ["grain.diameter", "bed.friction", "bed.restitution", "transport.ustar_ratio", "flow.ustar", "run.hops",
        "run.grains", "run.seed", "effects.names", "grain", "grain.colour", "integrator.t_max", ""]
values = st.one_of(
    st.sampled_from([2.47e-3, 1.36e-3, 0.3, 0.6, 1.5, 2.0, 0.075, 3, 20, 1, True, "drag", "1.5"]),
    magnitudes, st.sampled_from([math.nan, math.inf, 0, -1, 2 ** 63]),
    st.lists(st.sampled_from(["drag", "lift", "gravity", "added_mass", "basset"]), max_size=4),
    st.dictionaries(st.sampled_from(["diameter", "friction", "x"]), st.floats(0.0, 1.0), max_size=2))
# an axis size: small, or one past a limit (the values are made, not drawn)
sizes = st.sampled_from([0, 1, 2, 3, 3, 400, spec.MAX_POINTS + 1])


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, (int, str)):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"


@st.composite
def axes(draw, good=None):
    """A TOML list of axis values: drawn ones (``good`` ones, distinct, when given), or many made
    ones (with a repeat or not)."""
    n = draw(sizes) if good is None or draw(st.integers(0, 4)) == 0 else 2
    if n > 10:
        made = [0.1 + 1e-7 * i for i in range(n)]
        if draw(st.booleans()):
            made[-1] = made[0]
        return "[" + ", ".join(map(repr, made)) + "]"
    if good is not None:
        return _toml_value(draw(st.lists(good, min_size=n, max_size=n, unique=True)))
    if draw(st.integers(0, 9)) == 0:
        return _toml_value(draw(values))          # not a list
    return "[" + ", ".join(_toml_value(draw(values)) for _ in range(n)) + "]"


# keys with values that make valid points of Run 4
GOOD = {"bed.friction": st.sampled_from([0.2, 0.3, 0.5]), "bed.restitution": st.sampled_from([0.5, 0.6, 0.7]),
        "transport.ustar_ratio": st.sampled_from([1.5, 2.0, 2.5]),
        "grain.diameter": st.sampled_from([1.36e-3, 2.47e-3, 5e-3])}


@st.composite
def sweep_files(draw):
    """The text of a sweep file: about half are plausible studies of Run 4 with one flaw or none."""
    clean = draw(st.booleans())
    lines = []
    case = str(RUN4) if clean else draw(st.sampled_from([str(RUN4), str(RUN4), "no_such_case", None]))
    if case is not None:
        lines.append(f"case = {json.dumps(case)}")
    if draw(st.integers(0, 3 if clean else 1)) == 0:
        lines.append(f"block_hops = {_toml_value(draw(st.one_of(st.integers(-5, 10 ** 9), values)))}")
    if draw(st.integers(0, 8)) == 0:
        lines.append(f"{draw(st.sampled_from(['gird', 'description', 'sett']))} = {_toml_value(draw(values))}")
    lines.append("[set]")
    lines += [f'"run.hops" = {draw(st.sampled_from([2, 3]))}', '"run.grains" = 1']
    for key in draw(st.lists(st.sampled_from(KEYS), max_size=0 if clean else 2, unique=True)):
        if key not in ("run.hops", "run.grains"):
            lines.append(f"{json.dumps(key)} = {_toml_value(draw(values))}")
    for table in ("grid", "zip"):
        keys = draw(st.lists(st.sampled_from(list(GOOD) if clean else KEYS), max_size=2, unique=True))
        if keys:
            lines.append(f"[{table}]")
            lines += [f"{json.dumps(k)} = {draw(axes(GOOD[k] if clean and draw(st.integers(0, 5)) else None))}"
                      for k in keys]
    return "\n".join(lines) + "\n"


schedulers = st.one_of(st.none(), st.none(), st.none(), st.none(), st.text(max_size=30),
                       st.sampled_from(["not a url", "tcp://127.0.0.1:8786", "tcp://h:0", "tcp://[::1]:1",
                                        "http://127.0.0.1:8786", "tcp://127.0.0.1:8786/", "tcp://:80"]))


@pytest.fixture
def stop_at_the_blocks(monkeypatch):
    """Planning the blocks ends the command: every check of the study and the options is before it."""
    monkeypatch.setattr(sweep_command, "plan_blocks", _reached)
    monkeypatch.setattr(sweep_command, "dask_client", _reached)


@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(text=sweep_files(), scheduler=schedulers)
def test_sweep_file_and_scheduler_fuzz(stop_at_the_blocks, capsys, tmp_path_factory, text, scheduler):
    root = tmp_path_factory.mktemp("sweep")
    path = root / "study.toml"
    path.write_text(text)
    argv = ["sweep", path, "--out", root / "out"] + (["--scheduler", scheduler] if scheduler is not None else [])
    if scheduler is not None and scheduler.startswith("-"):
        argv[-2:] = [f"--scheduler={scheduler}"]
    outcome = _outcome(capsys, *argv)
    assert not (root / "out").exists()
    if outcome == "work":     # a study that reaches its blocks is within the limits, its points valid
        study = spec.load_study(path)
        capsys.readouterr()   # its progress line (a slow expansion) is not the next example's stderr
        assert 1 <= len(study.points) <= spec.MAX_POINTS
        if scheduler is not None:     # and a scheduler that reaches them has a scheduler's address
            address = re.fullmatch(r"tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):([0-9]{1,5})", scheduler)
            assert address and 1 <= int(address.group(2)) <= 65535, scheduler
