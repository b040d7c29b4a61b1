"""Exact first contact of a sphere moving on a straight line with a set of fixed spheres."""
from __future__ import annotations

import numpy as np


def first_hit(origin, direction, centres, contact_distance: float) -> tuple[float, int]:
    """Path length (m) along unit ``direction`` from ``origin`` to the first contact, and the index.

    A contact is a centre distance equal to ``contact_distance`` (sum of radii). Returns
    ``(inf, -1)`` when the line misses every sphere. Spheres already overlapping ``origin``
    count as hit at path length 0.
    """
    o = np.asarray(origin, float)
    u = np.asarray(direction, float)
    rel = np.asarray(centres, float) - o
    b = rel @ u
    c = np.einsum("ij,ij->i", rel, rel) - contact_distance**2
    disc = b * b - c
    t = np.where(c <= 0.0, 0.0, b - np.sqrt(np.where(disc >= 0.0, disc, 0.0)))
    ok = ((disc >= 0.0) & (t >= 0.0) & (b > 0.0)) | (c <= 0.0)
    if not ok.any():
        return float("inf"), -1
    t = np.where(ok, t, np.inf)
    k = int(np.argmin(t))
    return float(t[k]), k


def tile(centres, periods, reach: int) -> np.ndarray:
    """Copies of ``centres`` shifted by -reach..reach periods along each periodic axis.

    ``periods`` = (Lx or None, Ly or None), m.
    """
    centres = np.asarray(centres, float)
    out = centres
    for axis, period in enumerate(periods):
        if period is None:
            continue
        blocks = []
        for k in range(-reach, reach + 1):
            shifted = out.copy()
            shifted[:, axis] += k * period
            blocks.append(shifted)
        out = np.concatenate(blocks)
    return out
