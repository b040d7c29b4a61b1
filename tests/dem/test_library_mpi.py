"""The LIGGGHTS library session on 2 MPI ranks (dem_validation.liggghts_library with np = 2):
round trips by atom ID with the atoms split over the ranks and moving between them, a LIGGGHTS
error as one RunError naming the command with no rank left running, and the CI mobile bed on 2
ranks: no grain lost, the momentum balance closed as at np = 1, the same bits twice."""
from __future__ import annotations

import os

import numpy as np
import pytest

from dem_validation import two_way
from dem_validation.config import load_bedload_case
from dem_validation.liggghts_library import Liggghts, _exited
from lagrangian_model.errors import RunError
from support import CASES
from test_liggghts_library import POSITIONS, SYSTEM
from test_two_way import assert_twice_the_same_bits

pytestmark = pytest.mark.liggghts

RANKS = 2


@pytest.fixture
def session(liggghts_binary, tmp_path):
    with Liggghts(tmp_path, "ranks", np=RANKS) as lmp:
        lmp.commands(SYSTEM)
        lmp.run(0)
        yield lmp


def test_round_trips_with_the_atoms_split_over_the_ranks(session):
    n = session.natoms
    grid = [session.extract_global(f"proc{a}") for a in "xyz"]
    assert n == 64 and grid == [1, 1, RANKS]   # the cubic box is cut in z by LIGGGHTS's default
    lo, hi = session.extract_global("subzlo"), session.extract_global("subzhi")
    x = session.gather("x")
    np.testing.assert_array_equal(x, POSITIONS)
    ids = session.ids()   # rank 0's atoms: those in its half of the box, the rest on rank 1
    assert 0 < len(ids) < n and len(ids) == session.extract_global("nlocal")
    np.testing.assert_array_equal(np.sort(ids), np.flatnonzero((x[:, 2] >= lo) & (x[:, 2] < hi)) + 1)
    velocity = np.column_stack([np.arange(n), -np.arange(n), x[:, 2]]) * 1e-3   # a function of the ID
    session.scatter("v", velocity)
    values = np.column_stack([np.arange(n), 2.0 * np.arange(n)])
    session.command("run 10")
    session.scatter_fix("data", 2, values)
    # half a box up in z: every atom changes rank, carrying its velocity and fix data with it
    session.command("displace_atoms all move 0 0 0.02 units box")
    session.run(5)
    moved = session.ids()
    assert not set(moved) & set(ids) and len(moved) + len(ids) == n
    np.testing.assert_array_equal(session.gather("v"), velocity)
    shifted = x + 15e-5 * velocity + [0.0, 0.0, 0.02]
    shifted[:, 2] -= np.where(shifted[:, 2] >= 0.04, 0.04, 0.0)   # periodic in z
    np.testing.assert_allclose(session.gather("x"), shifted, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(session.gather_fix("data", 2), values)
    np.testing.assert_array_equal(session.extract_fix("data", 2), values[moved - 1])   # rank 0's local rows
    np.testing.assert_array_equal(session.gather("type"), np.ones(n, dtype=np.int32))


def test_gaps_in_the_atom_ids_are_refused_on_every_rank(session):
    session.commands(["group gone id 7", "delete_atoms group gone compress no"])
    with pytest.raises(RunError, match=f"not 1..63 over {RANKS} ranks"):
        session.gather_fix("data", 2)
    assert session.natoms == 63   # refused on every rank alike: the session goes on


def test_a_bad_command_on_the_ranks_is_one_run_error_and_no_rank_is_left(session):
    mpirun, ranks = session._process, list(session.rank_pids)
    assert len(ranks) == RANKS and all(not _exited(pid) for pid in ranks)
    with pytest.raises(RunError) as err:
        session.command("fix broken all addforce 1.0")
    message = str(err.value)
    assert "'fix broken all addforce 1.0'" in message and "ERROR: Illegal fix addforce command" in message
    assert str(session.screen) in message and "\n" not in message
    assert mpirun.poll() is not None and all(_exited(pid) for pid in ranks)
    with pytest.raises(RunError, match="closed"):
        session.run(1)


def test_sessions_on_ranks_leave_no_process_or_file_open(liggghts_binary, tmp_path):
    before = len(os.listdir("/proc/self/fd"))
    pids = []
    for k in range(2):
        lmp = Liggghts(tmp_path / f"s{k}", np=RANKS)
        lmp.commands(SYSTEM)
        pids += [lmp._process.pid, *lmp.rank_pids]
        lmp.close()
        lmp.close()   # idempotent
    assert all(_exited(pid) for pid in pids)
    assert len(os.listdir("/proc/self/fd")) == before


@pytest.fixture(scope="module")
def ci_case():
    cfg, bed = load_bedload_case(CASES / "dem_bedload_ci")
    return cfg.replace(np=RANKS), bed


@pytest.fixture(scope="module")
def ci_run(ci_case, tmp_path_factory):
    cfg, bed = ci_case
    workdir = tmp_path_factory.mktemp("bedload-ranks")
    return two_way.run(cfg, bed, workdir), workdir


def test_the_ci_bed_on_two_ranks_loses_no_grain_and_closes_its_momentum_balance(ci_run):
    """As tests/dem/test_two_way.py checks the serial run (measured: residual 0.12 % of the
    driving at np = 1, 0.13 % at np = 2), with the box cut across x, not along its height."""
    run, workdir = ci_run
    assert "2 by 1 by 1 MPI processor grid" in (workdir / "bed.screen").read_text()
    assert run["grains"]["lost"] == 0 and run["grains"]["mobile"] == 37
    b = run["balance_pa"]
    total = b["driving"] - b["momentum_rate"]
    assert b["tau_p_bottom"] > 0.5 * total
    assert b["tau_f_bottom"] + b["tau_p_bottom"] == pytest.approx(total, rel=0.02)


def test_same_seed_on_two_ranks_gives_identical_bits(ci_case, tmp_path, monkeypatch):
    assert_twice_the_same_bits(*ci_case, tmp_path, monkeypatch)   # ci_case is on 2 ranks


def test_a_call_past_its_time_out_takes_every_rank_down(liggghts_binary, tmp_path):
    lmp = Liggghts(tmp_path, "slow", timeout=2.0, np=RANKS)
    lmp.commands(SYSTEM)
    mpirun, ranks = lmp._process, list(lmp.rank_pids)
    with pytest.raises(RunError, match="run 100000000 took longer than 2 s"):
        lmp.run(100_000_000)
    assert mpirun.poll() is not None and all(_exited(pid) for pid in ranks)
