"""``splash``: rebound of a saltating grain from a packed bed (the seed's splash function, §8).

A grain (mass 1, velocity ``v_impact``) hits a resting bed grain of mass ``mass_ratio``
(eq. 31 with ``v2 = 0``; ``math.inf`` = a fixed bed) at collision angle ``alpha`` (rad). The
impulse is ``collision.impulse_on`` with the bed's friction model (``coulomb``, ``paper`` or
``coulomb_spin``). Which alphas are reachable, and how likely, comes from the bed's
``geometry`` (``beds/geometry.py``: the 2-D ``row`` or the ``hex`` layer); ``alpha_sampling`` is
``geometric`` (the exact flux-weighted p(alpha | theta_in)) or ``uniform`` on the reachable range
(the seed, after Nino & Garcia 1994). A rebound is *continuous* (the grain hops on) when both its
components are positive beyond 1e-12 of the impact speed (seed Fig. 6 and conclusion 6); when it
is not, ``on_failure`` ``resample`` redraws alpha from the same distribution truncated to the
continuous range (deposit if that range is empty), ``deposit`` deposits the grain.

Grains moving upstream (``v_impact[0] < 0``) are handled by mirror symmetry x -> -x
(alpha -> pi - alpha).

The kernel (``beds/base.py``) is made for one variant (friction model, sampling, geometry,
on_failure) with those fixed; the continuous range is found on a grid of RANGE_GRID angles with
the edges bisected to the last floating-point digit. The functions after the bed model
(:func:`continuous_range`, :func:`rebound_statistics`, ...) are the analysis of the ``saltation
splash`` command and of the DEM comparison, on the same compiled pieces.
"""
from __future__ import annotations

import math
from typing import Literal

import numba
import numpy as np

from ..collision import FRICTION_MODELS, friction_constants, impulse, impulse_on, reduced_mass
from ..options import Options, choice, number
from ..random_streams import uniform
from . import geometry as bed_geometry
from .base import BedModel, BedOptions, Pocket

SAMPLINGS = ("uniform", "geometric")
ON_FAILURE = ("resample", "deposit")
E, F, MU = 0, 1, 2       # SplashBed.parameter_names
ROUND_OFF = 1e-12        # a stuck grain (v = 0 up to round-off) does not hop on
MAX_REDRAWS = 1000       # safety net; the truncated range makes the first redraw admissible
RANGE_GRID = 257         # angles on which the kernel searches the continuous range
HEX_BATCH = 256          # ray casts per batch when drawing from a truncated hex distribution
HEX_BATCHES = 40
_inline = numba.njit(cache=True, inline="always", error_model="numpy")


class ImpactOptions(Options):
    """An impact on the bed: its angle below the horizontal (``splash --theta-in``, ``[dem.impact]``)."""

    theta_in_deg: number(0.5, 90.0, unit="deg", description="impact angle below the horizontal") = 30.0


class SplashBedOptions(BedOptions):
    """``[bed]`` with ``model = "splash"`` (the seed's stochastic bed-grain collision)."""

    model: Literal["splash"] = "splash"
    friction_model: choice(FRICTION_MODELS) = "coulomb_spin"
    mass_ratio: number(1e-3, math.inf, allow_inf=True, description="bed-grain mass / moving-grain mass") = 500.0
    alpha_sampling: choice(SAMPLINGS) = "geometric"
    on_failure: choice(ON_FAILURE) = "resample"
    geometry: choice(bed_geometry.BEDS) = "row"


# ---------------------------------------------------------------- compiled pieces
@_inline
def rebound_on(mu, e, f, fixed_tangent, stick, vx, vy, alpha):
    """Velocity (m/s) after a grain of mass 1 moving at (vx, vy) hits a resting bed grain at alpha."""
    jx, jy = impulse_on(mu, vx, vy, alpha, e, f, fixed_tangent, stick)
    return vx + jx, vy + jy


@_inline
def continuous(ux, uy, speed):
    """Both rebound components positive beyond round-off (ROUND_OFF of the impact speed)."""
    tol = ROUND_OFF * speed
    return ux > tol and uy > tol


@_inline
def continuous_hull(mu, e, f, fixed_tangent, stick, vx, vy, lo, hi, n_grid):
    """(found, a_lo, a_hi): the hull of the angles in [lo, hi] whose rebound is continuous, found
    on ``n_grid`` equally spaced angles (the first and the last continuous one, searched from
    either end), each edge bisected 60 times."""
    speed = math.hypot(vx, vy)
    step = (hi - lo) / (n_grid - 1)
    first = -1
    for k in range(n_grid):
        a = hi if k == n_grid - 1 else k * step + lo
        ux, uy = rebound_on(mu, e, f, fixed_tangent, stick, vx, vy, a)
        if continuous(ux, uy, speed):
            first = k
            break
    if first < 0:
        return False, lo, hi
    last = first
    for k in range(n_grid - 1, first, -1):
        a = hi if k == n_grid - 1 else k * step + lo
        ux, uy = rebound_on(mu, e, f, fixed_tangent, stick, vx, vy, a)
        if continuous(ux, uy, speed):
            last = k
            break
    edges = np.empty(2)
    for side in range(2):
        k = first if side == 0 else last
        inside = hi if k == n_grid - 1 else k * step + lo
        if (side == 0 and k == 0) or (side == 1 and k == n_grid - 1):
            edges[side] = inside
            continue
        k_out = k - 1 if side == 0 else k + 1
        outside = hi if k_out == n_grid - 1 else k_out * step + lo
        for _ in range(60):
            mid = 0.5 * (inside + outside)
            ux, uy = rebound_on(mu, e, f, fixed_tangent, stick, vx, vy, mid)
            if continuous(ux, uy, speed):
                inside = mid
            else:
                outside = mid
        edges[side] = inside
    return True, edges[0], edges[1]


@_inline
def reach(theta, hexagonal):
    """Reachable collision angles (lo, hi), rad, on the bed for impact angle theta."""
    if hexagonal:
        return bed_geometry.hex_range(theta)
    return bed_geometry.row_range(theta)


@_inline
def draw_alpha(theta, rng, lo, hi, limited, geometric, hexagonal):
    """(ok, alpha) from the sampling distribution truncated to [lo, hi] (``limited``), or the
    untruncated one; ok is False if HEX_BATCHES x HEX_BATCH hex ray casts all miss the limits."""
    if not geometric:
        return True, uniform(rng, lo, hi)
    if not hexagonal:
        return True, bed_geometry.row_alpha_at(uniform(rng, bed_geometry.row_cdf_at(lo, theta),
                                                   bed_geometry.row_cdf_at(hi, theta)), theta)
    centres = bed_geometry.impact_lattice(theta, True)
    if not limited:
        x0 = uniform(rng, 0.0, 1.0)
        z0 = uniform(rng, 0.0, bed_geometry.HEX_CELL_Z)
        return True, bed_geometry.contact_angle(theta, x0, z0, centres)
    xs = np.empty(HEX_BATCH)
    zs = np.empty(HEX_BATCH)
    for _ in range(HEX_BATCHES):
        for i in range(HEX_BATCH):
            xs[i] = uniform(rng, 0.0, 1.0)
        for i in range(HEX_BATCH):
            zs[i] = uniform(rng, 0.0, bed_geometry.HEX_CELL_Z)
        for i in range(HEX_BATCH):
            a = bed_geometry.contact_angle(theta, xs[i], zs[i], centres)
            if lo <= a <= hi:
                return True, a
    return False, 0.0


# ---------------------------------------------------------------- the bed model
class SplashBed(BedModel):
    """Packed-bed model: draw alpha, rebound by eq. 31 (generalised), deposit or redraw on failure
    (module docstring)."""

    name = "splash"
    options_model = SplashBedOptions
    parameter_names = ("restitution", "friction", "reduced_mass")
    variant_options = ("friction_model", "alpha_sampling", "geometry", "on_failure")

    def parameters(self) -> np.ndarray:
        """e, f and the reduced mass of a grain of mass 1 and a bed grain of mass ``mass_ratio``."""
        o = self.options
        return np.array([o["restitution"], o["friction"], reduced_mass(1.0, float(o["mass_ratio"]))])

    def pocket(self) -> Pocket:
        g = self.options["geometry"]
        return Pocket(g, bed_geometry.POCKET_DEPTH_D[g], bed_geometry.PIVOT_TAN[g])

    @classmethod
    def make_kernel(cls, friction_model, alpha_sampling, geometry, on_failure):
        fixed_tangent, stick = friction_constants(friction_model)
        geometric = alpha_sampling == "geometric"
        hexagonal = geometry == "hex"
        resample = on_failure == "resample"
        needs_range = not (geometric and hexagonal)   # a hex geometric draw needs no range

        def splash_rebound(bp, vx_in, vy, rng):
            """The splash bed's kernel (``beds/base.py``) for one variant; a grain not moving down
            (vy >= 0, which the hop drivers never hand over) deposits."""
            if not vy < 0.0:
                return False, vx_in, vy, math.nan, 0
            mirrored = vx_in < 0.0
            vx = -vx_in if mirrored else vx_in
            theta = math.atan2(-vy, abs(vx))
            mu, e, f = bp[MU], bp[E], bp[F]
            lo, hi = 0.0, 0.0
            if needs_range:
                lo, hi = reach(theta, hexagonal)
            ok, alpha = draw_alpha(theta, rng, lo, hi, needs_range, geometric, hexagonal)
            ux, uy = rebound_on(mu, e, f, fixed_tangent, stick, vx, vy, alpha)
            resampled = 0
            speed = math.hypot(vx, vy)
            rebounds = True
            if not continuous(ux, uy, speed):
                found = False
                if resample:
                    if not needs_range:
                        lo, hi = reach(theta, hexagonal)
                    found, lo, hi = continuous_hull(mu, e, f, fixed_tangent, stick, vx, vy, lo, hi, RANGE_GRID)
                if not found:
                    rebounds = False
                while rebounds and not continuous(ux, uy, speed):
                    if resampled == MAX_REDRAWS:
                        rebounds = False
                        break
                    ok, drawn = draw_alpha(theta, rng, lo, hi, True, geometric, hexagonal)
                    if not ok:
                        rebounds = False
                        break
                    alpha = drawn
                    ux, uy = rebound_on(mu, e, f, fixed_tangent, stick, vx, vy, alpha)
                    resampled += 1
            if mirrored:
                ux = -ux
                alpha = math.pi - alpha
            return rebounds, ux, uy, alpha, resampled

        return splash_rebound


# ---------------------------------------------------------------- analysis (saltation splash, DEM comparison)
@numba.njit(cache=True, error_model="numpy")
def _continuous_hull(mu, e, f, fixed_tangent, stick, vx, vy, lo, hi, n_grid):
    return continuous_hull(mu, e, f, fixed_tangent, stick, vx, vy, lo, hi, n_grid)


def impact_angle(v_impact) -> float:
    """Impact angle theta_in (rad, in (0, pi/2]) of a downward velocity (m/s), measured below
    the horizontal in the direction of travel."""
    vx, vy = (float(c) for c in v_impact)
    if not vy < 0.0:
        raise ValueError(f"impact velocity must point down (v_y < 0), got {v_impact!r}")
    return math.atan2(-vy, abs(vx))


def rebound_velocity(v_impact, alpha, e: float, f: float, mass_ratio: float = 500.0,
                     friction: str = "coulomb") -> np.ndarray:
    """Velocity (m/s) after hitting a resting bed grain at angle(s) ``alpha`` (rad).

    ``v_impact`` (2,) m/s; ``mass_ratio`` = m_bed / m_grain (``math.inf`` allowed).
    Returns shape (2,) for scalar ``alpha``, ``alpha.shape + (2,)`` otherwise.
    """
    v = np.asarray(v_impact, dtype=float)
    return v + impulse(reduced_mass(1.0, mass_ratio), v, alpha, e, f, friction)


def _unit_impact(v_impact_or_theta) -> np.ndarray:
    """A downstream impact velocity: the given one mirrored to x >= 0, or a unit-speed impact at
    the given angle (rad)."""
    if np.ndim(v_impact_or_theta) == 0:
        t = bed_geometry.check_theta(float(v_impact_or_theta))
        return np.array([math.cos(t), -math.sin(t)])
    v = np.asarray(v_impact_or_theta, dtype=float)
    return np.array([abs(v[0]), v[1]])


def continuous_range(v_impact, e: float, f: float, friction: str = "coulomb",
                     mass_ratio: float = 500.0, bed: str = "row", n_grid: int = 20001,
                     reach: tuple[float, float] | None = None) -> tuple[float, float] | None:
    """Reachable alphas (rad) whose rebound has both components positive, ``(lo, hi)``.

    ``v_impact``: an impact velocity (2,) m/s, or a scalar impact angle theta_in (rad,
    unit speed; the rebound scales with the speed, so only the direction matters).
    ``None`` if no reachable alpha gives a continuous rebound. Found as the kernel finds it
    (:func:`continuous_hull`), on ``n_grid`` angles over the reachable range; the hull of the
    admissible set is returned (it is one interval in every case we met). ``reach``: the
    reachable range if already known (rad), to save recomputing it.
    """
    v = _unit_impact(v_impact)
    lo, hi = reach if reach is not None else bed_geometry.alpha_range(impact_angle(v), bed)
    fixed_tangent, stick = friction_constants(friction)
    found, a_lo, a_hi = _continuous_hull(reduced_mass(1.0, mass_ratio), float(e), float(f), fixed_tangent, stick,
                                         float(v[0]), float(v[1]), float(lo), float(hi), int(n_grid))
    return (float(a_lo), float(a_hi)) if found else None


def alpha_quadrature(theta_in: float, bed: str = "row", sampling: str = "uniform",
                     limits: tuple[float, float] | None = None,
                     n: int = 4001) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (rad) and normalised weights for means over p(alpha | theta_in).

    ``sampling``: "uniform" on the reachable range or "geometric" (exact density; for "hex"
    an equal-weight deterministic ray-cast grid). ``limits`` truncates the distribution.
    """
    if sampling not in SAMPLINGS:
        raise ValueError(f"sampling must be one of {SAMPLINGS}, got {sampling!r}")
    if sampling == "geometric" and bed == "hex":
        a = bed_geometry.alpha_grid(theta_in, 40000, bed)
        if limits is not None:
            a = a[(a >= limits[0]) & (a <= limits[1])]
        return a, np.full(a.shape, 1.0 / a.size)
    lo, hi = limits if limits is not None else bed_geometry.alpha_range(theta_in, bed)
    a = np.linspace(lo, hi, n)
    w = np.ones(n) if sampling == "uniform" else bed_geometry.row_density(a, theta_in)
    w[[0, -1]] *= 0.5                    # trapezoid rule on the uniform grid
    return a, w / w.sum()


def rebound_statistics(theta_in: float, e: float, f: float, friction: str = "coulomb",
                       mass_ratio: float = 500.0, bed: str = "row", sampling: str = "uniform",
                       limits: tuple[float, float] | None = None) -> dict:
    """Mean and std of the rebound of a unit-speed impact at ``theta_in`` (rad) over alpha.

    Keys as the DEM comparison uses them: ``vx_ratio``, ``vy_ratio`` (rebound component /
    impact speed), ``speed_ratio`` (|v1| / |v0|), ``angle_deg`` (rebound angle above the
    horizontal, degrees), each ``{"mean", "std"}``.
    """
    a, w = alpha_quadrature(theta_in, bed, sampling, limits)
    v0 = np.array([math.cos(theta_in), -math.sin(theta_in)])
    v = rebound_velocity(v0, a, e, f, mass_ratio, friction)
    series = {"vx_ratio": v[:, 0], "vy_ratio": v[:, 1], "speed_ratio": np.hypot(v[:, 0], v[:, 1]),
              "angle_deg": np.degrees(np.arctan2(v[:, 1], v[:, 0]))}
    out = {}
    for key, x in series.items():
        mean = float(w @ x)
        out[key] = {"mean": mean, "std": float(math.sqrt(max(w @ (x - mean) ** 2, 0.0)))}
    return out
