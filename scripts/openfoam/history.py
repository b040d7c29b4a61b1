"""Convergence histories of a channel run (friction velocity at the bed, bulk velocity) and the verdict.

boundaryFoam prints ``uTau`` every iteration; simpleFoam's ``wallShearStress`` and
``volFieldValue`` function objects write ``postProcessing/<name>/<start time>/*.dat``
at every write time (one folder per pass).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lagrangian_model.errors import RunError
from scripts.openfoam.extract import is_number

_UTAU = re.compile(r"uTau = ([-+0-9.eE]+)")
SETTLE_WINDOW = 0.25  # fraction of the history over which "settled" is judged


@dataclass(frozen=True)
class Verdict:
    """Outcome of one pass: final U* at the wall (m/s), bulk velocity (m/s or nan) and why."""

    converged: bool
    settled: bool
    ustar_wall: float
    ubar: float
    reason: str
    change: float = 0.0  # relative spread of U* over the last quarter of the history


def boundaryfoam_utau(log: Path) -> np.ndarray:
    """The friction velocity (m/s) that boundaryFoam printed at each iteration of ``log``."""
    values = np.array([float(v) for v in _UTAU.findall(log.read_text(errors="replace"))])
    if values.size == 0:
        raise RunError(f"no uTau in {log}")
    return values


def _dat_rows(folder: Path) -> np.ndarray:
    """Rows of every ``*.dat`` under ``folder/<start time>/``, in time order, as numbers."""
    rows = []
    for start in sorted(folder.iterdir(), key=lambda p: float(p.name)):
        for dat in sorted(start.glob("*.dat")):
            for line in dat.read_text().splitlines():
                if line.strip() and not line.startswith("#"):
                    rows.append([float(t) for t in line.replace("(", " ").replace(")", " ").split()
                                 if is_number(t)])
    return np.array(rows)


def simplefoam_history(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(U* at the bed, bulk velocity) in m/s at each write time of a simpleFoam run."""
    try:
        shear = _dat_rows(run_dir / "postProcessing" / "wallShearStress")
        bulk = _dat_rows(run_dir / "postProcessing" / "bulk")
    except (OSError, ValueError) as exc:
        raise RunError(f"cannot read the function-object output in {run_dir}/postProcessing: {exc}") from None
    if shear.size == 0 or bulk.size == 0:
        raise RunError(f"no wallShearStress/bulk output in {run_dir}/postProcessing")
    # wallShearStress rows: time min(x y z) max(x y z); the bed is uniform: mean of the x components
    tau = np.abs(0.5 * (shear[:, 1] + shear[:, 4]))
    return np.sqrt(tau), bulk[:, 1]


def _relative_change(values: np.ndarray) -> float:
    tail = values[-max(2, int(math.ceil(SETTLE_WINDOW * values.size))):]
    return float(np.ptp(tail) / max(abs(tail[-1]), 1e-300))


def judge(ustar: np.ndarray, bulk: np.ndarray | None, target: float, tolerance: float,
          log: Path) -> Verdict:
    """Settled: U* (and bulk) vary by < tolerance/2 over the last quarter; converged: also U* within tolerance."""
    if not np.all(np.isfinite(ustar)) or (bulk is not None and not np.all(np.isfinite(bulk))):
        raise RunError(f"non-finite friction or bulk velocity; see {log}")
    if ustar[-1] > 100.0 * target:
        raise RunError(f"diverged: U* at the bed {ustar[-1]:.4g} m/s for a target {target:.4g}; see {log}")
    change = _relative_change(ustar)
    bulk_change = 0.0 if bulk is None else _relative_change(bulk)
    settled = change < 0.5 * tolerance and bulk_change < 0.5 * tolerance
    error = ustar[-1] / target - 1.0
    ubar = float("nan") if bulk is None else float(bulk[-1])
    if not settled:
        reason = f"U* still changing by {change:.2e}, bulk velocity by {bulk_change:.2e}"
    else:
        reason = f"U* at the bed {ustar[-1]:.5g} m/s is {error:+.2%} off the target {target:.5g}"
    return Verdict(settled and abs(error) < tolerance, settled, float(ustar[-1]), ubar, reason,
                   max(change, bulk_change))
