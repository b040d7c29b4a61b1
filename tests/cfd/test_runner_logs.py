"""Log checks and convergence verdicts of the runner (synthetic logs, no OpenFOAM)."""
from __future__ import annotations

import numpy as np
import pytest

from lagrangian_model.errors import RunError
from scripts.openfoam.history import judge
from scripts.openfoam.runner import check_log

HEADER = "trapFpe: Floating point exception trapping enabled (FOAM_SIGFPE).\n"


@pytest.mark.parametrize("text", [
    HEADER,
    HEADER + "smoothSolver:  Solving for k, Initial residual = 0.3, Final residual = 1e-9, No Iterations 3\n",
])
def test_clean_log_passes(tmp_path, text):
    log = tmp_path / "log.solver"
    log.write_text(text)
    check_log(log)


@pytest.mark.parametrize("text,match", [
    ("#1  Foam::sigFpe::sigHandler(int) at ??:?\n", "floating-point exception"),
    ("--> FOAM FATAL ERROR:\nkeyword div(phi,k) is undefined\n", "FOAM FATAL"),
    ("Solving for Ux, Initial residual = nan, Final residual = nan\n", "nan"),
    ("Solving for Ux, Initial residual = 3e+05, Final residual = 1\n", "diverged"),
])
def test_failed_log_names_itself(tmp_path, text, match):
    log = tmp_path / "log.solver"
    log.write_text(HEADER + text)
    with pytest.raises(RunError, match=match) as info:
        check_log(log)
    assert str(log) in str(info.value)


def test_judge_settled_and_converged(tmp_path):
    ustar = 0.075 * (1 + 0.5 * np.exp(-np.arange(40) / 3.0))
    verdict = judge(ustar, None, 0.075, 1e-3, tmp_path / "log")
    assert verdict.settled and verdict.converged


def test_judge_still_changing(tmp_path):
    ustar = np.linspace(0.09, 0.076, 40)
    verdict = judge(ustar, None, 0.075, 1e-3, tmp_path / "log")
    assert not verdict.settled and "still changing" in verdict.reason


def test_judge_divergence(tmp_path):
    with pytest.raises(RunError, match="diverged"):
        judge(np.array([0.075, 1.0, 50.0]), None, 0.075, 1e-3, tmp_path / "log")
    with pytest.raises(RunError, match="non-finite"):
        judge(np.array([0.075, np.nan]), None, 0.075, 1e-3, tmp_path / "log")
