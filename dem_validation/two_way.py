"""Two-way coupled bedload: the mobile bed (``mobile_bed``) in LIGGGHTS and the 1-D fluid column
(``lagrangian_model.fluid_column``), exchanging momentum every coupling interval (SI).

After Maurin et al. (2015) (YADE's HydroForceEngine with a 1-D mixing-length fluid). Every
``dem.coupling.interval``:

1. gather the grains' positions and velocities;
2. split each grain's volume among the column's cells (``slab_average``): phi(z), the grains'
   drag coefficient beta(z) = sum K_i w_ic / (A dz) and drag-weighted velocity u_p(z), with
   K_i from the case's C_D(Re) law (Dallavalle) at the grain's slip and hindered by the grain's
   surrounding phi (``dem.coupling.hindrance``; Richardson-Zaki (1 - phi)^-3.1);
3. advance the column one backward-Euler step of the interval under that forcing (the drag
   implicit in U, the grains frozen);
4. scatter each grain's u_f (the volume-share mean of the new U over its cells) and K into the
   per-atom fluid fix: LIGGGHTS applies K (u_f - v) with the current v at every DEM step.

With ``dem.coupling.fluctuations = "random_walk"`` (``random_walk.py``, after Maurin et al. 2015)
each mobile grain above the bed surface carries a turbulent fluid velocity fluctuation u' drawn
from the column's Reynolds stress and held an eddy lifetime: step 2 evaluates K at the slip
u_f + u' - v, the column's sink uses the grains' velocity less u'_x (so that beta (U - u_p) per
cell is the streamwise drag the grains get, and the box's momentum balance still closes), and
step 4 writes u_f + u' (all three components) into LIGGGHTS. The draws advance at the start of
each interval, from the column state of the interval before.

The fixed bottom grains take part in phi and beta (u_p = 0): they are the fluid's roughness. The
grains carry their full weight along the slope and their submerged weight normal to it
(``fluid_forcing.hydrostatic_gravity_command``); the fluid is driven by rho g sin(slope).

Stability and accuracy: K dt/m per DEM step is held below ``fluid_forcing.MAX_RELAXATION``
(key ``dem.dt_fraction``) and the coupling interval below ``MAX_COUPLING`` of the drag
response time m/K of the fastest-relaxing grain (key ``dem.coupling.interval``): u_f and K are
frozen over an interval, so the interval must be short beside the time the drag needs to change
the slip.

Outputs over the steady window (t >= ``dem.bed.average_from``): Q*(t) = q_s / sqrt((s-1) g D^3),
q_s = sum V v_x / A (m^2/s), its mean and block-averaged standard error; the profiles phi(z),
<u_p>(z) (volume mean), U_f(z), the fluid shear stress tau_f(z) = rho (1 - phi)(nu + nu_t) dU/dz
and the grain stress tau_p(z) = integral from z to the surface of the drag on the mobile grains
plus their weight along the slope (the mobile grains' momentum balance); the bed surface z_s
(phi falls to ``SURFACE_PHI``), three Shields numbers X / ((rho_s - rho) g D): ``shields`` with
X = (tau_f + tau_p)(z_s) (the mixture's stress), ``shields_fluid`` with X = tau_f(z_s) and
``shields_depth`` with X = rho g sin(slope) integral_{z_s}^H (1 - phi) dz (the fluid's weight above
the bed, the rho g h S that flume laws such as Meyer-Peter & Mueller's are fitted with), and
``shields_fluid_max`` with X = max_z tau_f (the definition of YADE's bedload example); and
the momentum balance of the whole box: driving = d(momentum)/dt + the fluid's stress on the fixed
bottom (tau_f at the bottom face plus the drag on the fixed grains) + the contact force the mobile
grains put on the fixed grains (LIGGGHTS ``fix freeze``), per unit bed area; the hops of the mobile grains over
the window (``bed_hops``: length, height, duration and speed over U* = sqrt(rho g h S / rho), the
friction velocity of ``shields_depth``); the grains at the end (``final_grains``); and the wall time
of the transport (``timing_s``): in LIGGGHTS (its runs and the transfers) and in the coupling (the rest);
``fluctuations``: the model and, for the random walk, its draws and their mean moments over u*^2.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from lagrangian_model.errors import RunError
from lagrangian_model.fluid_column import ColumnForcing, ColumnGrid, FluidColumn

from . import bed_hops, fluid_forcing, mobile_bed, random_walk, saltation, slab_average
from .config import saltation_design_speed

MAX_COUPLING = 0.1       # coupling interval times the largest K/m
SURFACE_PHI = 0.3        # the bed surface: the highest height where phi reaches this (about half the packing)
BLOCKS = 8               # blocks of the block-averaged error of Q*
STEADY_ITERATIONS = 4    # steady column and K re-evaluated this often for the fluid's start


def design_speed(bed) -> float:
    """Impact speed (m/s) the DEM step is set for, from the friction velocity sqrt(g H sin(slope))."""
    return saltation_design_speed(math.sqrt(bed.gravity * bed.depth * max(math.sin(bed.slope), 0.0)))


def drag_model(bed) -> fluid_forcing.DragModel:
    """The case's C_D(Re) law with the coupling's hindrance."""
    return fluid_forcing.DragModel(bed.drag_law, bed.diameter, bed.fluid_density, bed.viscosity, bed.hindrance,
                                   bed.hindrance_exponent)


def check_coupling(drag_coefficient, mass: float, interval: float) -> None:
    """RunError naming ``dem.coupling.interval`` when interval K/m exceeds MAX_COUPLING."""
    worst = float(np.max(drag_coefficient, initial=0.0)) * interval / mass
    if worst > MAX_COUPLING:
        raise RunError(f"dem.coupling.interval: {interval:.3g} s is {worst:.3g} drag response times m/K of the "
                       f"fastest-relaxing grain (> {MAX_COUPLING:g}: u_f and K are frozen over an interval); "
                       f"lower dem.coupling.interval below {MAX_COUPLING * interval / worst:.3g} s")


def bed_surface(faces, phi) -> float:
    """z_s (m): the highest height where phi(z) reaches SURFACE_PHI, linear between the cell centres."""
    centres = 0.5 * (faces[1:] + faces[:-1])
    above = np.flatnonzero(phi >= SURFACE_PHI)
    if above.size == 0:
        raise RunError(f"no bed: phi(z) stays below {SURFACE_PHI:g} everywhere")
    k = int(above[-1])
    if k + 1 == phi.size:
        return float(faces[-1])
    return float(np.interp(SURFACE_PHI, [phi[k + 1], phi[k]], [centres[k + 1], centres[k]]))


def block_mean(series, blocks: int = BLOCKS) -> tuple[float, float, list]:
    """(mean, standard error, the block means) of a correlated series from the scatter of
    ``blocks`` block means."""
    series = np.asarray(series, dtype=float)
    n = series.size // blocks
    if n < 1:
        raise RunError(f"the steady window holds {series.size} samples, fewer than {blocks} blocks: "
                       "raise dem.bed.duration or lower dem.bed.average_from")
    means = series[: n * blocks].reshape(blocks, n).mean(axis=1)
    return float(series.mean()), float(means.std(ddof=1) / math.sqrt(blocks)), means.tolist()


class Coupling:
    """The exchange of one coupling interval (module docstring, steps 2-4) and its bookkeeping."""

    def __init__(self, bed, types, grid: ColumnGrid, area: float):
        self.bed, self.grid, self.area = bed, grid, area
        self.mobile = types == mobile_bed.MOBILE
        self.drag = drag_model(bed)
        self.mass = bed.density * bed.grain_volume
        self.lift = fluid_forcing.lift_factor(bed.lift_coefficient, bed.fluid_density, bed.diameter)
        self.walk = (random_walk.RandomWalk(len(types), bed.seed) if bed.fluctuations == "random_walk" else None)
        self._still = np.zeros((len(types), 3))   # the fluctuations without the random walk

    def forcing(self, x, v, u, turbulence=None, t: float = 0.0) -> tuple[ColumnForcing, np.ndarray, np.ndarray]:
        """(the column's forcing, each grain's K in kg/s, the slab shares) for grains at ``x``
        with velocities ``v`` (ID order) in the fluid velocity ``u`` (per cell). With the random
        walk and a column state ``turbulence`` (its Reynolds stress), the grains' fluctuations
        advance to time ``t`` (s) first; without ``turbulence`` they stay as they are (zero
        before the first interval)."""
        v = np.where(self.mobile[:, None], v, 0.0)
        w = slab_average.SlabShares(x[:, 2], self.bed.diameter, self.grid.faces)
        widths = self.grid.widths
        phi = w.solid_fraction(self.bed.grain_volume, self.area, widths)
        slip = v.copy()
        slip[:, 0] -= w.at_grains(u)
        if self.walk is not None and turbulence is not None:
            above = self.mobile & (x[:, 2] > bed_surface(self.grid.faces, phi))
            self.walk.update(t, x[:, 2], above, turbulence)
        # the grain's drag is K (u_f + u' - v): the fluid loses beta (U - (v - u'_x)) per cell
        u_prime = self.fluctuation()
        slip -= u_prime
        seen = v[:, 0] - u_prime[:, 0]
        k = self.drag.coefficient(np.linalg.norm(slip, axis=1), w.at_grains(phi))
        beta = w.drag_coefficient(k, self.area, widths)
        u_p = w.weighted_mean(seen, k)
        return ColumnForcing(phi, beta, u_p, np.zeros_like(phi)), k, w

    def fluctuation(self) -> np.ndarray:
        """The grains' fluid velocity fluctuations (n, 3), m/s (zeros without the random walk)."""
        return self._still if self.walk is None else self.walk.velocity

    def values(self, state, x, k, w) -> np.ndarray:
        """The per-atom fluid values for LIGGGHTS: u_f over the grain's cells plus the grain's
        fluctuation u', K, and U at z +- D/2 for lift."""
        out = np.zeros((len(x), len(fluid_forcing.COLUMNS)))
        out[:, fluid_forcing.UX] = w.at_grains(state.u)
        out[:, fluid_forcing.UX:fluid_forcing.UZ + 1] += self.fluctuation()
        out[:, fluid_forcing.K] = k
        if self.lift:
            r = 0.5 * self.bed.diameter
            out[:, fluid_forcing.U_TOP] = state.velocity_at(x[:, 2] + r)
            out[:, fluid_forcing.U_BOTTOM] = state.velocity_at(x[:, 2] - r)
        return out


def run(cfg, bed, workdir: Path) -> dict:
    """Settle the bed, drive it with the coupled fluid for ``bed.duration`` s; the outputs of
    the module docstring as a JSON-able dict (SI; Q* dimensionless)."""
    workdir = Path(workdir)
    d, g = bed.diameter, bed.gravity
    dt = mobile_bed.time_step(cfg, design_speed(bed))
    every = max(1, int(round(bed.coupling_interval / dt)))
    interval = every * dt
    intervals = int(math.ceil(bed.duration / interval))
    length, width = mobile_bed.box_size(bed)
    area = length * width
    mass = bed.density * bed.grain_volume
    t0 = time.perf_counter()
    lmp, types = mobile_bed.open_settled(cfg, bed, workdir, dt)
    with lmp:
        x = lmp.gather("x")
        probe = ColumnGrid.uniform(0.0, float(x[:, 2].max()) + d, max(2, int(math.ceil((x[:, 2].max() + d)
                                                                                         / (bed.cell_size * d)))))
        z_s0 = bed_surface(probe.faces, slab_average.SlabShares(x[:, 2], d, probe.faces).solid_fraction(
            bed.grain_volume, area, probe.widths))
        surface = z_s0 + bed.depth
        grid = ColumnGrid.uniform(0.0, surface, max(2, int(math.ceil(surface / (bed.cell_size * d)))))
        rho, s = bed.fluid_density, bed.density_ratio
        column = FluidColumn(grid, rho, bed.viscosity, rho * g * math.sin(bed.slope), "mixing_length")
        coupling = Coupling(bed, types, grid, area)
        v = lmp.gather("v")
        state = column.at_rest()
        for _ in range(STEADY_ITERATIONS):   # the fluid starts steady over the resting bed
            forcing, k, w = coupling.forcing(x, v, state.u)
            state = column.steady(forcing, start=state if state.iterations else None)
        n_mobile = int(coupling.mobile.sum())
        lmp.commands(["reset_timestep 0",
                      fluid_forcing.hydrostatic_gravity_command("grains", g, bed.density, rho, bed.slope)]
                     + fluid_forcing.forcing_commands("grains", coupling.lift)
                     + [f"fix bottom_force all ave/time 1 {every} {every} f_fixed_bottom[1]",
                        "variable bottom_fx equal f_bottom_force"])
        lmp.run(0, True)
        lmp.commands(bed_hops.contact_commands(every))
        lmp.run(0, True)
        series = {"t": [], "q_star": []}
        sums = {name: 0.0 for name in ("phi", "phi_mobile", "u_p", "u_f", "tau_f", "tau_p", "drive", "tau_f_bottom",
                                       "tau_p_bottom", "momentum")}
        samples = 0
        q_scale = math.sqrt((s - 1.0) * g * d**3)
        weight_along = bed.density * g * math.sin(bed.slope)
        tracker = bed_hops.HopTracker(coupling.mobile, d, length, width, interval)
        dem_time, t_loop = 0.0, time.perf_counter()
        for n in range(intervals):
            forcing, k, w = coupling.forcing(x, v, state.u, state, n * interval)
            check_coupling(k[coupling.mobile], mass, interval)
            fluid_forcing.check_relaxation(k[coupling.mobile], mass, dt)
            old = state
            state = column.advance(state, forcing, interval)
            values = coupling.values(state, x, k, w)
            t_dem = time.perf_counter()
            _, _, x_new, v_new, bottom_fx, contacts = lmp.batch([
                ("scatter_fix", (fluid_forcing.FLUID_FIX, len(fluid_forcing.COLUMNS), values)),
                ("run", (every,)), ("gather", ("x",)), ("gather", ("v",)), ("extract_variable", ("bottom_fx",)),
                ("gather_fix", (bed_hops.CONTACT_FIX, 0))])
            dem_time += time.perf_counter() - t_dem
            t = (n + 1) * interval
            q = float(bed.grain_volume * v_new[coupling.mobile, 0].sum() / area)
            series["t"].append(t)
            series["q_star"].append(q / q_scale)
            if t > bed.average_from + 0.5 * interval:
                wm = w.subset(coupling.mobile)
                phi_m = wm.solid_fraction(bed.grain_volume, area, grid.widths)
                km = k[coupling.mobile]
                u_prime = coupling.fluctuation()[coupling.mobile, 0, None]
                slip_m = state.u[wm.cells] - v[coupling.mobile, 0, None] + u_prime
                drag_m = wm.band_sum(km[:, None] * wm.weights * slip_m)
                per_cell = drag_m / area + phi_m * weight_along * grid.widths   # Pa per cell
                tau_p = np.concatenate([np.cumsum(per_cell[::-1])[::-1], [0.0]])
                fixed_drag = float((k[~coupling.mobile] * values[~coupling.mobile, fluid_forcing.UX]).sum())
                sums["phi"] += forcing.solid_fraction
                sums["phi_mobile"] += phi_m
                sums["u_p"] += wm.weighted_mean(v[coupling.mobile, 0], np.ones(n_mobile))
                sums["u_f"] += state.u
                sums["tau_f"] += state.fluid_stress
                sums["tau_p"] += tau_p
                sums["drive"] += (rho * g * math.sin(bed.slope) * float(((1.0 - forcing.solid_fraction)
                                                                        * grid.widths).sum())
                                  + n_mobile * mass * g * math.sin(bed.slope) / area)
                sums["tau_f_bottom"] += float(state.fluid_stress[0]) + fixed_drag / area
                sums["tau_p_bottom"] += float(bottom_fx) / area
                sums["momentum"] += (float((rho * (1.0 - forcing.solid_fraction) * (state.u - old.u)
                                            * grid.widths).sum())
                                     + mass * float((v_new[coupling.mobile, 0] - v[coupling.mobile, 0]).sum()) / area)
                samples += 1
                tracker.sample(n, x_new, contacts > 0.0)
            x, v = x_new, v_new
        loop_time = time.perf_counter() - t_loop
        lost = int(lmp.natoms)
    wall = time.perf_counter() - t0
    if lost != len(types):
        raise RunError(f"liggghts lost {len(types) - lost} of {len(types)} grains: they left the box; "
                       f"log: {workdir / 'bed.screen'}")
    mean = {name: value / samples for name, value in sums.items()}
    window = samples * interval
    steady = np.asarray(series["q_star"])[-samples:]
    q_mean, q_err, q_blocks = block_mean(steady)
    z_s = bed_surface(grid.faces, mean["phi"])
    tau_f_s = float(np.interp(z_s, grid.faces, mean["tau_f"]))
    tau_p_s = float(np.interp(z_s, grid.faces, mean["tau_p"]))
    shields_scale = (bed.density - rho) * g * d
    fluid_above = np.concatenate([np.cumsum(((1.0 - mean["phi"]) * grid.widths)[::-1])[::-1], [0.0]])
    tau_depth = rho * g * math.sin(bed.slope) * float(np.interp(z_s, grid.faces, fluid_above))
    rate = mean["momentum"] / interval     # Pa: d(momentum per area)/dt, mean over the window
    ustar = math.sqrt(tau_depth / rho)
    hops = saltation.statistics(saltation.SaltationRun(tracker.hops(z_s), z_s, dt, intervals * every, wall,
                                                       str(workdir)), d, ustar)
    return {
        "diameter_m": d, "dt_s": dt, "coupling_steps": every, "coupling_interval_s": interval,
        "steps": intervals * every,
        "grains": {"mobile": n_mobile, "fixed": int(len(types) - n_mobile), "lost": len(types) - lost},
        "box_m": [length, width, surface], "bed_surface_m": z_s, "bed_surface_start_m": z_s0,
        "series": series, "window_s": window, "wall_time_s": wall,
        "timing_s": {"transport": loop_time, "liggghts": dem_time, "coupling": loop_time - dem_time},
        "q_star": {"mean": q_mean, "error": q_err, "blocks": BLOCKS, "block_means": q_blocks},
        "shields": (tau_f_s + tau_p_s) / shields_scale, "shields_fluid": tau_f_s / shields_scale,
        "shields_depth": tau_depth / shields_scale,
        "shields_fluid_max": float(mean["tau_f"].max()) / shields_scale,
        "profiles": {"z_cells_m": grid.centres.tolist(), "z_faces_m": grid.faces.tolist(),
                     "phi": mean["phi"].tolist(), "phi_mobile": mean["phi_mobile"].tolist(),
                     "u_p_m_s": mean["u_p"].tolist(), "u_f_m_s": mean["u_f"].tolist(),
                     "tau_f_pa": mean["tau_f"].tolist(), "tau_p_pa": mean["tau_p"].tolist()},
        "hops": {**hops, "ustar_m_s": ustar, "flights": len(tracker.flights)},
        "final_grains": {"x_m": x.tolist(), "v_m_s": v.tolist(), "type": types.tolist(), "radius_m": 0.5 * d},
        "fluctuations": {"model": bed.fluctuations,
                         **(coupling.walk.summary() if coupling.walk is not None else {})},
        "balance_pa": {"driving": mean["drive"], "momentum_rate": rate, "tau_f_bottom": mean["tau_f_bottom"],
                       "tau_p_bottom": mean["tau_p_bottom"],
                       "residual": mean["drive"] - rate - mean["tau_f_bottom"] - mean["tau_p_bottom"]},
    }
