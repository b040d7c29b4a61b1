"""Stiff-safe exponential integrator for the drag relaxation (order 2, adaptive).

With the split ds_i/dt = g_i - lam_i s_i (i >= 2; see core), a step solves the linear
relaxation *exactly* with g and lam frozen: the exponential midpoint rule freezes them at a
half-step predictor (order 2); the exponential Euler step, frozen at the start (order 1),
gives the embedded error estimate. As lam h -> infinity the velocity goes to the local
equilibrium instead of blowing up, so fine sand (particle response time far below the step)
stays stable (after OpenFOAM's `analytical` scheme, here of second order). Positions follow
the exactly integrated velocity. Kernels are compiled per program (see program_parts.py).
"""
from __future__ import annotations

import math

from ..program_parts import N_STATE, per_program
from .core import M0, derivative, error_norm, hermite, hermite_one


@per_program
def phi12(z):
    """phi_1(z) = (1 - e^-z)/z and phi_2(z) = (e^-z - 1 + z)/z^2 (series below 1e-5)."""
    if z < 1e-5:
        return 1.0 - z / 2.0 + z * z / 6.0, 0.5 - z / 6.0 + z * z / 24.0
    e = math.exp(-z)
    return (1.0 - e) / z, (e - 1.0 + z) / (z * z)


@per_program
def frozen(s, fc, sc, lam, tau, out):
    """Exact state after tau from s of ds_i/dt = fc_i - lam_i (s_i - sc_i) (i >= 2; the
    derivative fc and rates lam taken at the state sc), dx/dt = u, dy/dt = v."""
    phi1, phi2 = phi12(lam[2] * tau)
    for i in range(2, N_STATE):
        if i > 2 and lam[i] != lam[i - 1]:
            phi1, phi2 = phi12(lam[i] * tau)
        g = fc[i] + lam[i] * (sc[i] - s[i])
        out[i] = s[i] + tau * phi1 * g
        if i < 4:
            out[i - 2] = s[i - 2] + tau * s[i] + tau * tau * phi2 * g


@per_program
def exponential_start(p, t, s, f, work):
    derivative(p, t, s, f, work[2])


@per_program
def exponential_step(p, t, s, f, h, work, cfg):
    lam0 = work[2]
    mid, f_mid, lam_mid, low = work[M0], work[M0 + 1], work[M0 + 2], work[M0 + 3]
    frozen(s, f, s, lam0, 0.5 * h, mid)
    derivative(p, t + 0.5 * h, mid, f_mid, lam_mid)
    frozen(s, f_mid, mid, lam_mid, h, work[0])
    frozen(s, f, s, lam0, h, low)
    derivative(p, t + h, work[0], work[1], work[3])
    err = work[M0 + 4]
    for i in range(N_STATE):
        err[i] = work[0][i] - low[i]
    return max(error_norm(err, s, work[0], cfg), 0.0), 2


@per_program
def exponential_dense(s, f, work, h, theta, out):
    hermite(s, f, work[0], work[1], h, theta, out)


@per_program
def exponential_dense_one(s, f, work, h, theta, i):
    return hermite_one(s, f, work[0], work[1], h, theta, i)
