"""Two-way coupling, lightweight: the moving grains' force on the flow, the fluid column's answer,
and the fixed point of grains and flow.

The grains' streamwise force per unit volume at height y (N/m^3, taken from the fluid):

    f_p(y) = n_m x (time fraction of a moving grain's centre at y, per m) x <F_x | y>

estimated from the sampled grains' recorded flights: each row's fluid force times its time
weight, binned into the column's cells, over the sampled grains' whole time (flights and rests),
times n_m. Its integral is n_m <F_x> (the drag integral), so with the momentum closure the
fluid stress left at the bed is the threshold stress exactly: tau_f(0) = tau - n_m <F_x> = tau_c,
and tau_f(y) = tau_total(y) - integral_y^H f_p.

The flow: ``fluid_column.FluidColumn`` from the log-law origin y0 to the surface H, mixing-length
closure with l = kappa y sqrt((H - y)/(H - y0)), no slip at y0 on a fully rough wall (the
turbulent flux alone, ``viscous_stress=False``: the roughness' form drag, not the viscous stress,
carries the stress to the bed, as in the case's rough log law; the clear-water column is then
that log law to 0.2 % above 0.5 D whatever kappa U* y0 / nu, where with the viscous stress it
was 0.4 of it at 0.6 D for 0.5 mm sand), driven by G = rho U*^2 / (H - y0) so that the total
stress at the bed is rho U*^2;
the grains' force enters as the column's explicit force density; with
``transport.solid_fraction`` also their volume fraction phi(y) = n_m x (time-averaged volume of a
flying grain at y: each sphere's slices over its height), which damps the mixing length (Li & Sawamoto 1995) and takes (1 - phi) of the
driving (else the grains' volume is neglected). The profile handed back to the grains is ``ColumnState.as_profile(y0)``.

Fixed point: iterate 0 is clear water; each iterate runs the ensemble (same seed: common random
numbers) in the current profile, closes n_m, forms f_p, under-relaxes its shape
(f <- w f_new + (1 - w) f, scaled to the integral of f_new: the closure's grain stress, so
that with the momentum closure tau_f(0) = tau_c at every iterate after the first) and solves
the column again. It ends when U(y) (largest change over
the largest velocity) and n_m change by less than the tolerance between successive iterates.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import IntegrationError
from ..fluid_column import ColumnForcing, ColumnGrid, FluidColumn, ColumnState
from .closures import NoBalance


def scene_column(scene, cells: int) -> FluidColumn:
    """The fluid column of a scene (module docstring): cells graded from y0/10 at the bed (the
    clear-water column then meets the log law within 0.2 % where viscosity is negligible)."""
    fl, fluid = scene.flow, scene.fluid
    y0, depth = fl["y0"], fl["depth"]
    first = min(0.1 * y0, 0.5 * (depth - y0) / cells)
    grid = ColumnGrid.graded(y0, depth, cells, first)
    body = fluid["density"] * fl["ustar"] ** 2 / (depth - y0)
    return FluidColumn(grid, fluid["density"], fluid["viscosity"], body, "mixing_length", kappa=fl["kappa"],
                       bed_offset_m=y0, free_surface_factor=True, viscous_stress=False)


def _per_cell(grid: ColumnGrid, samples, column: int, sampled_time_s: float, n_m: float) -> np.ndarray:
    """n_m x (sum per cell of the samples' entry ``column``) / sampled time / cell width."""
    f = np.zeros(grid.cells)
    if n_m == 0.0 or not samples:
        return f
    y = np.concatenate([s[0] for s in samples])
    w = np.concatenate([s[column] for s in samples])
    cell = np.clip(np.searchsorted(grid.faces, y, side="right") - 1, 0, grid.cells - 1)
    return n_m * np.bincount(cell, weights=w, minlength=grid.cells) / sampled_time_s / grid.widths


def force_density(grid: ColumnGrid, samples, sampled_time_s: float, n_m: float) -> np.ndarray:
    """f_p per cell (N/m^3) from the sampled rows: ``samples`` a list of (heights y in m, force x
    time weight in N s, ...), ``sampled_time_s`` the sampled grains' whole time, ``n_m`` per m^2."""
    return _per_cell(grid, samples, 1, sampled_time_s, n_m)


def sphere_slab_volume(centres_m: np.ndarray, radius_m: float, faces_m: np.ndarray) -> np.ndarray:
    """Volume (m^3) of a sphere of ``radius_m`` centred at each height in each slab between
    successive ``faces_m``: pi [R^2 s - s^3/3] between the slab's bounds clipped to [-R, R],
    s = z - y. Shape (centres, slabs)."""
    s = np.clip(faces_m[None, :] - centres_m[:, None], -radius_m, radius_m)
    primitive = np.pi * (radius_m**2 * s - s**3 / 3.0)
    return np.diff(primitive, axis=1)


def solid_fraction(grid: ColumnGrid, samples, sampled_time_s: float, n_m: float, diameter_m: float) -> np.ndarray:
    """phi per cell: n_m x the time-averaged volume of a moving grain in the cell over the cell's
    width, from the sampled rows (y in m, ..., time weight in s), each grain's volume spread over
    its height (sphere slices, so cells thinner than D are not credited a whole grain); flights
    only (a resting grain is part of the bed). The part of a grain below the bottom face (the
    log-law origin) is in no cell. NoBalance where phi reaches 1."""
    phi = np.zeros(grid.cells)
    if n_m == 0.0 or not samples:
        return phi
    y = np.concatenate([s[0] for s in samples])
    w = np.concatenate([s[2] for s in samples])
    for start in range(0, y.size, 4096):   # blocks of rows: a bounded (rows x cells) array
        phi += w[start:start + 4096] @ sphere_slab_volume(y[start:start + 4096], 0.5 * diameter_m, grid.faces)
    phi *= n_m / sampled_time_s / grid.widths
    if phi.max() >= 1.0:
        raise NoBalance(f"the moving grains' volume fraction reaches {phi.max():.3g} in a cell of the column: "
                        "more moving grains than fit in the saltation layer")
    return phi


def forcing_of(grid: ColumnGrid, f_p: np.ndarray, phi: np.ndarray | None = None) -> ColumnForcing:
    """The column forcing of an explicit grain force density (N/m^3 per cell) and, if given, the
    grains' volume fraction per cell (else none)."""
    zeros = np.zeros(grid.cells)
    return ColumnForcing(zeros if phi is None else np.asarray(phi, float), zeros, zeros, np.asarray(f_p, float))


@dataclass
class Iterate:
    """One iterate: the profile the ensemble ran in (cell centres y in m, U in m/s), the grains'
    force handed to the next column solve, the stresses of that profile's column state at the
    faces (Pa), the point's numbers (``evaluate``'s dict) and the residuals against the previous
    iterate (None for the first)."""

    y_m: np.ndarray
    u_m_s: np.ndarray
    fluid_stress_Pa: np.ndarray
    grain_stress_Pa: np.ndarray
    point: dict
    residual_u: float | None = None
    residual_n: float | None = None
    solid_fraction: np.ndarray | None = None   # phi per cell of that column state (None: not passed)

    def as_dict(self) -> dict:
        out = {"y_m": self.y_m.tolist(), "u_m_s": self.u_m_s.tolist(),
               "fluid_stress_Pa": self.fluid_stress_Pa.tolist(), "grain_stress_Pa": self.grain_stress_Pa.tolist(),
               "point": self.point, "residual_u": self.residual_u, "residual_n": self.residual_n}
        if self.solid_fraction is not None:
            out["solid_fraction"] = self.solid_fraction.tolist()
        return out


@dataclass
class FixedPoint:
    """The iterates of a coupled point and whether they converged."""

    iterates: list = field(default_factory=list)
    converged: bool = False
    faces_m: np.ndarray | None = None
    stopped: str | None = None      # why the iterates ended with no transport (grains at rest for good)

    @property
    def residual(self) -> float:
        last = self.iterates[-1]
        return max(last.residual_u or 0.0, last.residual_n or 0.0) if len(self.iterates) > 1 else math.inf


def relative_change(new: float, old: float) -> float:
    """|new - old| / |new| (0 when both are 0)."""
    if new == old:
        return 0.0
    return abs(new - old) / max(abs(new), abs(old))


def fixed_point(scene, cells: int, evaluate, max_iterations: int, tolerance: float, relaxation: float,
                grain_diameter_m: float | None = None) -> FixedPoint:
    """Iterate grains and flow to a fixed point (module docstring). ``evaluate(profile)`` runs the
    ensemble in a profile and returns (point dict with ``n_m`` {value, se}, samples, sampled time
    in s); its IntegrationError is raised again naming the iterate. With ``grain_diameter_m`` the
    column also gets the moving grains' volume fraction (``solid_fraction``, relaxed like the
    force); None: momentum only. Raises IntegrationError
    (exit 3) naming iterations, residual and what to change if the iterates have not converged
    after ``max_iterations``, and NoBalance where the grains' stress reaches the bed stress."""
    column = scene_column(scene, cells)
    grid = column.grid
    state: ColumnState = column.steady(ColumnForcing.clear_water(grid))
    result = FixedPoint(faces_m=grid.faces.copy())
    f_in, phi_in = np.zeros(grid.cells), np.zeros(grid.cells)
    for k in range(max_iterations):
        try:
            point, samples, sampled_time = evaluate(state.as_profile(scene.flow["y0"]))
        except IntegrationError as exc:
            raise type(exc)(f"iterate {k} of the coupling: {exc}") from None
        n_m = point["n_m"]["value"]
        it = Iterate(grid.centres.copy(), np.array(state.u), np.array(state.fluid_stress),
                     np.array(state.grain_stress), point,
                     solid_fraction=None if grain_diameter_m is None else phi_in.copy())
        if result.iterates:
            prev = result.iterates[-1]
            it.residual_u = float(np.max(np.abs(it.u_m_s - prev.u_m_s)) / np.max(np.abs(it.u_m_s)))
            it.residual_n = relative_change(n_m, prev.point["n_m"]["value"])
        result.iterates.append(it)
        if point.get("reason"):   # the grains stopped moving in this flow: no fixed point with transport
            result.stopped = f"iterate {k}: {point['reason']}"
            return result
        if k > 0 and max(it.residual_u, it.residual_n) < tolerance:
            result.converged = True
            return result
        f_new = force_density(grid, samples, sampled_time, n_m)
        bed_stress = column.body_force * (grid.surface - grid.bottom)
        if np.sum(f_new * grid.widths) >= bed_stress:
            raise NoBalance(f"iterate {k} of the coupling: the grains' stress n_m <F_x> = "
                            f"{np.sum(f_new * grid.widths):.4g} Pa is at or above the bed shear stress "
                            f"{bed_stress:.4g} Pa: the closure gives more moving grains than the flow can carry, "
                            "no steady coupled flow")
        f_in = relaxation * f_new + (1.0 - relaxation) * f_in
        total_new, total_in = np.sum(f_new * grid.widths), np.sum(f_in * grid.widths)
        if total_in > 0.0:
            f_in *= total_new / total_in   # the relaxed shape carries the closure's grain stress
        phi = None
        if grain_diameter_m is not None:
            phi_in = relaxation * solid_fraction(grid, samples, sampled_time, n_m, grain_diameter_m) \
                + (1.0 - relaxation) * phi_in
            phi = phi_in
        state = column.steady(forcing_of(grid, f_in, phi), start=state)
    raise IntegrationError(f"transport coupling: not converged after {max_iterations} iterations (residual "
                           f"{result.residual:.3g} in U(y) and n_m, tolerance {tolerance:.3g}): raise "
                           "transport.max_iterations, lower transport.relaxation, or raise transport.grains and "
                           "transport.hops (the ensemble's noise sets how far the iterates can settle)")
