"""Classical fixed-step Runge-Kutta of order 4, cubic Hermite dense output.

A step with dt * lam above 2.5 (the real-axis stability limit of RK4 is 2.785, lam the
largest relaxation rate, e.g. the drag's) is refused instead of producing silent garbage.
Kernels are compiled per program (``@per_program``, see program_parts.py).
"""
from __future__ import annotations

from ..program_parts import N_STATE, per_program
from .core import M0, derivative, hermite, hermite_one

STABILITY_LIMIT = 2.5


@per_program
def largest_rate(lam):
    """The largest relaxation rate (1/s) of the components >= 2."""
    top = 0.0
    for i in range(2, N_STATE):
        top = max(top, lam[i])
    return top


@per_program
def rk4_start(p, t, s, f, work):
    derivative(p, t, s, f, work[2])


@per_program
def rk4_step(p, t, s, f, h, work, cfg):
    if largest_rate(work[2]) * h > STABILITY_LIMIT:
        return -1.0, 0
    k2, k3, k4, y, lam = work[M0], work[M0 + 1], work[M0 + 2], work[M0 + 3], work[M0 + 4]
    for i in range(N_STATE):
        y[i] = s[i] + 0.5 * h * f[i]
    derivative(p, t + 0.5 * h, y, k2, lam)
    for i in range(N_STATE):
        y[i] = s[i] + 0.5 * h * k2[i]
    derivative(p, t + 0.5 * h, y, k3, lam)
    for i in range(N_STATE):
        y[i] = s[i] + h * k3[i]
    derivative(p, t + h, y, k4, lam)
    for i in range(N_STATE):
        work[0][i] = s[i] + h / 6.0 * (f[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    derivative(p, t + h, work[0], work[1], work[3])
    return 0.0, 4


@per_program
def rk4_dense(s, f, work, h, theta, out):
    hermite(s, f, work[0], work[1], h, theta, out)


@per_program
def rk4_dense_one(s, f, work, h, theta, i):
    return hermite_one(s, f, work[0], work[1], h, theta, i)
