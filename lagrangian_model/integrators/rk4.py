"""Classical fixed-step Runge-Kutta of order 4, cubic Hermite dense output.

A step with dt * beta above 2.5 (the real-axis stability limit of RK4 is 2.785, beta the
drag relaxation rate) is refused instead of producing silent garbage.
"""
from __future__ import annotations

import numba

from .core import N_STATE, derivative, hermite

STABILITY_LIMIT = 2.5


@numba.njit(error_model="numpy")
def rk4_start(split, p, t, s, f, work):
    work[2][0] = derivative(split, p, t, s, f)


@numba.njit(error_model="numpy")
def rk4_step(split, p, t, s, f, h, work, cfg):
    if work[2][0] * h > STABILITY_LIMIT:
        return -1.0, 0
    k2, k3, k4, y = work[4], work[5], work[6], work[7]
    for i in range(N_STATE):
        y[i] = s[i] + 0.5 * h * f[i]
    derivative(split, p, t + 0.5 * h, y, k2)
    for i in range(N_STATE):
        y[i] = s[i] + 0.5 * h * k2[i]
    derivative(split, p, t + 0.5 * h, y, k3)
    for i in range(N_STATE):
        y[i] = s[i] + h * k3[i]
    derivative(split, p, t + h, y, k4)
    for i in range(N_STATE):
        work[0][i] = s[i] + h / 6.0 * (f[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    work[3][0] = derivative(split, p, t + h, work[0], work[1])
    return 0.0, 4


@numba.njit(error_model="numpy")
def rk4_dense(s, f, work, h, theta, out):
    hermite(s, f, work[0], work[1], h, theta, out)
