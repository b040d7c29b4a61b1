"""Turbulence closures of the fluid column (``fluid_column.py``), a registry by name, each with
its options and its compiled solve.

Every closure solves the discrete streamwise momentum balance of the column (finite volume,
cell-centred; see ``fluid_column.py`` for the equation and the grid), for one backward-Euler
step (``inv_dt`` = 1/dt) or for the steady state (``inv_dt`` = 0), from a start ``u``:

- ``laminar``: no eddy viscosity (nu_t = 0); for tests and creeping flows.
- ``mixing_length``: Prandtl's nu_t = l_m^2 |dU/dz| at the faces, with Li & Sawamoto's (1995)
  damping inside a granular bed, as used by Revil-Baudard & Chauchat (2013) and Maurin et al.
  (2015): l_m(z) = kappa [ d + integral_{z_bottom}^z (phi_max - phi)/phi_max dz' ], with
  d = ``bed_offset_m`` the height of the bottom face above the plane where l_m vanishes
  (0: the bottom face; y0 for a rigid bed whose no-slip face sits at the log-law origin), and
  optionally the free-surface factor sqrt((H - z)/(H - z_b)) (z_b = z_bottom - d, H the
  surface), with which clear water under the linear total stress follows the log law
  U*/kappa ln((z - z_b)/d) exactly (Nezu & Rodi 1986 use the same factor). Newton's method on
  the velocity (the flux a (nu + l^2 |g|) g of the face gradient g is C^1, its derivative
  a (nu + 2 l^2 |g|) > 0), with a backtracking line search. ``viscous_stress = false`` leaves
  the molecular viscosity out of the flux: the fully rough wall, where the roughness elements'
  form drag carries the stress to the wall and the velocity follows the rough log law whatever
  U* y0 / nu (with no slip at y0 and the viscous stress kept, a wall with kappa U* y0 below nu
  is smooth-like and slower near the bed than that law). Needs ``bed_offset_m`` > 0.
- ``k_omega``: Wilcox's k-omega as OpenFOAM v1912's ``kOmega`` (coefficients of Wilcox 1998:
  beta* = 0.09, beta = 0.072, gamma = 0.52, sigma_k = sigma_omega = 0.5; nu_t = k/omega, no
  limiter), resolved to a rough wall with Wilcox's (1988) boundary value
  omega_w = U*^2 S_R / nu, S_R = (50/k_s+)^2 for k_s+ < 25 and 100/k_s+ above (the form the
  repository's OpenFOAM k-omega cases use), k = 0 at the wall, zero gradients at the surface.
  Discretised as OpenFOAM does it (Gauss linear gradients for the production at the cell
  centres, nu_t interpolated linearly to the faces, nu_t = 0 at the wall face), so that the
  column and boundaryFoam solve the same discrete equations. Clear water only. Segregated
  Picard iteration: U with nu_t frozen, then omega (its sink Newton-linearised) and k (sink
  implicit, production lagged), each an M-matrix solve that keeps k >= 0 and omega > 0.

Each kernel returns a status: 0 converged (largest cell residual, relative to the sum of the
magnitudes of the terms of that cell's balance, at most ``tolerance``), 1 not converged
within ``max_iterations``, 2 a non-finite value.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .errors import InputError
from .options import Options, nearest, number, validated

TINY = 1e-300
CONVERGED, NOT_CONVERGED, NOT_FINITE = 0, 1, 2
LINE_SEARCH_HALVINGS = 40


@numba.njit(cache=True, error_model="numpy")
def solve_tridiagonal(lower, diag, upper, rhs):
    """x of the tridiagonal system lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i]
    (Thomas algorithm; lower[0] and upper[-1] are ignored). Stable for the diagonally dominant
    M-matrices of the column."""
    n = diag.size
    c = np.empty(n)
    x = np.empty(n)
    beta = diag[0]
    x[0] = rhs[0] / beta
    for i in range(1, n):
        c[i - 1] = upper[i - 1] / beta
        beta = diag[i] - lower[i] * c[i - 1]
        x[i] = (rhs[i] - lower[i] * x[i - 1]) / beta
    for i in range(n - 2, -1, -1):
        x[i] -= c[i] * x[i + 1]
    return x


@numba.njit(cache=True, error_model="numpy")
def face_gradients(u, invd):
    """dU/dz (1/s) at the faces: no slip (U = 0) at the bottom face, 0 at the top face."""
    n = u.size
    g = np.zeros(n + 1)
    g[0] = u[0] * invd[0]
    for f in range(1, n):
        g[f] = (u[f] - u[f - 1]) * invd[f]
    return g


@numba.njit(cache=True, error_model="numpy")
def momentum_residual(u, flux, u_old, inv_dt, mass, source, sink):
    """(residual, largest relative cell residual) of the momentum balance per unit area (Pa) of
    every cell: flux[i+1] - flux[i] + source - sink u - mass (u - u_old)/dt."""
    n = u.size
    r = np.empty(n)
    worst = 0.0
    for i in range(n):
        inertia = mass[i] * inv_dt
        r[i] = flux[i + 1] - flux[i] + source[i] - sink[i] * u[i] - inertia * (u[i] - u_old[i])
        scale = (abs(flux[i + 1]) + abs(flux[i]) + abs(source[i]) + sink[i] * abs(u[i])
                 + inertia * (abs(u[i]) + abs(u_old[i])))
        rel = abs(r[i]) / (scale + TINY)
        if not rel <= worst:       # also catches NaN
            worst = rel
    return r, worst


@numba.njit(cache=True, error_model="numpy")
def assemble(widths, lam, phi, beta, u_p, f_explicit, density, body_force):
    """Coefficients of the momentum balance per unit bed area: (a_face = rho (1 - phi) at the
    faces, kg/m^3; mass = rho (1 - phi) width, kg/m^2; source = width [(1 - phi) G - f_explicit
    + beta u_p], Pa; sink = width beta, kg m^-2 s^-1). phi is interpolated linearly to the inner
    faces; the bottom and top faces take their cell's value."""
    n = widths.size
    a_face = np.empty(n + 1)
    a_face[0] = density * (1.0 - phi[0])
    for f in range(1, n):
        a_face[f] = density * (1.0 - (lam[f] * phi[f - 1] + (1.0 - lam[f]) * phi[f]))
    a_face[n] = density * (1.0 - phi[n - 1])
    mass = density * (1.0 - phi) * widths
    source = widths * ((1.0 - phi) * body_force - f_explicit + beta * u_p)
    return a_face, mass, source, widths * beta


@numba.njit(cache=True, error_model="numpy")
def stresses(u, invd, a_face, nu, nu_t, widths, f_explicit, beta, u_p):
    """(fluid stress rho (1 - phi)(nu + nu_t) dU/dz, grain stress: the grains' drag summed from
    the face to the surface) at the faces, Pa."""
    n = u.size
    fluid = a_face * (nu + nu_t) * face_gradients(u, invd)
    grain = np.zeros(n + 1)
    for i in range(n - 1, -1, -1):
        grain[i] = grain[i + 1] + widths[i] * (f_explicit[i] + beta[i] * (u[i] - u_p[i]))
    return fluid, grain


@numba.njit(cache=True, error_model="numpy")
def _mixing_length_flux(u, invd, a_face, l2, nu):
    g = face_gradients(u, invd)
    flux = np.empty(g.size)
    for f in range(g.size):
        flux[f] = a_face[f] * (nu + l2[f] * abs(g[f])) * g[f]
    return g, flux


@numba.njit(cache=True, error_model="numpy")
def _iteration_status(finite, worst, tolerance, iterations, max_iterations):
    """How a Newton iteration stops: NOT_FINITE, CONVERGED (residual ``worst`` <= ``tolerance``),
    NOT_CONVERGED (``max_iterations`` reached), or -1 to go on."""
    if not finite:
        return NOT_FINITE
    if worst <= tolerance:
        return CONVERGED
    if iterations >= max_iterations:
        return NOT_CONVERGED
    return -1


@numba.njit(cache=True, error_model="numpy")
def mixing_length_solve(u, u_old, inv_dt, invd, a_face, l2, nu, mass, source, sink, tolerance, max_iterations):
    """Newton iteration with backtracking on the momentum balance with nu_t = l2 |dU/dz| at the
    faces (l2: squared mixing length, m^2, 0 at the top face). Returns (u, nu_t at the faces,
    iterations, residual, status)."""
    n = u.size
    u = u.copy()
    g, flux = _mixing_length_flux(u, invd, a_face, l2, nu)
    r, worst = momentum_residual(u, flux, u_old, inv_dt, mass, source, sink)
    iterations = 0
    status = NOT_CONVERGED
    lower = np.empty(n)
    diag = np.empty(n)
    upper = np.empty(n)
    while True:
        stop = _iteration_status(bool(np.isfinite(worst)), worst, tolerance, iterations, max_iterations)
        if stop >= 0:
            status = stop
            break
        iterations += 1
        # Jacobian dR/dU (tridiagonal); J_f = dflux_f / dg_f
        for i in range(n):
            j_below = a_face[i] * (nu + 2.0 * l2[i] * abs(g[i])) * invd[i]
            j_above = a_face[i + 1] * (nu + 2.0 * l2[i + 1] * abs(g[i + 1])) * invd[i + 1] if i + 1 < n else 0.0
            lower[i] = j_below
            upper[i] = j_above
            diag[i] = -j_below - j_above - sink[i] - mass[i] * inv_dt
        du = solve_tridiagonal(lower, diag, upper, -r)
        merit = np.sum(r * r)
        step = 1.0
        improved = False
        for _ in range(LINE_SEARCH_HALVINGS):
            trial = u + step * du
            g_t, flux_t = _mixing_length_flux(trial, invd, a_face, l2, nu)
            r_t, worst_t = momentum_residual(trial, flux_t, u_old, inv_dt, mass, source, sink)
            if np.sum(r_t * r_t) < merit or worst_t <= tolerance:
                improved = True
                break
            step *= 0.5
        if not improved:        # stagnated: round-off, or a tolerance below it
            break
        u, g, flux, r, worst = trial, g_t, flux_t, r_t, worst_t
    nu_t = np.empty(n + 1)
    for f in range(n + 1):
        nu_t[f] = l2[f] * abs(g[f])
    return u, nu_t, iterations, worst, status


@numba.njit(cache=True, error_model="numpy")
def mixing_length_start(invd, a_face, l2, nu, source):
    """The steady velocity (m/s) when the grains' implicit drag is left out: each face's flux is
    then the sum of the sources above it, and the face gradient solves a (nu + l2 |g|) g = flux
    in closed form. Exact in clear water; the Newton start otherwise."""
    n = invd.size
    u = np.empty(n)
    above = 0.0
    g = np.empty(n)
    for f in range(n - 1, -1, -1):
        above += source[f]
        a, tau = a_face[f], abs(above)
        magnitude = 2.0 * tau / (a * nu + math.sqrt((a * nu) ** 2 + 4.0 * a * l2[f] * tau))
        g[f] = magnitude if above >= 0.0 else -magnitude
    level = 0.0
    for f in range(n):
        level += g[f] / invd[f]
        u[f] = level
    return u


@numba.njit(cache=True, error_model="numpy")
def damped_squared_length(faces, phi, kappa, phi_max, offset, free_surface):
    """l_m^2 (m^2) at the faces: kappa [offset + integral of (1 - phi/phi_max)^+ from the bottom
    face], times sqrt((H - z)/(H - z_b)) if ``free_surface``; 0 at the top face."""
    n = phi.size
    l2 = np.empty(n + 1)
    length = offset
    origin, surface = faces[0] - offset, faces[n]
    for f in range(n + 1):
        if f > 0:
            length += (faces[f] - faces[f - 1]) * min(max(1.0 - phi[f - 1] / phi_max, 0.0), 1.0)
        factor = math.sqrt(min(max((surface - faces[f]) / (surface - origin), 0.0), 1.0)) if free_surface else 1.0
        l2[f] = (kappa * length * factor) ** 2
    l2[n] = 0.0        # zero stress at the surface whatever the gradient
    return l2


@numba.njit(cache=True, error_model="numpy")
def mixing_length_column(faces, invd, lam, phi, beta, u_p, f_explicit, density, nu, body_force, kappa, phi_max,
                         offset, free_surface, u_start, from_scratch, u_old, inv_dt, tolerance, max_iterations):
    """One steady (inv_dt = 0) or backward-Euler solve of the mixing-length column, from
    ``u_start`` or (``from_scratch``) from ``mixing_length_start``. Returns (u, nu_t, fluid
    stress, grain stress, iterations, residual, status)."""
    widths = np.diff(faces)
    a_face, mass, source, sink = assemble(widths, lam, phi, beta, u_p, f_explicit, density, body_force)
    l2 = damped_squared_length(faces, phi, kappa, phi_max, offset, free_surface)
    start = mixing_length_start(invd, a_face, l2, nu, source) if from_scratch else u_start
    u, nu_t, iterations, residual, status = mixing_length_solve(start, u_old, inv_dt, invd, a_face, l2, nu, mass,
                                                                source, sink, tolerance, max_iterations)
    fluid, grain = stresses(u, invd, a_face, nu, nu_t, widths, f_explicit, beta, u_p)
    return u, nu_t, fluid, grain, iterations, residual, status


@numba.njit(cache=True, error_model="numpy")
def _interpolate_to_faces(values, lam, bottom):
    """Face values (n + 1): linear interpolation (weight lam of the cell below) inside, ``bottom``
    at the bottom face and the top cell's value at the top face."""
    n = values.size
    out = np.empty(n + 1)
    out[0] = bottom
    for f in range(1, n):
        out[f] = lam[f] * values[f - 1] + (1.0 - lam[f]) * values[f]
    out[n] = values[n - 1]
    return out


@numba.njit(cache=True, error_model="numpy")
def _scalar_equation(phi, phi_old, inv_dt, widths, invd, diffusivity, wall_value, source, sink):
    """(lower, diag, upper, rhs) of the steady or backward-Euler balance of a cell scalar
    (per unit mass): flux (diffusivity dphi/dz) out of the faces + widths (source - sink phi) =
    widths (phi - phi_old)/dt, ``wall_value`` at the bottom face, zero gradient at the top."""
    n = phi.size
    lower = np.zeros(n)
    diag = np.zeros(n)
    upper = np.zeros(n)
    rhs = np.empty(n)
    for i in range(n):
        below = diffusivity[i] * invd[i]
        above = diffusivity[i + 1] * invd[i + 1] if i + 1 < n else 0.0
        lower[i] = -below if i > 0 else 0.0
        upper[i] = -above
        diag[i] = below + above + widths[i] * (sink[i] + inv_dt)
        rhs[i] = widths[i] * (source[i] + inv_dt * phi_old[i])
    rhs[0] += diffusivity[0] * invd[0] * wall_value
    return lower, diag, upper, rhs


@numba.njit(cache=True, error_model="numpy")
def _scalar_residual(phi, lower, diag, upper, rhs, extra):
    """Largest relative cell residual of A phi = rhs (``extra``: a per-cell magnitude added to
    the scale, the explicit parts that the matrix hides)."""
    n = phi.size
    worst = 0.0
    for i in range(n):
        ax = diag[i] * phi[i]
        scale = abs(ax) + abs(rhs[i]) + extra[i]
        if i > 0:
            ax += lower[i] * phi[i - 1]
            scale += abs(lower[i] * phi[i - 1])
        if i + 1 < n:
            ax += upper[i] * phi[i + 1]
            scale += abs(upper[i] * phi[i + 1])
        rel = abs(ax - rhs[i]) / (scale + TINY)
        if not rel <= worst:
            worst = rel
    return worst


@numba.njit(cache=True, error_model="numpy")
def rough_wall_omega(ustar, ks, nu):
    """Wilcox's (1988) rough-wall omega (1/s): U*^2 S_R / nu, S_R = (50/ks+)^2 below ks+ = 25,
    100/ks+ above."""
    ks_plus = max(ks * ustar / nu, 1e-12)
    s_r = (50.0 / ks_plus) ** 2 if ks_plus < 25.0 else 100.0 / ks_plus
    return ustar * ustar * s_r / nu


@numba.njit(cache=True, error_model="numpy")
def k_omega_column(faces, invd, lam, beta_drag, u_p, f_explicit, density, nu, body_force, u, k, omega, u_old,
                   k_old, omega_old, inv_dt, coefficients, roughness, wall_ustar, relaxation, tolerance,
                   max_iterations):
    """Segregated Picard iteration of the clear-water k-omega column (see the module docstring).
    ``coefficients`` = (beta*, beta, gamma, sigma_k, sigma_omega); ``wall_ustar`` (m/s) sets
    omega_w, or 0: the column's own bed friction velocity; ``relaxation`` in (0, 1] of k and
    omega per iteration. Returns (u, k, omega, nu_t at the
    faces, fluid stress, grain stress, iterations, residual, status)."""
    widths = np.diff(faces)
    a_face, mass, source, sink = assemble(widths, lam, np.zeros(widths.size), beta_drag, u_p, f_explicit, density,
                                          body_force)
    beta_star, beta, gamma, sigma_k, sigma_omega = (coefficients[0], coefficients[1], coefficients[2],
                                                    coefficients[3], coefficients[4])
    n = u.size
    u, k, omega = u.copy(), k.copy(), omega.copy()
    iterations = 0
    status = NOT_CONVERGED
    worst = np.inf
    lower = np.empty(n)
    diag = np.empty(n)
    upper = np.empty(n)
    while True:
        nut = k / omega
        nut_face = _interpolate_to_faces(nut, lam, 0.0)
        # momentum, nu_t frozen: linear; coupling[f] = dflux_f / d(U above - U below)
        coupling = np.zeros(n + 1)
        for f in range(n):
            coupling[f] = a_face[f] * (nu + nut_face[f]) * invd[f]
        flux = a_face * (nu + nut_face) * face_gradients(u, invd)
        r, worst_u = momentum_residual(u, flux, u_old, inv_dt, mass, source, sink)
        # production and the turbulence equations at the current state
        u_face = _interpolate_to_faces(u, lam, 0.0)
        s2 = np.empty(n)
        for i in range(n):
            s2[i] = ((u_face[i + 1] - u_face[i]) / widths[i]) ** 2
        ustar = wall_ustar if wall_ustar > 0.0 else math.sqrt(abs(flux[0]) / a_face[0])
        omega_wall = rough_wall_omega(ustar, roughness, nu)
        d_omega = nu + sigma_omega * nut_face
        d_omega[0] = nu
        w_src = gamma * s2 + beta * omega * omega
        lo_w, di_w, up_w, rhs_w = _scalar_equation(omega, omega_old, inv_dt, widths, invd, d_omega, omega_wall,
                                                   w_src, 2.0 * beta * omega)
        worst_w = _scalar_residual(omega, lo_w, di_w, up_w, rhs_w, widths * beta * omega * omega)
        d_k = nu + sigma_k * nut_face
        d_k[0] = nu
        k_src = nut * s2
        lo_k, di_k, up_k, rhs_k = _scalar_equation(k, k_old, inv_dt, widths, invd, d_k, 0.0, k_src,
                                                   beta_star * omega)
        worst_k = _scalar_residual(k, lo_k, di_k, up_k, rhs_k, np.zeros(n))
        worst = max(worst_u, worst_w, worst_k)
        stop = _iteration_status(bool(np.isfinite(worst) and np.all(np.isfinite(u))), worst, tolerance, iterations,
                                 max_iterations)
        if stop >= 0:
            status = stop
            break
        iterations += 1
        for i in range(n):
            below, above = coupling[i], coupling[i + 1]
            lower[i] = -below
            upper[i] = -above
            diag[i] = below + above + sink[i] + mass[i] * inv_dt
        u = solve_tridiagonal(lower, diag, upper, source + mass * inv_dt * u_old)
        # implicit under-relaxation of k and omega (as OpenFOAM's relax()): the fixed point is unchanged
        keep = (1.0 - relaxation) / relaxation
        omega = solve_tridiagonal(lo_w, di_w / relaxation, up_w, rhs_w + keep * di_w * omega)
        k = solve_tridiagonal(lo_k, di_k / relaxation, up_k, rhs_k + keep * di_k * k)
        omega = np.maximum(omega, TINY)
        k = np.maximum(k, 0.0)
    nut_face = _interpolate_to_faces(k / omega, lam, 0.0)
    nut_face[n] = 0.0
    fluid, grain = stresses(u, invd, a_face, nu, nut_face, widths, f_explicit, beta_drag, u_p)
    return u, k, omega, nut_face, fluid, grain, iterations, worst, status


# ------------------------------------------------------------------------------------ closures
class LaminarOptions(Options):
    """``laminar``: no options."""


class MixingLengthOptions(Options):
    """``mixing_length`` (each field: range, unit, source)."""

    kappa: number(0.0, 1.0, low_open=True,
                  description="von Karman constant (0.41; Nezu & Rodi 1986)") = 0.41
    max_solid_fraction: number(0.0, 1.0, low_open=True, high_open=True,
                               description="phi_max of Li & Sawamoto's (1995) in-bed damping: the random "
                                           "close packing, 0.61-0.64 (Maurin et al. 2015)") = 0.61
    bed_offset_m: number(0.0, 1.0, unit="m",
                         description="height of the bottom face above the plane where l_m vanishes (0: the "
                                     "bottom face; y0 for a rigid bed at the log-law origin)") = 0.0
    free_surface_factor: bool = False   # l_m times sqrt((H - z)/(H - z_b)): the log law exactly (Nezu & Rodi 1986)
    # False: the fully rough wall, the momentum flux is rho (1 - phi) nu_t dU/dz alone (the form drag
    # of the roughness, not the viscous stress, carries the stress to the wall: the rough log law)
    viscous_stress: bool = True


class KOmegaOptions(Options):
    """``k_omega``: Wilcox's model with OpenFOAM v1912's kOmega coefficients (Wilcox 1998)."""

    roughness_m: number(0.0, 1.0, unit="m", low_open=True,
                        description="equivalent sand roughness k_s of the wall (Wilcox 1988's omega_w)")
    wall_friction_velocity_m_s: number(0.0, 10.0, unit="m/s",
                                       description="U* of omega_w = U*^2 S_R / nu; 0: the column's own bed "
                                                   "friction velocity") = 0.0
    beta_star: number(0.0, 1.0, low_open=True, description="beta* (Wilcox 1998; OpenFOAM betaStar)") = 0.09
    beta: number(0.0, 1.0, low_open=True, description="beta (Wilcox 1998: 0.072; Wilcox 1988: 3/40)") = 0.072
    gamma: number(0.0, 1.0, low_open=True, description="gamma (Wilcox 1998: 0.52; Wilcox 1988: 5/9)") = 0.52
    sigma_k: number(0.0, 2.0, low_open=True, description="sigma_k (OpenFOAM alphaK)") = 0.5
    sigma_omega: number(0.0, 2.0, low_open=True, description="sigma_omega (OpenFOAM alphaOmega)") = 0.5
    relaxation: number(0.0, 1.0, low_open=True,
                       description="implicit under-relaxation of k and omega per Picard iteration (1: none, "
                                   "which oscillates without converging; the steady state does not depend on it)") = 0.8


class Laminar:
    """nu_t = 0: the momentum balance with the molecular viscosity alone."""

    name = "laminar"
    options_model = LaminarOptions
    fields: tuple = ()          # the closure's own cell fields, kept in ColumnState.turbulence
    advice = ""                 # what to change when a solve fails, beyond dt and max_iterations

    def __init__(self, options):
        self.options = options

    def check_forcing(self, forcing) -> None:
        """Refuse a forcing this closure cannot represent (InputError naming the argument)."""

    def _length_options(self) -> tuple:
        """(kappa, phi_max, bed offset, free-surface factor) of the mixing length; kappa = 0: none."""
        return 0.0, 1.0, 0.0, False

    def _flux_viscosity(self, column) -> float:
        """The molecular viscosity in the momentum flux, m^2/s."""
        return column.viscosity

    def solve(self, column, forcing, start: dict | None, old: dict | None, inv_dt: float):
        """One solve: from ``start`` (cell fields; None: the closure's own first guess), of the
        steady state (``inv_dt`` = 0) or of a backward-Euler step from ``old``. Returns (cell
        fields, nu_t, fluid stress, grain stress, iterations, residual, status)."""
        grid, f = column.grid, forcing
        u_start = np.zeros(grid.cells) if start is None else start["u"]
        u_old = u_start if old is None else old["u"]
        u, nu_t, fluid, grain, iterations, residual, status = mixing_length_column(
            grid.faces, grid.inverse_spacing, grid.interpolation_weights, f.solid_fraction, f.drag_coefficient,
            f.particle_velocity, f.force_density, column.density, self._flux_viscosity(column), column.body_force,
            *self._length_options(), u_start, start is None, u_old, inv_dt, column.tolerance, column.max_iterations)
        return {"u": u}, nu_t, fluid, grain, iterations, residual, status


class MixingLength(Laminar):
    """Prandtl's mixing length with Li & Sawamoto's in-bed damping (module docstring)."""

    name = "mixing_length"
    options_model = MixingLengthOptions

    def _length_options(self) -> tuple:
        o = self.options
        return o.kappa, o.max_solid_fraction, o.bed_offset_m, o.free_surface_factor

    def _flux_viscosity(self, column) -> float:
        if not self.options.viscous_stress and self.options.bed_offset_m <= 0.0:
            raise InputError("mixing_length.viscous_stress", "false needs mixing_length.bed_offset_m > 0 (the "
                                                             "roughness length y0): with l_m = 0 at the wall "
                                                             "nothing carries the stress there")
        return column.viscosity if self.options.viscous_stress else 0.0


class KOmega(Laminar):
    """Wilcox's k-omega resolved to a rough wall, discretised as OpenFOAM's kOmega (module docstring)."""

    name = "k_omega"
    options_model = KOmegaOptions
    fields = ("k", "omega")
    advice = "resolve the wall (k_omega needs the first cell centre at y+ below about 2)"
    KAPPA_START = 0.41   # kappa of the log-law start

    def check_forcing(self, forcing) -> None:
        if np.any(forcing.solid_fraction != 0.0):
            raise InputError("forcing.solid_fraction", "k_omega is a clear-water closure (no model of the grains' "
                                                       "effect on k and omega): use mixing_length in a bed")

    def first_guess(self, column) -> dict:
        """The log-law start of Wilcox (2006): U = U*/kappa ln(1 + y/y0) with y0 = k_s/30,
        k = U*^2/sqrt(beta*), omega = U*/(sqrt(beta*) kappa y); y from the bottom face, U* of the
        body force over the column height."""
        grid, o = column.grid, self.options
        drive = column.body_force * (grid.surface - grid.bottom)
        ustar = math.sqrt(max(abs(drive), TINY) / column.density)
        y = grid.centres - grid.bottom
        kappa, root = self.KAPPA_START, math.sqrt(o.beta_star)
        return {"u": math.copysign(ustar, drive) / kappa * np.log1p(30.0 * y / o.roughness_m),
                "k": np.full(grid.cells, ustar**2 / root), "omega": ustar / (root * kappa * y)}

    def solve(self, column, forcing, start, old, inv_dt):
        grid, o, f = column.grid, self.options, forcing
        guess = self.first_guess(column)
        start = guess if start is None else {name: start.get(name, guess[name]) for name in guess}
        old = start if old is None else {name: old.get(name, guess[name]) for name in guess}
        coefficients = np.array([o.beta_star, o.beta, o.gamma, o.sigma_k, o.sigma_omega])
        u, k, omega, nu_t, fluid, grain, iterations, residual, status = k_omega_column(
            grid.faces, grid.inverse_spacing, grid.interpolation_weights, f.drag_coefficient, f.particle_velocity,
            f.force_density, column.density, column.viscosity, column.body_force, start["u"], start["k"],
            start["omega"], old["u"], old["k"], old["omega"], inv_dt, coefficients, o.roughness_m,
            o.wall_friction_velocity_m_s, o.relaxation, column.tolerance, column.max_iterations)
        return {"u": u, "k": k, "omega": omega}, nu_t, fluid, grain, iterations, residual, status


CLOSURES = {cls.name: cls for cls in (MixingLength, KOmega, Laminar)}


def build_closure(name: str, options: dict):
    """The closure ``name`` with its validated options; InputError for an unknown name or option."""
    if name not in CLOSURES:
        raise InputError("closure", f"unknown closure {name!r}{nearest(name, CLOSURES)}; valid: {', '.join(CLOSURES)}")
    cls = CLOSURES[name]
    return cls(validated(cls.options_model, options, name))
