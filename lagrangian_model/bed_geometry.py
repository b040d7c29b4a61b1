"""Which collision angles a grain can reach on a packed bed of equal spheres.

A grain of diameter D travels in the x-y plane along ``d = (cos theta_in, -sin theta_in)``
and hits a bed of touching spheres of the same diameter, centres at y = 0. Contact
happens when the impactor's centre, moving on a straight line, first comes within D of a
bed centre (the ray-cast of the impactor's centre against spheres of radius D). Impact
points are uniformly distributed along the bed (the line's crossing of y = 0 is uniform
over one period; for "hex" also its lateral position z). Angles in rad, theta_in in
(0, pi/2]. ``alpha`` is DESIGN §2's collision angle.

Beds:

* ``"row"``: a 2-D row, centres at x = k D. Exact closed forms (derived in
  docs/seed-paper-check.md): ``alpha_min = max(60°, 90° - theta_in)`` (grazing the top of a
  grain), ``alpha_max = 120°`` (the cusp with the upstream neighbour) for theta_in >= 30°
  and ``180° - theta_in - arcsin(1 - sin theta_in)`` (the shadow of the upstream neighbour)
  below. The density is ``p(alpha | theta_in) = -cos(alpha + theta_in) / sin(theta_in)`` on
  that range (the impact parameter varies as D sin(alpha + theta_in)).
* ``"hex"``: one hexagonal close-packed layer in the x-z plane, rows along x (x spacing
  D, row spacing sqrt(3) D / 2, every other row shifted D / 2). The contact normal is 3-D;
  ``alpha`` is the angle of its projection on the x-y plane (the 2-D model drops the
  out-of-plane part). Ranges and samples come from the ray cast itself (numerical).

``alpha_range_paper`` keeps the seed's own ranges (linear alpha_min, eq. 33) for comparison.
"""
from __future__ import annotations

import math

import numpy as np

BEDS = ("row", "hex")
_DEG = math.pi / 180.0


def check_theta(theta_in: float) -> float:
    """Return ``theta_in`` (rad) as float, or raise ValueError if outside (0, pi/2]."""
    theta_in = float(theta_in)
    if not (0.0 < theta_in <= math.pi / 2 + 1e-12):
        raise ValueError(f"theta_in must be in (0, pi/2] rad, got {theta_in!r}")
    return theta_in


def _check_bed(bed: str) -> None:
    if bed not in BEDS:
        raise ValueError(f"bed must be one of {BEDS}, got {bed!r}")


# ---------------------------------------------------------------- exact 2-D row
def _row_range(theta_in: float) -> tuple[float, float]:
    lo = max(60.0 * _DEG, math.pi / 2 - theta_in)
    if theta_in >= 30.0 * _DEG:
        hi = 120.0 * _DEG
    else:
        hi = math.pi - theta_in - math.asin(1.0 - math.sin(theta_in))
    return lo, hi


def row_density(alpha, theta_in: float) -> np.ndarray:
    """Exact p(alpha | theta_in) on the 2-D row, 1/rad (zero outside the reachable range)."""
    theta_in = check_theta(theta_in)
    lo, hi = _row_range(theta_in)
    a = np.asarray(alpha, dtype=float)
    p = -np.cos(a + theta_in) / math.sin(theta_in)
    return np.where((a >= lo) & (a <= hi), p, 0.0)


def row_cdf(alpha: float, theta_in: float) -> float:
    """Cumulative probability P(collision angle <= alpha | theta_in) on the 2-D row."""
    theta_in = check_theta(theta_in)
    lo, hi = _row_range(theta_in)
    a = min(max(float(alpha), lo), hi)
    return (math.sin(lo + theta_in) - math.sin(a + theta_in)) / math.sin(theta_in)


def row_inverse_cdf(u, theta_in: float) -> np.ndarray:
    """alpha (rad) at cumulative probability u on the 2-D row (sin(alpha + theta) falls linearly in u)."""
    theta_in = check_theta(theta_in)
    lo, _ = _row_range(theta_in)
    s = math.sin(lo + theta_in) - np.asarray(u, dtype=float) * math.sin(theta_in)
    return math.pi - theta_in - np.arcsin(np.clip(s, -1.0, 1.0))


# ---------------------------------------------------------------- ray casting
def _bed_centres(bed: str, x_lo: float, x_hi: float) -> np.ndarray:
    """Bed centres (units of D, shape (k, 3)) covering x in [x_lo, x_hi] plus one grain each side."""
    ks = np.arange(math.floor(x_lo) - 2, math.ceil(x_hi) + 3, dtype=float)
    if bed == "row":
        return np.stack([ks, np.zeros_like(ks), np.zeros_like(ks)], axis=-1)
    rows = [np.stack([ks + 0.5 * (j % 2), np.zeros_like(ks), np.full_like(ks, j * math.sqrt(3.0) / 2.0)], axis=-1)
            for j in range(-2, 5)]
    return np.concatenate(rows)


def _cell(bed: str) -> tuple[float, float]:
    """Size (x, z) of the periodic cell over which impact points are uniform, units of D."""
    return (1.0, 0.0) if bed == "row" else (1.0, math.sqrt(3.0))


def _first_contact(start: np.ndarray, d: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w = start[:, None, :] - centres[None, :, :]                            # (rays, grains, 3)
    b = w @ d
    disc = b * b - (np.einsum("rgk,rgk->rg", w, w) - 1.0)
    s = np.where(disc >= 0.0, -b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
    s = np.where(s >= 0.0, s, np.inf)
    first = np.argmin(s, axis=1)
    s_hit = s[np.arange(len(start)), first]
    if not np.all(np.isfinite(s_hit)):
        raise RuntimeError("a ray missed the bed: the grain patch is too small")
    return start + s_hit[:, None] * d - centres[first], first


def ray_cast(theta_in: float, x0, z0=None, bed: str = "row") -> tuple[np.ndarray, np.ndarray]:
    """Cast impactor centres along the impact direction onto the bed.

    ``x0`` (units of D): where each undisturbed centre line crosses y = 0, in [0, 1);
    ``z0`` its lateral position (hex only, in [0, sqrt(3))). Returns ``(alpha, normal)``:
    the collision angle (rad) of the first contact and the 3-D unit normal from the bed
    grain to the impactor. Each line starts just above the highest possible contact
    (y = D), so no contact is missed whatever theta_in.
    """
    theta_in = check_theta(theta_in)
    _check_bed(bed)
    x0 = np.atleast_1d(np.asarray(x0, dtype=float))
    z0 = np.zeros_like(x0) if z0 is None else np.broadcast_to(np.asarray(z0, float), x0.shape)
    d = np.array([math.cos(theta_in), -math.sin(theta_in), 0.0])
    lift = 1.001 / math.sin(theta_in)                                      # path length from y=1.001 to y=0
    start = np.stack([x0, np.zeros_like(x0), z0], axis=-1) - lift * d
    centres = _bed_centres(bed, float(start[:, 0].min()), float(x0.max()))
    normals = np.empty_like(start)
    chunk = max(1, 2_000_000 // (3 * len(centres)))
    for i in range(0, len(start), chunk):
        normals[i:i + chunk] = _first_contact(start[i:i + chunk], d, centres)[0]
    alpha = np.arctan2(normals[:, 1], normals[:, 0])
    return alpha, normals


def _uniform_impacts(bed: str, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray | None]:
    lx, lz = _cell(bed)
    x0 = rng.uniform(0.0, lx, n)
    z0 = rng.uniform(0.0, lz, n) if lz > 0 else None
    return x0, z0


def _grid_impacts(bed: str, n: int) -> tuple[np.ndarray, np.ndarray | None]:
    """Deterministic midpoint grid of about n impact points over the periodic cell."""
    lx, lz = _cell(bed)
    if lz == 0.0:
        return (np.arange(n) + 0.5) / n * lx, None
    m = max(2, int(math.sqrt(n)))
    gx, gz = np.meshgrid((np.arange(m) + 0.5) / m * lx, (np.arange(m) + 0.5) / m * lz)
    return gx.ravel(), gz.ravel()


def alpha_grid(theta_in: float, n: int = 40000, bed: str = "row") -> np.ndarray:
    """Collision angles (rad) of about n impacts on a deterministic uniform grid of impact points.

    Each angle carries equal probability, so means over this array are deterministic
    estimates of means over p(alpha | theta_in).
    """
    x0, z0 = _grid_impacts(bed, n)
    return ray_cast(theta_in, x0, z0, bed)[0]


# ---------------------------------------------------------------- public API
def _hex_extreme(theta_in: float, sign: float) -> float:
    """max of sign * alpha over impact points on the hex cell: a 60 x 60 grid, then, around
    each of its 8 best points, three rounds of 15 x 15 grids shrinking fivefold."""
    lx, lz = _cell("hex")
    x0, z0 = _grid_impacts("hex", 3600)
    a = sign * ray_cast(theta_in, x0, z0, "hex")[0]
    value = float(a.max())
    for start in np.argsort(a)[-8:]:
        bx, bz = x0[start], z0[start]
        hx, hz = lx / 60, lz / 60
        for _ in range(3):
            gx, gz = np.meshgrid(bx + np.linspace(-hx, hx, 15), bz + np.linspace(-hz, hz, 15))
            gx, gz = np.mod(gx.ravel(), lx), np.mod(gz.ravel(), lz)
            b = sign * ray_cast(theta_in, gx, gz, "hex")[0]
            i = int(np.argmax(b))
            bx, bz = gx[i], gz[i]
            value = max(value, float(b[i]))
            hx, hz = hx / 5, hz / 5
    return sign * value


def alpha_range(theta_in: float, bed: str = "row") -> tuple[float, float]:
    """Reachable collision angles ``(alpha_min, alpha_max)`` in rad for impact angle ``theta_in`` (rad).

    "row": exact closed form; "hex": extremes of the ray cast found by a grid search with
    local refinement (within about 0.1 deg of a dense ray cast; shallow impacts are the
    hardest, their extremes sit on thin shadow edges).
    """
    theta_in = check_theta(theta_in)
    _check_bed(bed)
    if bed == "row":
        return _row_range(theta_in)
    return _hex_extreme(theta_in, -1.0), _hex_extreme(theta_in, 1.0)


def alpha_samples(theta_in: float, n: int, rng: np.random.Generator, bed: str = "row") -> np.ndarray:
    """n collision angles (rad) drawn from the exact geometric p(alpha | theta_in).

    "row": inverse CDF of the closed-form density; "hex": ray casts of uniformly random
    impact points. All randomness from ``rng``.
    """
    theta_in = check_theta(theta_in)
    _check_bed(bed)
    if bed == "row":
        return row_inverse_cdf(rng.uniform(0.0, 1.0, n), theta_in)
    x0, z0 = _uniform_impacts(bed, n, rng)
    return ray_cast(theta_in, x0, z0, bed)[0]


def eq33_alpha_max(theta_in: float, reading: str = "printed") -> float:
    """Seed eq. 33 (Rowinski & Czernuszenko 1999) for alpha_max (rad), ``a = -tan(theta_in)``.

    ``reading="printed"``: radicals exactly as typeset,
    ``tan(alpha_max - 90°) = (a r + sqrt(a(-a - 2r) + a^2)) / (a - a sqrt(a(-a - 2r) + r))``,
    ``r = sqrt(1 + a^2)``; it gives 151°-180°, impossible on a packed row.
    ``reading="corrected"``: ``(a r + sqrt(d) + a^2) / (a - a sqrt(d) + r)``, ``d = a(-a - 2r)``
    (the tangent line to the upstream grain intersected with the target grain); it equals
    the exact row value for 0 < theta_in <= 30°.
    """
    a = -math.tan(theta_in)
    r = math.sqrt(1.0 + a * a)
    d = a * (-a - 2.0 * r)
    if reading == "printed":
        ratio = (a * r + math.sqrt(d + a * a)) / (a - a * math.sqrt(d + r))
    elif reading == "corrected":
        ratio = (a * r + math.sqrt(d) + a * a) / (a - a * math.sqrt(d) + r)
    else:
        raise ValueError(f"reading must be 'printed' or 'corrected', got {reading!r}")
    return math.pi / 2 + math.atan(ratio)


def alpha_range_paper(theta_in: float, reading: str = "printed") -> tuple[float, float]:
    """The seed's reachable range (rad): (60°, 120°) for theta_in >= 30°; below, alpha_min
    linear in theta_in (90° at 0, 60° at 30°) and alpha_max from eq. 33 (``reading`` as in
    :func:`eq33_alpha_max`)."""
    theta_in = check_theta(theta_in)
    if theta_in >= 30.0 * _DEG:
        return 60.0 * _DEG, 120.0 * _DEG
    return math.pi / 2 - theta_in, eq33_alpha_max(theta_in, reading)
