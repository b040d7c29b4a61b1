"""Mean velocity profile of a finished channel run, at the cell centres, plus a VTK export.

boundaryFoam writes ``graphs/<time>/Uf.xy`` (distance from the bed, U); simpleFoam's case-local
``system/singleGraph`` (``interpolationScheme cell``, ``midPoint`` set) writes
``postProcessing/singleGraph/<time>/line_U.xy`` (y, Ux, Uy, Uz). Both are cell-centre values.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from lagrangian_model.errors import RunError


def latest_time(folder: Path) -> Path:
    """The numerically latest time folder in ``folder``."""
    times = [p for p in folder.iterdir() if p.is_dir() and is_number(p.name)] if folder.is_dir() else []
    if not times:
        raise RunError(f"no time folders in {folder}")
    return max(times, key=lambda p: float(p.name))


def is_number(name: str) -> bool:
    """True if ``name`` reads as a float (an OpenFOAM time folder, a number in a log)."""
    try:
        float(name)
    except ValueError:
        return False
    return True


def read_profile(run_dir: Path, solver: str) -> tuple[np.ndarray, np.ndarray]:
    """(y, U): bed distances (m) of the cell centres, ascending, and streamwise velocity (m/s)."""
    run_dir = Path(run_dir)
    if solver == "boundaryFoam":
        path = latest_time(run_dir / "graphs") / "Uf.xy"
    else:
        path = latest_time(run_dir / "postProcessing" / "singleGraph") / "line_U.xy"
    try:
        data = np.loadtxt(path, ndmin=2)
    except (OSError, ValueError) as exc:
        raise RunError(f"cannot read the velocity profile {path}: {exc}") from None
    order = np.argsort(data[:, 0])
    y, u = data[order, 0], data[order, 1]
    if y.size < 2 or not (np.all(np.isfinite(u)) and np.all(np.diff(y) > 0)):
        raise RunError(f"bad velocity profile in {path}")
    return y, u


def read_cell_fields(run_dir: Path) -> dict[str, np.ndarray]:
    """Cell centres (m) and cell values of U (m/s), k and nut at the latest time, via pyvista (float32)."""
    import pyvista

    reader = pyvista.OpenFOAMReader(str(Path(run_dir) / "case.foam"))
    reader.set_active_time_value(reader.time_values[-1])
    mesh = reader.read()["internalMesh"]
    fields = {"centres": np.asarray(mesh.cell_centers().points, dtype=float)}
    for name in ("U", "k", "nut"):
        if name in mesh.cell_data:
            fields[name] = np.asarray(mesh.cell_data[name], dtype=float)
    return fields


def export_vtk(run_dir: Path, path: Path) -> Path:
    """Write the latest-time internal mesh with its cell fields to ``path`` (.vtu); returns the path."""
    import pyvista

    reader = pyvista.OpenFOAMReader(str(Path(run_dir) / "case.foam"))
    reader.set_active_time_value(reader.time_values[-1])
    mesh = reader.read()["internalMesh"]
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.vtu")
    mesh.save(tmp)
    tmp.replace(path)
    return path
