"""Serial LIGGGHTS runs start Open MPI's singleton without its helper daemon: starting the daemon
failed in CI ("orte_init failed ... Unable to start a daemon on the local node") when two serial
impact runs started at once on a loaded machine."""
from pathlib import Path

from dem_validation import runner


def test_serial_runs_ask_for_an_isolated_singleton_and_keep_a_users_setting(monkeypatch):
    monkeypatch.delenv("OMPI_MCA_ess_singleton_isolated", raising=False)
    assert runner.serial_environment()["OMPI_MCA_ess_singleton_isolated"] == "1"
    monkeypatch.setenv("OMPI_MCA_ess_singleton_isolated", "0")
    assert runner.serial_environment()["OMPI_MCA_ess_singleton_isolated"] == "0"


def test_run_liggghts_passes_it_to_serial_runs_only(monkeypatch, tmp_path):
    seen = []

    def fake_run(argv, cwd, env, log_file, timeout):
        seen.append(env)
        return 0

    monkeypatch.delenv("OMPI_MCA_ess_singleton_isolated", raising=False)
    monkeypatch.setattr(runner, "liggghts_executable", lambda: "/usr/bin/liggghts")
    monkeypatch.setattr(runner, "run_program", fake_run)
    monkeypatch.setattr(runner, "mpirun_command", lambda argv, np: argv)
    script = Path(tmp_path) / "x.in"
    script.write_text("")
    runner.run_liggghts(script)
    runner.run_liggghts(script, np=2)
    assert seen[0]["OMPI_MCA_ess_singleton_isolated"] == "1" and seen[1] is None
