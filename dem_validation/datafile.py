"""LIGGGHTS data files (atom_style granular): grains with diameter, density, position, velocity."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def write_data(path: Path, types, diameters, densities, positions, velocities, box) -> Path:
    """Write a granular data file; arrays per atom (SI), ``box`` = ((xlo, xhi), (ylo, yhi), (zlo, zhi)).

    Atom ids are 1..N in the given order; angular velocities start at zero.
    """
    types = np.asarray(types, dtype=int)
    n = len(types)
    diameters = np.broadcast_to(np.asarray(diameters, float), (n,))
    densities = np.broadcast_to(np.asarray(densities, float), (n,))
    positions = np.asarray(positions, float).reshape(n, 3)
    velocities = np.asarray(velocities, float).reshape(n, 3)
    lines = ["LIGGGHTS data file written by dem_validation", "",
             f"{n} atoms", f"{int(types.max())} atom types", ""]
    for (lo, hi), axis in zip(box, "xyz"):
        lines.append(f"{float(lo)!r} {float(hi)!r} {axis}lo {axis}hi")
    lines += ["", "Atoms", ""]
    for i in range(n):
        x, y, z = positions[i].tolist()
        lines.append(f"{i + 1} {types[i]} {float(diameters[i])!r} {float(densities[i])!r} {x!r} {y!r} {z!r}")
    lines += ["", "Velocities", ""]
    for i in range(n):
        vx, vy, vz = velocities[i].tolist()
        lines.append(f"{i + 1} {vx!r} {vy!r} {vz!r} 0.0 0.0 0.0")
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)
    return path
