"""Compiled pieces shared by all integrators: derivative, error norm, the hop driver.

A method supplies three compiled functions, all working on a ``work`` array whose rows are
[0] the new state, [1] its derivative, [2] method data carried to the next step (e.g. the
drag split at the step start), [3] the same at the step end, [4:] method stages:

    start(split, p, t, s, f, work)                 fill f = ds/dt at (t, s) and work[2]
    step(split, p, t, s, f, h, work, cfg) -> (err, nfev)
                                                    err <= 1 accepts (0 for fixed steps)
    dense(s, f, work, h, theta, out)               state at t + theta h, theta in [0, 1]

The driver integrates one hop: it stops at the bed contact (the centre coming down through
cfg[Y_CONTACT]), located by root finding on the dense output, and finds the peak height
the same way. A grain launched below the contact height that falls back before clearing
it meets the bed at its peak (its height is then below zero). States are [x, y, u, v].

All compiled code uses ``error_model="numpy"``: a division by zero gives inf/NaN, which the
driver's finiteness check turns into a clear failure, instead of an exception check in every
division (that check cost about a quarter of the hot loop's time).
"""
from __future__ import annotations

import math

import numba
import numpy as np

# cfg indices
RTOL, ATOL_POS, ATOL_VEL, DT, DT_MIN, T_MAX, Y_CONTACT, H_MAX, ERR_EXPONENT, ADAPTIVE, MAX_STEPS = range(11)
N_CFG = 11
# result indices
(R_STATUS, R_T, R_X, R_Y, R_U, R_V, R_YMAX, R_TYMAX, R_NFEV, R_NACC, R_NREJ, R_NTRAJ,
 R_LAUNCH_FAILED) = range(13)
N_RESULT = 13
# status codes
OK, T_MAX_REACHED, STEP_TOO_SMALL, NON_FINITE, STARTS_IN_BED, UNSTABLE_STEP, TOO_FEW_STEPS, STEP_BUDGET = range(8)
MIN_FIXED_STEPS = 10  # a fixed-step hop resolved by fewer steps is rejected as inaccurate
STATUS_TEXT = {
    OK: "ok",
    T_MAX_REACHED: "no bed contact within integrator.t_max: the grain stays in suspension "
                   "(raise integrator.t_max or lower flow.ustar)",
    STEP_TOO_SMALL: "the adaptive step fell below integrator.dt_min "
                    "(loosen integrator.rtol, lower integrator.dt_min, or use integrator.method = 'exponential')",
    NON_FINITE: "the state became non-finite (use integrator.method = 'exponential' or an adaptive method)",
    STARTS_IN_BED: "the grain starts at or below the bed-contact height moving down "
                   "(raise initial.height_D or make initial.v_ustar > 0)",
    UNSTABLE_STEP: "integrator.dt times the drag relaxation rate exceeds the method's stability limit "
                   "(lower integrator.dt or use integrator.method = 'exponential')",
    TOO_FEW_STEPS: f"the hop was resolved by fewer than {MIN_FIXED_STEPS} fixed steps "
                   "(lower integrator.dt or use an adaptive method)",
    STEP_BUDGET: "more than integrator.max_steps steps: the right-hand side chatters (e.g. the seed's "
                 "effects.lift.direction = 'relative_normal' flips the lift as u_r -> 0; use 'bed_normal') "
                 "or the hop is very long (raise integrator.max_steps)",
}
N_WORK_ROWS = 12  # row 11: scratch for the error estimate
N_STATE = 4


@numba.njit(inline="always", error_model="numpy")
def derivative(split, p, t, s, out):
    """ds/dt = [u, v, ax + beta (uf - u), ay - beta v]; returns the relaxation rate beta (1/s)."""
    ax, ay, beta, uf = split(t, s, p)
    out[0] = s[2]
    out[1] = s[3]
    out[2] = ax + beta * (uf - s[2])
    out[3] = ay - beta * s[3]
    return beta


@numba.njit(cache=True, error_model="numpy")
def error_norm(err, s, s_new, cfg):
    """RMS of err / (atol + rtol max(|s|, |s_new|)), positions and velocities scaled apart."""
    total = 0.0
    for i in range(N_STATE):
        atol = cfg[ATOL_POS] if i < 2 else cfg[ATOL_VEL]
        scale = atol + cfg[RTOL] * max(abs(s[i]), abs(s_new[i]))
        total += (err[i] / scale) ** 2
    return math.sqrt(total / N_STATE)


@numba.njit(cache=True, error_model="numpy")
def hermite(s, f, s_new, f_new, h, theta, out):
    """Cubic Hermite interpolation of each component from values and slopes at both ends."""
    t2 = theta * theta
    t3 = t2 * theta
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = t3 - 2 * t2 + theta
    h01 = -2 * t3 + 3 * t2
    h11 = t3 - t2
    for i in range(N_STATE):
        out[i] = h00 * s[i] + h10 * h * f[i] + h01 * s_new[i] + h11 * h * f_new[i]


@numba.njit(error_model="numpy")
def _locate(dense, s, f, work, h, comp, target, tmp, a, ga, b, gb):
    """theta in (a, b] where dense(theta)[comp] = target, given g(a) = ga and g(b) = gb of
    opposite signs, g = dense[comp] - target (Illinois variant of regula falsi)."""
    # converged when |g| is 1e-12 of its bracket values (a relative 1e-12 in the located time)
    g_tol = 1e-12 * max(abs(ga), abs(gb))
    side = 0
    for _ in range(100):
        if gb == ga:
            break
        c = b - gb * (b - a) / (gb - ga)
        if not (a < c < b):
            c = 0.5 * (a + b)
        dense(s, f, work, h, c, tmp)
        gc = tmp[comp] - target
        if gc * gb > 0:
            b, gb = c, gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = b, gb
            b, gb = c, gc
            if side == 1:
                gb *= 0.5
            side = 1
        if abs(b - a) < 1e-14 or abs(gc) <= g_tol:
            break
    return b


@numba.njit(cache=True, error_model="numpy")
def _finite(x):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@numba.njit(error_model="numpy")
def drive_hop(start, step, dense, split, p, s0, cfg, traj):
    """Integrate one hop from state s0; record accepted steps into traj (rows t,x,y,u,v)."""
    res = np.zeros(N_RESULT)
    work = np.zeros((N_WORK_ROWS, N_STATE))
    tmp = np.zeros(N_STATE)
    s = s0.copy()
    f = np.zeros(N_STATE)
    t = 0.0
    y_c = cfg[Y_CONTACT]
    adaptive = cfg[ADAPTIVE] > 0.0
    start(split, p, t, s, f, work)
    nfev = 1
    nacc = 0
    nrej = 0
    ntraj = 0
    if traj.shape[0] > 0:
        traj[0, 0] = t
        traj[0, 1:] = s
        ntraj = 1
    ymax = s[1]
    tymax = 0.0
    armed = s[1] > y_c
    status = OK
    if not armed and s[3] <= 0.0:
        status = STARTS_IN_BED
    h = cfg[DT]
    just_rejected = False
    while status == OK:
        if t >= cfg[T_MAX]:
            status = T_MAX_REACHED
            break
        if nacc + nrej >= cfg[MAX_STEPS]:
            status = STEP_BUDGET
            break
        if adaptive:
            h = min(h, cfg[H_MAX], cfg[T_MAX] - t + cfg[DT_MIN])
        err, n = step(split, p, t, s, f, h, work, cfg)
        nfev += n
        if err < 0.0:
            status = UNSTABLE_STEP
            break
        s_new = work[0]
        if not (_finite(s_new) and math.isfinite(err)):
            if adaptive and h > cfg[DT_MIN]:
                nrej += 1
                h *= 0.25
                continue
            status = NON_FINITE
            break
        if adaptive and err > 1.0:
            nrej += 1
            just_rejected = True
            h *= max(0.2, 0.9 * err ** (-cfg[ERR_EXPONENT]))
            if h < cfg[DT_MIN]:
                status = STEP_TOO_SMALL
            continue
        nacc += 1
        # peak height: the bed-normal velocity changes sign from + to -
        if s[3] > 0.0 and s_new[3] <= 0.0:
            th = _locate(dense, s, f, work, h, 3, 0.0, tmp, 0.0, s[3], 1.0, s_new[3])
            dense(s, f, work, h, th, tmp)
            if tmp[1] > ymax:
                ymax = tmp[1]
                tymax = t + th * h
        if s_new[1] > ymax:
            ymax = s_new[1]
            tymax = t + h
        # bed contact: the centre comes down through y_c within [ta, tb] of this step
        contact = False
        ta, ga, tb, gb = 0.0, s[1] - y_c, 1.0, s_new[1] - y_c
        if armed:
            if s_new[1] <= y_c:
                contact = True
            elif s[3] < 0.0 and s_new[3] >= 0.0:
                # a dip inside the step (lift near the bed): its lowest point may touch the bed
                th = _locate(dense, s, f, work, h, 3, 0.0, tmp, 0.0, s[3], 1.0, s_new[3])
                dense(s, f, work, h, th, tmp)
                if tmp[1] <= y_c:
                    contact = True
                    tb, gb = th, tmp[1] - y_c
        elif s_new[3] <= 0.0 and s_new[1] <= y_c:
            # launched from at or below the contact height and falling at the step's end
            th = 0.0
            if s[3] > 0.0:
                th = _locate(dense, s, f, work, h, 3, 0.0, tmp, 0.0, s[3], 1.0, s_new[3])
            dense(s, f, work, h, th, tmp)
            if tmp[1] > y_c:
                # it cleared the contact height within the step: the crossing after the peak
                contact = True
                ta, ga = th, tmp[1] - y_c
            else:
                # it never cleared it: the grain meets the bed at its peak (a failed launch)
                t += th * h
                s[:] = tmp
                s[3] = 0.0
                res[R_LAUNCH_FAILED] = 1.0
                break
        if contact:
            if not adaptive and nacc < MIN_FIXED_STEPS:
                status = TOO_FEW_STEPS
                break
            th = _locate(dense, s, f, work, h, 1, y_c, tmp, ta, ga, tb, gb)
            dense(s, f, work, h, th, tmp)
            t += th * h
            s[:] = tmp
            s[1] = y_c
            if ntraj < traj.shape[0]:
                traj[ntraj, 0] = t
                traj[ntraj, 1:] = s
                ntraj += 1
            break
        if s_new[1] > y_c:
            armed = True
        t += h
        s[:] = s_new
        f[:] = work[1]
        work[2] = work[3]
        if ntraj < traj.shape[0]:
            traj[ntraj, 0] = t
            traj[ntraj, 1:] = s
            ntraj += 1
        if adaptive:
            # no growth right after a rejection (Hairer, Norsett & Wanner, sec. II.4)
            grow = 1.0 if just_rejected else 5.0
            just_rejected = False
            if err > 0.0:
                h *= min(grow, 0.9 * err ** (-cfg[ERR_EXPONENT]))
            else:
                h *= grow
    res[R_STATUS] = status
    res[R_T] = t
    res[R_X:R_V + 1] = s
    res[R_YMAX] = ymax
    res[R_TYMAX] = tymax
    res[R_NFEV] = nfev
    res[R_NACC] = nacc
    res[R_NREJ] = nrej
    res[R_NTRAJ] = ntraj
    return res


@numba.njit(error_model="numpy")
def drive_ensemble(start, step, dense, split, p, states, cfg):
    """First hops of many grains (rows of ``states``) in one call; one result row each."""
    n = states.shape[0]
    out = np.empty((n, N_RESULT))
    no_traj = np.empty((0, 5))
    for i in range(n):
        out[i] = drive_hop(start, step, dense, split, p, states[i], cfg, no_traj)
    return out
