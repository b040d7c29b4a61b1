"""Adaptive Dormand-Prince 5(4) with FSAL and its quartic continuous extension.

Coefficients: Dormand & Prince (1980); dense output: Shampine (1986), as tabulated in
Hairer, Norsett & Wanner, Solving ODEs I, sec. II.6. Kernels are compiled per program
(``@per_program``, see program_parts.py).
"""
from __future__ import annotations

import numpy as np

from ..program_parts import N_STATE, per_program
from .core import M0, assign, derivative, error_norm

C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
])
B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
E = np.array([71 / 57600, 0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
# dense output: y(t + theta h) = y + h sum_i K_i (P[i] . [theta, theta^2, theta^3, theta^4])
P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


@per_program
def dopri5_start(p, t, s, f, work):
    derivative(p, t, s, f, work[2])


@per_program
def dopri5_step(p, t, s, f, h, work, cfg):
    # stages K1..K7 in work[M0:M0 + 7]; K1 = f; work[M0 + 8]: rates of the inner stages (unused)
    assign(work[M0], f)
    y = work[0]
    for stage in range(1, 6):
        for i in range(N_STATE):
            acc = 0.0
            for j in range(stage):
                acc += A[stage, j] * work[M0 + j, i]
            y[i] = s[i] + h * acc
        derivative(p, t + C[stage] * h, y, work[M0 + stage], work[M0 + 8])
    for i in range(N_STATE):
        acc = 0.0
        for j in range(6):
            acc += B[j] * work[M0 + j, i]
        y[i] = s[i] + h * acc
    derivative(p, t + h, y, work[M0 + 6], work[3])
    assign(work[1], work[M0 + 6])
    err = work[M0 + 7]
    for i in range(N_STATE):
        acc = 0.0
        for j in range(7):
            acc += E[j] * work[M0 + j, i]
        err[i] = h * acc
    return error_norm(err, s, y, cfg), 6


@per_program(inline=True)
def dopri5_weights(theta):
    """The dense output's weights of the stages K_1..K_7 at theta (P times the powers of theta)."""
    t2 = theta * theta
    w = (theta, t2, t2 * theta, t2 * t2)
    return (P[0, 0] * w[0] + P[0, 1] * w[1] + P[0, 2] * w[2] + P[0, 3] * w[3],
            P[1, 0] * w[0] + P[1, 1] * w[1] + P[1, 2] * w[2] + P[1, 3] * w[3],
            P[2, 0] * w[0] + P[2, 1] * w[1] + P[2, 2] * w[2] + P[2, 3] * w[3],
            P[3, 0] * w[0] + P[3, 1] * w[1] + P[3, 2] * w[2] + P[3, 3] * w[3],
            P[4, 0] * w[0] + P[4, 1] * w[1] + P[4, 2] * w[2] + P[4, 3] * w[3],
            P[5, 0] * w[0] + P[5, 1] * w[1] + P[5, 2] * w[2] + P[5, 3] * w[3],
            P[6, 0] * w[0] + P[6, 1] * w[1] + P[6, 2] * w[2] + P[6, 3] * w[3])


@per_program(inline=True)
def dopri5_component(s, work, h, b, i):
    """Component i of the dense output with stage weights b (``dopri5_weights``)."""
    acc = 0.0
    for j in range(7):
        acc += b[j] * work[M0 + j, i]
    return s[i] + h * acc


@per_program
def dopri5_dense(s, f, work, h, theta, out):
    b = dopri5_weights(theta)   # once for all components
    for i in range(N_STATE):
        out[i] = dopri5_component(s, work, h, b, i)


@per_program
def dopri5_dense_one(s, f, work, h, theta, i):
    return dopri5_component(s, work, h, dopri5_weights(theta), i)
