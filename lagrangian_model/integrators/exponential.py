"""Stiff-safe exponential integrator for the drag relaxation (order 2, adaptive).

With the split du/dt = a + beta (u_f - u) (see rhs_builder), a step solves the linear
relaxation *exactly* with coefficients (a, beta, u_f) frozen: the exponential midpoint rule
freezes them at a half-step predictor (order 2); the exponential Euler step, frozen at the
start (order 1), gives the embedded error estimate. As beta h -> infinity the velocity goes
to the local equilibrium instead of blowing up, so fine sand (particle response time far
below the step) stays stable (after OpenFOAM's `analytical` scheme, here of second order).
"""
from __future__ import annotations

import math

import numba

from .core import N_STATE, error_norm, hermite


@numba.njit(cache=True, error_model="numpy")
def _frozen(s, ax, ay, beta, uf, tau, out):
    """Exact state after tau of du/dt = ax + beta (uf - u), dv/dt = ay - beta v, dx/dt = u."""
    bt = beta * tau
    if bt < 1e-5:
        phi1 = 1.0 - bt / 2.0 + bt * bt / 6.0
        phi2 = 0.5 - bt / 6.0 + bt * bt / 24.0
    else:
        e = math.exp(-bt)
        phi1 = (1.0 - e) / bt
        phi2 = (e - 1.0 + bt) / (bt * bt)
    gx = ax + beta * (uf - s[2])
    gy = ay - beta * s[3]
    out[0] = s[0] + tau * s[2] + tau * tau * phi2 * gx
    out[1] = s[1] + tau * s[3] + tau * tau * phi2 * gy
    out[2] = s[2] + tau * phi1 * gx
    out[3] = s[3] + tau * phi1 * gy


@numba.njit(error_model="numpy")
def _store_split(split, p, t, s, row, f):
    ax, ay, beta, uf = split(t, s, p)
    row[0], row[1], row[2], row[3] = ax, ay, beta, uf
    f[0] = s[2]
    f[1] = s[3]
    f[2] = ax + beta * (uf - s[2])
    f[3] = ay - beta * s[3]


@numba.njit(error_model="numpy")
def exponential_start(split, p, t, s, f, work):
    _store_split(split, p, t, s, work[2], f)


@numba.njit(error_model="numpy")
def exponential_step(split, p, t, s, f, h, work, cfg):
    c0 = work[2]
    mid, low = work[4], work[5]
    _frozen(s, c0[0], c0[1], c0[2], c0[3], 0.5 * h, mid)
    ax, ay, beta, uf = split(t + 0.5 * h, mid, p)
    _frozen(s, ax, ay, beta, uf, h, work[0])
    _frozen(s, c0[0], c0[1], c0[2], c0[3], h, low)
    _store_split(split, p, t + h, work[0], work[3], work[1])
    err = work[11]
    for i in range(N_STATE):
        err[i] = work[0][i] - low[i]
    return max(error_norm(err, s, work[0], cfg), 0.0), 2


@numba.njit(cache=True, error_model="numpy")
def exponential_dense(s, f, work, h, theta, out):
    hermite(s, f, work[0], work[1], h, theta, out)
