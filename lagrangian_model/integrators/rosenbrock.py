"""Stiff-safe Rosenbrock method of order 4 with an embedded order-3 estimate, adaptive.

Shampine's parameter set (L. F. Shampine 1982, "Implementation of Rosenbrock methods",
ACM Trans. Math. Software 8, 93-113; in the form of Hairer & Wanner, Solving ODEs II,
sec. IV.7, code ROS4). With J the Jacobian of the right-hand side at the step start and
M = I/(gamma h) - J, each step solves

    M g_i = f(s + sum_j a_ij g_j) + sum_j (c_ij / h) g_j      (i = 1..4, j < i)
    s_new = s + sum_i b_i g_i,      error = sum_i e_i g_i,

so the drag relaxation (the stiff part of J) is treated implicitly: the method is A-stable
(its stability function tends to 1/3 as h lam -> infinity), and a step far longer than the
particle response time stays bounded. Stage 4 reuses stage 3's right-hand side.

J is found by forward differences of the derivative in every component but x (no effect
depends on the streamwise position: the flow is uniform in x), with increments 1.5e-8 of
the component's magnitude or its scale (cfg's scale block: D, U*, the effects' state
scales), and kept when a step is rejected (it depends on the state only). A difference must
not straddle a seam of the right-hand side (a step starts on one after a landing, core.py:
a difference across the drag law's jump would be the jump over 1e-8): an increment that
changes the sign of a switching function is taken the other way. Its position rows
are exact (dx/dt = u, dy/dt = v), so the positions are eliminated from each linear solve,
leaving a system for the other N_STATE - 2 components (2 x 2 for [x, y, u, v]). The
right-hand side is taken as autonomous (no effect depends on t explicitly), so the stages
need no time-derivative term. Right-hand sides per step: 2 stages + N_STATE - 1 Jacobian
columns + the new state's derivative (reused by the next step); 6 for [x, y, u, v].
Dense output: cubic Hermite. Kernels are compiled per program (see program_parts.py).
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..program_parts import N_STATE, N_SWITCH, per_program, switches
from .core import ATOL, M0, assign, derivative, error_norm, hermite, hermite_one

GAMMA = 0.5
A21 = 2.0
A31, A32 = 48.0 / 25.0, 6.0 / 25.0
C21 = -8.0
C31, C32 = 372.0 / 25.0, 12.0 / 5.0
C41, C42, C43 = -112.0 / 125.0, -54.0 / 125.0, -2.0 / 5.0
B1, B2, B3, B4 = 19.0 / 9.0, 1.0 / 2.0, 25.0 / 108.0, 125.0 / 108.0
E1, E2, E3, E4 = 17.0 / 54.0, 7.0 / 36.0, 0.0, 125.0 / 108.0
T2, T3 = 1.0, 3.0 / 5.0        # stage times (fractions of h) of stages 2 and 3 (= 4)
FD_STEP = 1.5e-8               # forward-difference increment, relative (about sqrt of the round-off)


@numba.njit(cache=True, error_model="numpy")
def lu_factor(a, n, piv):
    """LU decomposition with partial pivoting of the leading n x n block of ``a``, in place;
    row swaps into ``piv`` (as floats). Returns False if the matrix is singular."""
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        piv[k] = p
        if a[p, k] == 0.0:
            return False
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
        for i in range(k + 1, n):
            a[i, k] /= a[k, k]
            for j in range(k + 1, n):
                a[i, j] -= a[i, k] * a[k, j]
    return True


@numba.njit(cache=True, error_model="numpy")
def lu_solve(a, n, piv, b):
    """Solve (LU) x = b in place in ``b`` with the factors of :func:`lu_factor`."""
    for k in range(n):
        p = int(piv[k])
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        for j in range(i):
            b[i] -= a[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            b[i] -= a[i, j] * b[j]
        b[i] /= a[i, i]


@per_program
def rosenbrock_start(p, t, s, f, work):
    derivative(p, t, s, f, work[2])


@per_program
def rosenbrock_solve(jac, lu, piv, gh, r, g):
    """g = (I/gh - J)^-1 r, with J's rows 0, 1 known (dx/dt = u, dy/dt = v) and column 0 zero:
    the positions are eliminated, leaving (I/gh - J_rr - gh J_ry e_v) g_r = r_r + gh J_ry r_1 for
    the other components (``lu``: that reduced matrix, factored, or for [x, y, u, v] its
    inverse; ``jac``: J's rows 2, 3, ...; gh = gamma h)."""
    n = N_STATE - 2
    for i in range(n):
        g[i + 2] = r[i + 2] + gh * jac[i, 1] * r[1]
    if N_STATE == 4:
        g2, g3 = g[2], g[3]
        g[2] = lu[0, 0] * g2 + lu[0, 1] * g3
        g[3] = lu[1, 0] * g2 + lu[1, 1] * g3
    else:
        lu_solve(lu, n, piv, g[2:])
    g[0] = gh * (r[0] + g[2])
    g[1] = gh * (r[1] + g[3])


@per_program
def rosenbrock_step(p, t, s, f, h, work, cfg):
    # rows from M0: J's rows 2.. (N - 2 of them), the reduced matrix and its LU (N - 2), pivots,
    # g_1..g_4, a stage point, its derivative, the error, rates of inner evaluations (unused),
    # the state at which J was last formed (J depends on the state only: kept after a rejection)
    n = N_STATE
    jac, lu = work[M0:M0 + n - 2], work[M0 + n - 2:M0 + 2 * n - 4]
    k = M0 + 2 * n - 4
    piv, g1, g2, g3, g4 = work[k], work[k + 1], work[k + 2], work[k + 3], work[k + 4]
    y, fy, err, lam, js = work[k + 5], work[k + 6], work[k + 7], work[k + 8], work[k + 9]
    nfev = 3
    same = True
    for i in range(n):
        same = same and js[i] == s[i]
    if not same:
        seams = np.zeros((2, max(N_SWITCH, 1)))
        if N_SWITCH > 0:
            switches(t, s, p, seams[0])
        for j in range(1, n):  # one-sided differences; column 0 (x) is zero
            assign(y, s)
            delta = FD_STEP * max(abs(s[j]), cfg[ATOL + n + j])
            y[j] += delta
            if N_SWITCH > 0:
                switches(t, y, p, seams[1])
                for i in range(N_SWITCH):
                    if seams[0, i] * seams[1, i] < 0.0:
                        delta = -delta
                        y[j] = s[j] + delta
                        break
            derivative(p, t, y, fy, lam)
            for i in range(2, n):
                jac[i - 2, j] = (fy[i] - f[i]) / delta
        assign(js, s)
        nfev += n - 1
    gh = GAMMA * h
    a = 1.0 / gh
    for i in range(n - 2):
        for j in range(n - 2):
            lu[i, j] = -jac[i, j + 2]
        lu[i, i] += a
        lu[i, 1] -= gh * jac[i, 1]
    if n == 4:  # the 2 x 2 inverse
        det = lu[0, 0] * lu[1, 1] - lu[0, 1] * lu[1, 0]
        if det == 0.0:
            return math.nan, nfev - 3
        inv = 1.0 / det
        lu[0, 0], lu[0, 1], lu[1, 0], lu[1, 1] = lu[1, 1] * inv, -lu[0, 1] * inv, -lu[1, 0] * inv, lu[0, 0] * inv
    elif not lu_factor(lu, n - 2, piv):
        return math.nan, nfev - 3
    hinv = 1.0 / h
    rosenbrock_solve(jac, lu, piv, gh, f, g1)
    for i in range(n):
        y[i] = s[i] + A21 * g1[i]
    derivative(p, t + T2 * h, y, fy, lam)
    for i in range(n):
        fy[i] += C21 * hinv * g1[i]
    rosenbrock_solve(jac, lu, piv, gh, fy, g2)
    for i in range(n):
        y[i] = s[i] + A31 * g1[i] + A32 * g2[i]
    derivative(p, t + T3 * h, y, fy, lam)
    for i in range(n):
        err[i] = fy[i] + hinv * (C31 * g1[i] + C32 * g2[i])
    rosenbrock_solve(jac, lu, piv, gh, err, g3)
    for i in range(n):
        err[i] = fy[i] + hinv * (C41 * g1[i] + C42 * g2[i] + C43 * g3[i])
    rosenbrock_solve(jac, lu, piv, gh, err, g4)
    for i in range(n):
        work[0][i] = s[i] + B1 * g1[i] + B2 * g2[i] + B3 * g3[i] + B4 * g4[i]
        err[i] = E1 * g1[i] + E2 * g2[i] + E3 * g3[i] + E4 * g4[i]
    derivative(p, t + h, work[0], work[1], work[3])
    return error_norm(err, s, work[0], cfg), nfev


@per_program
def rosenbrock_dense(s, f, work, h, theta, out):
    hermite(s, f, work[0], work[1], h, theta, out)


@per_program
def rosenbrock_dense_one(s, f, work, h, theta, i):
    return hermite_one(s, f, work[0], work[1], h, theta, i)
