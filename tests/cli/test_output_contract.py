"""The output contract (scripts/output.py) of every command that writes files.

A result directory holds a manifest marker written last; only such a directory, holding exactly
its listed files, may be replaced; replacement is atomic; paths are checked before any work; a
second writer is refused; a write error is one line and keeps the earlier result.
"""
from __future__ import annotations

import errno
import math
import multiprocessing
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import scripts.commands.splash as splash
from lagrangian_model.errors import InputError, IntegrationError
from scripts import output
from scripts.cli import main
from scripts.output import RESULT_MARKER, atomic_directory, first_non_finite, is_result, write_json
from program_checks import unavailable
from support import REPO, run_cli

SPLASH = ["splash", "--theta-in", "45", "--e", "0.6", "--f", "0.4"]
IMPULSE = ["impulse", "--e", "1", "--f", "0.4", "--v1", "1.25,0.485", "--v2", "1.30,-0.20", "--diameter", "1.36e-3"]
HOPS = ["hops", "--hops", "2"]


def assert_refused(code, out, err, option):
    """Exit 2 with one line on stderr naming ``option``, nothing on stdout."""
    assert code == 2, err
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert f"{option}:" in err


def snapshot(directory: Path) -> dict:
    """Every file below ``directory`` (hidden ones too) with its bytes."""
    return {p.relative_to(directory).as_posix(): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def splash_result(capsys, target: Path) -> dict:
    """A genuine result (``splash --plot``) at ``target``; returns its snapshot."""
    assert run_cli(capsys, *SPLASH, "--plot", target)[0] == 0
    assert is_result(target)
    return snapshot(target)


@pytest.mark.parametrize("command, option", [(HOPS, "--out"), (SPLASH, "--plot"), (IMPULSE, "--plot")])
def test_a_fake_provenance_beside_a_user_file_is_not_an_earlier_result(capsys, tmp_path, command, option):
    """The issue's case: ``thesis.tex`` beside ``{}`` in provenance.json is refused, not wiped
    (``splash``/``impulse --plot`` used to write file by file into any directory)."""
    d = tmp_path / "d"
    d.mkdir()
    (d / "thesis.tex").write_text("precious")
    (d / "provenance.json").write_text("{}")
    before = snapshot(tmp_path)
    code, out, err = run_cli(capsys, *command, option, d)
    assert_refused(code, out, err, option)
    assert "thesis.tex" in err
    assert snapshot(tmp_path) == before and sorted(os.listdir(tmp_path)) == ["d"]


@pytest.mark.parametrize("tamper", ["user file added", "listed file edited", "listed file removed",
                                    "marker removed", "marker faked", "empty folder added", "link added"])
def test_a_tampered_result_is_refused_and_left_alone(capsys, tmp_path, tamper):
    target = tmp_path / "plots"
    splash_result(capsys, target)
    if tamper == "user file added":
        (target / "notes.txt").write_text("mine")
    elif tamper == "listed file edited":
        with open(target / "fig2_impulse.png", "ab") as f:
            f.write(b"annotated")
    elif tamper == "listed file removed":
        (target / "fig5_alpha_range.png").unlink()
    elif tamper == "marker removed":
        (target / RESULT_MARKER).unlink()
    elif tamper == "marker faked":
        (target / RESULT_MARKER).write_text("{}")
    elif tamper == "empty folder added":
        (target / "drafts").mkdir()
    else:
        (target / "link").symlink_to(tmp_path)
    before = snapshot(tmp_path)
    assert_refused(*run_cli(capsys, *SPLASH, "--plot", target), "--plot")
    assert snapshot(tmp_path) == before
    assert sorted(os.listdir(tmp_path)) == ["plots"]   # no lock or temporary left beside it


@pytest.mark.parametrize("command, option", [(SPLASH, "--plot"), (IMPULSE, "--plot"), (HOPS, "--out")])
def test_an_earlier_result_is_replaced_whole(capsys, tmp_path, command, option):
    target = tmp_path / "result"
    assert run_cli(capsys, *command, option, target)[0] == 0
    first = snapshot(target)
    assert RESULT_MARKER in first and is_result(target)
    (target / "stale.txt").write_text("x")   # ... and taken away again: only the listed files
    (target / "stale.txt").unlink()
    assert run_cli(capsys, *command, option, target)[0] == 0
    assert is_result(target) and sorted(os.listdir(tmp_path)) == ["result"]


@pytest.mark.parametrize("out", [".", "..", "sub/.."])
def test_out_dot_or_a_parent_of_the_current_directory_is_refused(capsys, tmp_path, monkeypatch, out):
    target = tmp_path / "result"
    assert run_cli(capsys, *HOPS, "--out", target)[0] == 0
    before = snapshot(tmp_path)
    monkeypatch.chdir(target)
    code, stdout, err = run_cli(capsys, *HOPS, "--out", out)
    assert_refused(code, stdout, err, "--out")
    assert "current directory or one of its parents" in err
    assert snapshot(tmp_path) == before


def test_a_symlink_out_is_refused_before_any_work(capsys, tmp_path, monkeypatch):
    target = tmp_path / "result"
    assert run_cli(capsys, *HOPS, "--out", target)[0] == 0
    link = tmp_path / "link"
    link.symlink_to(target)

    def no_work(*args, **kwargs):
        raise AssertionError("computed before the output path was checked")

    monkeypatch.setattr("scripts.commands.hops.run_hops", no_work)
    code, out, err = run_cli(capsys, *HOPS, "--out", link)
    assert_refused(code, out, err, "--out")
    assert "symbolic link" in err and is_result(target)


@pytest.mark.parametrize("command, option", [(SPLASH, "--plot"), (IMPULSE, "--plot"), (HOPS, "--out")])
def test_an_existing_file_is_refused_in_one_line(capsys, tmp_path, command, option):
    a_file = tmp_path / "figure.png"
    a_file.write_bytes(b"mine")
    code, out, err = run_cli(capsys, *command, option, a_file)
    assert_refused(code, out, err, option)
    assert "not a directory" in err and a_file.read_bytes() == b"mine"
    code, out, err = run_cli(capsys, *command, option, a_file / "below")
    assert_refused(code, out, err, option)


def test_profile_refuses_a_users_own_files_before_running_openfoam(capsys, tmp_path, monkeypatch):
    out_dir = tmp_path / "mine"
    out_dir.mkdir()
    (out_dir / "profile.csv").write_text("y_m,U_m_s\n0.001,0.5\n")
    (out_dir / "fit.json").write_text('{"kappa": 0.41}')
    before = snapshot(tmp_path)

    def no_run(*args, **kwargs):
        raise AssertionError("OpenFOAM started before --out was checked")

    monkeypatch.setattr("scripts.openfoam.profile.run_case", no_run)
    assert_refused(*run_cli(capsys, "profile", REPO / "cases" / "channel_boundaryfoam", "--out", out_dir), "--out")
    assert snapshot(tmp_path) == before


def test_dem_compare_refuses_a_plain_directory_before_any_liggghts_run(capsys, tmp_path, monkeypatch):
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "seed-paper-check.md").write_text("# ours")
    before = snapshot(tmp_path)

    def no_run(*args, **kwargs):
        raise AssertionError("LIGGGHTS started before --out was checked")

    monkeypatch.setattr("dem_validation.study.calibration_table", no_run)
    assert_refused(*run_cli(capsys, "dem-compare", "--out", docs), "--out")
    assert snapshot(tmp_path) == before


def dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_work_directories_of_killed_writers_are_removed(capsys, tmp_path):
    target = tmp_path / "plots"
    stale = tmp_path / f".plots.saltation-tmp-{dead_pid()}-x1"
    stale.mkdir()
    for name in ("summary.json", "provenance.json", RESULT_MARKER):   # even one that looks complete
        (stale / name).write_text("{}")
    live = tmp_path / ".plots.saltation-tmp-1-x2"   # pid 1 is alive: another writer's, left alone
    live.mkdir()
    assert run_cli(capsys, *SPLASH, "--plot", target)[0] == 0
    assert not stale.exists() and live.exists() and is_result(target)


# ---- a kill at any moment leaves the old complete result or the new one --------------------

def _write_then_die(target: str, point: str, exchange: bool) -> None:
    """In a forked child: replace ``target`` and die (os._exit) at ``point``."""
    def die(*args, **kwargs):
        os._exit(9)

    if not exchange:
        output._exchange = lambda a, b: False
    if point == "sealed":
        output._swap_in = die
    elif point == "swapped":
        output._discard = die
    elif point == "deleting old":
        def delete_one_then_die(path, *args, **kwargs):
            next(p for p in Path(path).iterdir() if p.is_file()).unlink()
            os._exit(9)
        output.shutil.rmtree = delete_one_then_die
    elif point == "between renames":
        real, calls = os.rename, []

        def rename(a, b):
            calls.append(a)
            if len(calls) == 2:
                os._exit(9)
            real(a, b)
        output.os.rename = rename
    with atomic_directory(Path(target)) as tmp:
        (tmp / "a.txt").write_text("new")
        if point == "writing":
            os._exit(9)
        (tmp / "b.txt").write_text("new")


def _content(target: Path) -> str | None:
    """'old' or 'new' if ``target`` is one complete result, else None."""
    if not is_result(target) or sorted(os.listdir(target)) != [RESULT_MARKER, "a.txt", "b.txt"]:
        return None
    values = {(target / n).read_text() for n in ("a.txt", "b.txt")}
    return values.pop() if len(values) == 1 else None


KILLS = [("writing", "old"), ("sealed", "old"), ("swapped", "new"), ("deleting old", "new")]


# renameat2 exchange swaps old and new in one step; where it is missing, two renames (the old
# result aside, the new one in) leave a moment with nothing at the target, repaired by the next writer
@pytest.mark.parametrize("exchange, point, left", [(True, p, v) for p, v in KILLS] + [(False, p, v) for p, v in KILLS]
                         + [(False, "between renames", None)])
def test_a_kill_at_any_moment_leaves_a_complete_result(tmp_path, exchange, point, left):
    target = tmp_path / "result"
    with atomic_directory(target) as tmp:
        (tmp / "a.txt").write_text("old")
        (tmp / "b.txt").write_text("old")
    child = multiprocessing.get_context("fork").Process(target=_write_then_die, args=(str(target), point, exchange))
    child.start()
    child.join(30)
    assert child.exitcode == 9
    if left is not None:
        assert _content(target) == left
    else:
        # killed between renaming the old result aside and the new one in: nothing at the target
        # for a moment; the next writer puts the complete old result back before anything else
        assert not target.exists()
        with pytest.raises(RuntimeError):
            with atomic_directory(target):
                assert _content(target) == "old"
                raise RuntimeError("stop")
        assert _content(target) == "old"
    # the next writer cleans up whatever the killed one left beside the target
    with atomic_directory(target) as tmp:
        (tmp / "a.txt").write_text("next")
        (tmp / "b.txt").write_text("next")
    assert _content(target) == "next" and os.listdir(tmp_path) == ["result"]


# ---- two writers ----------------------------------------------------------------------------

def test_a_second_writer_is_refused_while_the_first_writes(tmp_path):
    target = tmp_path / "result"
    entered, finish = threading.Event(), threading.Event()
    failures = []

    def first():
        try:
            with atomic_directory(target) as tmp:
                (tmp / "a.txt").write_text("first")
                entered.set()
                finish.wait(20)
        except BaseException as exc:   # noqa: BLE001 (reported below)
            failures.append(exc)

    thread = threading.Thread(target=first)
    thread.start()
    assert entered.wait(20)
    try:
        with pytest.raises(InputError, match="being written by another saltation run"):
            with atomic_directory(target) as tmp:
                (tmp / "a.txt").write_text("second")
    finally:
        finish.set()
        thread.join(20)
    assert not failures and (target / "a.txt").read_text() == "first" and is_result(target)


def test_a_command_is_refused_while_another_process_holds_the_target(capsys, tmp_path):
    target = tmp_path / "plots"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from scripts.output import check_output_dir; "
         "check_output_dir(sys.argv[1], '--plot'); print('held', flush=True); time.sleep(60)", str(target)],
        cwd=REPO, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        code, out, err = run_cli(capsys, *SPLASH, "--plot", target)
        assert_refused(code, out, err, "--plot")
        assert "being written by another saltation run" in err and not target.exists()
    finally:
        holder.kill()
        holder.wait()
    assert run_cli(capsys, *SPLASH, "--plot", target)[0] == 0   # a killed holder's lock is free again
    assert os.listdir(tmp_path) == ["plots"]


# ---- write errors -----------------------------------------------------------------------------

def _no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "trajectory.vtk")


@pytest.mark.parametrize("command, option, writer", [
    (SPLASH, "--plot", "scripts.commands.splash._save"),
    (HOPS, "--out", "scripts.commands.hops.write_trajectory_vtk"),
])
def test_a_full_disk_is_one_line_and_keeps_the_earlier_result(capsys, tmp_path, monkeypatch, command, option, writer):
    target = tmp_path / "result"
    assert run_cli(capsys, *command, option, target)[0] == 0
    before = snapshot(tmp_path)
    monkeypatch.setattr(writer, _no_space)
    code, out, err = run_cli(capsys, *command, option, target)
    assert_refused(code, out, err, option)
    assert str(target) in err and "No space left on device" in err
    assert snapshot(tmp_path) == before


def test_a_real_full_file_system_keeps_the_earlier_result(capsys, tmp_path):
    """The same on a small tmpfs that fills up (needs the right to mount; skipped without it)."""
    mount = tmp_path / "small"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mount)],
                      capture_output=True).returncode != 0:
        unavailable("cannot mount a tmpfs here (needs root)")
    try:
        target = mount / "plots"
        assert run_cli(capsys, *IMPULSE, "--plot", target)[0] == 0
        before = snapshot(target)
        free = shutil.disk_usage(mount).free
        (mount / "filler").write_bytes(b"\0" * max(free - 16 * 1024, 0))
        code, out, err = run_cli(capsys, *IMPULSE, "--plot", target)
        assert_refused(code, out, err, "--plot")
        assert "No space left on device" in err
        assert snapshot(target) == before and sorted(os.listdir(mount)) == ["filler", "plots"]
    finally:
        subprocess.run(["umount", str(mount)], check=True)


# ---- permissions (checked up front; run as an unprivileged user when the tests run as root) ---

CHECK = ("import sys\n"
         "from lagrangian_model.errors import InputError\n"
         "from scripts.output import check_output_dir\n"
         "try:\n"
         "    check_output_dir(sys.argv[1], '--out')\n"
         "except InputError as exc:\n"
         "    print(exc)\n"
         "    sys.exit(2)\n")


def check_as_user(target: Path) -> subprocess.CompletedProcess:
    """``check_output_dir(target)`` in a process of an unprivileged user."""
    prefix = []
    if os.geteuid() == 0:
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            unavailable("running as root without setpriv: no unprivileged user to test with")
        prefix = [setpriv, "--reuid=65534", "--regid=65534", "--clear-groups"]
    cache = target.parent.parent / "numba-cache"   # importing the package compiles (numba caches there)
    cache.mkdir(exist_ok=True)
    cache.chmod(0o777)
    env = dict(os.environ, PYTHONPATH=str(REPO), NUMBA_CACHE_DIR=str(cache))
    if prefix and subprocess.run(prefix + [sys.executable, "-c", "import scripts.output"], cwd=target.parent.parent,
                                 capture_output=True, env=env).returncode != 0:
        unavailable(f"the unprivileged user cannot import the project from {REPO} (a checkout or .venv "
                    "in a directory private to root, e.g. made by mktemp -d)")
    return subprocess.run(prefix + [sys.executable, "-c", CHECK, str(target)], cwd=target.parent.parent,
                          capture_output=True, text=True, env=env)


def test_an_earlier_result_we_may_not_delete_is_refused_up_front(shared_dir):
    parent = shared_dir / "parent"
    parent.mkdir()
    target = parent / "result"
    with atomic_directory(target) as tmp:
        (tmp / "a.txt").write_text("old")
    if os.geteuid() == 0:
        os.chown(parent, 65534, 65534)   # the user may rename in the parent, not empty the result
    target.chmod(0o555)
    proc = check_as_user(target)
    assert proc.returncode == 2 and "--out" in proc.stdout and "cannot be deleted" in proc.stdout
    assert _has_only(target, "a.txt")


def test_a_parent_we_may_not_write_is_refused_up_front(shared_dir):
    parent = shared_dir / "parent"
    parent.mkdir()
    parent.chmod(0o555)
    proc = check_as_user(parent / "new")
    assert proc.returncode == 2 and "--out" in proc.stdout and "not writable" in proc.stdout
    assert os.listdir(parent) == []


def _has_only(target: Path, name: str) -> bool:
    return sorted(os.listdir(target)) == sorted([name, RESULT_MARKER])


# ---- a result of one command is never replaced by another's ---------------------------------

RUN = ["run", REPO / "cases" / "lee_hsu_run4", "--hops", "2"]


@pytest.mark.parametrize("first, second", [
    ((SPLASH, "--plot"), (HOPS, "--out")),
    ((HOPS, "--out"), (SPLASH, "--plot")),
    ((IMPULSE, "--plot"), (SPLASH, "--plot")),
    ((RUN, "--out"), (HOPS, "--out")),
    ((HOPS, "--out"), (RUN, "--out")),
])
def test_a_result_of_another_command_is_refused_in_one_line(capsys, tmp_path, first, second):
    """The review's case: ``run --out r`` then ``hops --out r`` replaced the run's report."""
    (command, option), (other, other_option) = first, second
    target = tmp_path / "r"
    assert run_cli(capsys, *command, option, target)[0] == 0
    before = snapshot(tmp_path)
    code, out, err = run_cli(capsys, *other, other_option, target)
    assert_refused(code, out, err, other_option)
    assert f"it holds a result of 'saltation {command[0]}'" in err
    assert snapshot(tmp_path) == before and os.listdir(tmp_path) == ["r"]


def test_the_marker_names_the_command_and_a_marker_without_one_is_refused(capsys, tmp_path):
    import json

    target = tmp_path / "plots"
    splash_result(capsys, target)
    marker = json.loads((target / RESULT_MARKER).read_text())
    assert marker["command"] == "splash" and marker["format"] == 2
    del marker["command"]   # as an earlier saltation wrote it
    (target / RESULT_MARKER).write_text(json.dumps(marker))
    code, out, err = run_cli(capsys, *SPLASH, "--plot", target)
    assert_refused(code, out, err, "--plot")
    assert "did not record its command" in err


def test_bench_results_of_different_benchmarks_are_different_kinds(tmp_path):
    output.set_command("bench scaling")
    try:
        with atomic_directory(tmp_path / "r") as tmp:
            (tmp / "scaling.json").write_text("{}")
        output.set_command("bench basset")
        with pytest.raises(InputError, match="it holds a result of 'saltation bench scaling'"):
            output.check_output_dir(tmp_path / "r")
        output.set_command("bench scaling")
        output.check_output_dir(tmp_path / "r")
    finally:
        output.release_outputs()
        output.set_command(None)


@pytest.mark.parametrize("command, option", [(HOPS, "--out"), (SPLASH, "--plot"), (IMPULSE, "--plot"),
                                             (RUN, "--out"), (["bench", "scaling"], "--out"),
                                             (["sweep", REPO / "cases"], "--out")])
def test_an_empty_output_option_is_refused_naming_it(capsys, tmp_path, monkeypatch, command, option):
    """The review's case: ``run --out ""`` said ". is the current directory"."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        main([str(a) for a in command] + [option, ""])
    out, err = capsys.readouterr()
    assert info.value.code == 2 and out == "" and err.count("\n") == 1
    assert f"argument {option}: must name a file or directory, not an empty string" in err
    assert os.listdir(tmp_path) == []


def test_a_reservation_that_writes_nothing_leaves_no_directory(tmp_path):
    """A command refused or interrupted after reserving ``a/b/result`` leaves no ``a/b``."""
    output.check_output_dir(tmp_path / "a" / "b" / "result")
    assert (tmp_path / "a" / "b").is_dir()
    output.release_outputs()
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("json_flag", [["--json"], []], ids=["json", "table"])
@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_a_non_finite_result_is_one_line_and_exit_3(capsys, monkeypatch, json_flag, bad):
    """With or without ``--json`` (which once ended in a ValueError traceback, exit 1; the table
    printed ``inf`` unchecked)."""
    monkeypatch.setattr(splash, "run", lambda args: {"a": 1.0, "rebound": {"e_mean": [0.5, bad]}, "z": bad})
    monkeypatch.setattr(splash, "render", lambda r: f"e = {r['rebound']['e_mean'][1]}")
    code, out, err = run_cli(capsys, *SPLASH, *json_flag)
    assert code == 3 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "rebound.e_mean[1]" in err and "not finite" in err      # the first non-finite key, in JSON order


def test_write_json_names_the_non_finite_key(tmp_path):
    with pytest.raises(IntegrationError, match=r"summary.json is not finite: length_D.mean = inf"):
        write_json(tmp_path / "summary.json", {"length_D": {"mean": math.inf, "std": 0.1}})
    assert not (tmp_path / "summary.json").exists()
    assert first_non_finite({"b": [1.0, 2], "a": "inf", "c": None}) is None
