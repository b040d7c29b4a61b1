"""Compiled pieces shared by all integrators: derivative, error norm, the hop driver.

The state is ``s = [x, y, u, v, q_4, ...]``: position (m) and velocity (m/s) of the grain
centre, then the components owned by the named effects (``N_STATE`` of them in all, a
compile-time constant of each program). In split form (see ``rhs_builder``)

    dx/dt = u,  dy/dt = v,  ds_i/dt = f_i = g_i - lam_i s_i  (i >= 2),

where ``lam_i >= 0`` is the relaxation rate a stiff-safe method treats exactly or implicitly
(the drag relaxation beta for u and v).

A method supplies three per-program functions, all working on a ``work`` array of
``work_rows(N_STATE)`` rows: [0] the new state, [1] its derivative, [2] lam at the step start,
[3] lam at the step end, [4:7] the driver's, [7:] the method's stages and scratch:

    start(p, t, s, f, work)                     fill f = ds/dt and work[2] at (t, s)
    step(p, t, s, f, h, work, cfg) -> (err, nfev)
                                                 err <= 1 accepts (0 for fixed steps)
    dense(s, f, work, h, theta, out)            state at t + theta h, theta in [0, 1]

The driver integrates one hop: it stops at the bed contact (the centre coming down through
cfg[Y_CONTACT]), located by root finding on the dense output, and finds the peak height
the same way.

Seams of the right-hand side. Where a force is only piecewise smooth (the lift's U(y - D/2)
where the grain's lowest point passes y0, the drag law's switch at Re_p = 1000; the program's
``switches``, rhs_builder), a step that straddles the seam has an error of low order that the
embedded estimate misjudges: the error stops following the tolerance. So every trial step
evaluates the switching functions at its end; where one changed sign, the earliest crossing
is located on the step's dense output and the step is taken again, ending there (up to
MAX_LANDINGS times, each on the last retake's dense output, until the seam lies within
cfg[RTOL] (at most LANDING_GAP) of the step's end or start: what is left straddled costs an
error of that fraction of the step's, below the tolerance). The next step starts on the seam, with the step size that
reached it and a fresh step-size history. Such a step is a *landing*, not a rejection
(res[R_NLAND] counts them). A crossing that cannot change where the step ends (beyond an
earlier one, or within the gap of either end) is told apart by one sign test and not located
(``first_seam``); after MAX_LANDINGS retakes nothing is located. Two crossings of one switching function within one step (in and
out again) are not seen. A grain launched below the contact height that falls back before clearing it
meets the bed at its peak (its height is then below zero).

Functions marked ``@per_program`` are compiled into each scene's program (program.py).
All compiled code uses ``error_model="numpy"``: a division by zero gives inf/NaN, which the
driver's finiteness check turns into a clear failure, instead of an exception check in every
division (that check cost about a quarter of the hot loop's time).
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..program_parts import (N_HEIGHT_SWITCHES, N_STATE, N_SWITCH, dense, dense_one, effect_switches, height_switch,
                             per_program, split, start, state_rates, step, switches)

# cfg indices; from ATOL on: the absolute tolerances of the N_STATE components, then their scales
(RTOL, DT, DT_MIN, T_MAX, Y_CONTACT, H_MAX, ERR_EXPONENT, ADAPTIVE, MAX_STEPS, REC_DT, REC_STEPS,
 REC_COMPACT, ATOL) = range(13)
N_CFG_FIXED = ATOL
# result indices; the state at the bed contact follows from R_STATE on
(R_STATUS, R_T, R_YMAX, R_TYMAX, R_NFEV, R_NACC, R_NREJ, R_NTRAJ, R_TRAJ_NEEDED, R_LAUNCH_FAILED,
 R_NDENSE, R_NLAND, R_STATE) = range(13)
N_RESULT_FIXED = R_STATE
# status codes
OK, T_MAX_REACHED, STEP_TOO_SMALL, NON_FINITE, STARTS_IN_BED, UNSTABLE_STEP, TOO_FEW_STEPS, STEP_BUDGET = range(8)
MIN_FIXED_STEPS = 10  # a fixed-step hop resolved by fewer steps is rejected as inaccurate
REFINEMENTS = 8       # times a fixed-step hop is integrated again with a smaller step
STATUS_TEXT = {
    OK: "ok",
    T_MAX_REACHED: "no bed contact within integrator.t_max: the grain stays in suspension "
                   "(raise integrator.t_max or lower flow.ustar)",
    STEP_TOO_SMALL: "the adaptive step fell below integrator.dt_min "
                    "(loosen integrator.rtol, lower integrator.dt_min, or use a stiff-safe "
                    "integrator.method: 'rosenbrock' or 'exponential')",
    NON_FINITE: "the state became non-finite",   # the advice depends on the method: integrators.status_text
    STARTS_IN_BED: "the grain starts at or below the bed-contact height moving down "
                   "(raise initial.height_D or make initial.v_ustar > 0)",
    UNSTABLE_STEP: "integrator.dt times the drag relaxation rate exceeds the method's stability limit "
                   "(lower integrator.dt or use a stiff-safe integrator.method: 'rosenbrock' or 'exponential')",
    TOO_FEW_STEPS: f"the hop was resolved by fewer than {MIN_FIXED_STEPS} fixed steps even after "
                   f"{REFINEMENTS} refinements of integrator.dt (lower integrator.dt or use an adaptive method)",
    STEP_BUDGET: "more than integrator.max_steps steps: the right-hand side chatters (e.g. the seed's "
                 "effects.lift.direction = 'relative_normal' flips the lift as u_r -> 0; use 'bed_normal') "
                 "or the hop is very long (raise integrator.max_steps)",
}
S_ROW, F_ROW, TMP_ROW = 4, 5, 6    # the driver's rows of ``work``
M0 = 7                              # the method's first row
LOG_ERR_FLOOR = math.log(1e-2)      # the predictive controller's floor on the previous error
MAX_LANDINGS = 3                    # retakes of one step to land on a seam
LANDING_GAP = 1e-3                  # a seam within this fraction of the step's end (at most) is not landed on


def work_rows(n_state: int) -> int:
    """Rows of the ``work`` array for a state of n_state components."""
    return 16 + 2 * n_state


@per_program
def new_work():
    """A zeroed ``work`` array (work_rows(N_STATE) x N_STATE)."""
    return np.zeros((16 + 2 * N_STATE, N_STATE))


@per_program(inline=True)
def derivative(p, t, s, out, lam):
    """ds/dt into ``out`` and the relaxation rates into ``lam`` (1/s, components >= 2);
    returns the drag relaxation rate beta (1/s)."""
    ax, ay, beta, uf = split(t, s, p)
    out[0] = s[2]
    out[1] = s[3]
    out[2] = ax + beta * (uf - s[2])
    out[3] = ay - beta * s[3]
    lam[2] = beta
    lam[3] = beta
    if N_STATE > 4:
        state_rates(t, s, p, out, lam)
        for i in range(4, N_STATE):
            out[i] -= lam[i] * s[i]
    return beta


@per_program(inline=True)
def assign(dst, src, offset=0):
    """dst[i] = src[offset + i] for the N_STATE components (explicit: a numba slice assignment
    costs about 30 ns, ten times the loop)."""
    for i in range(N_STATE):
        dst[i] = src[offset + i]


@per_program
def error_norm(err, s, s_new, cfg):
    """RMS over the components of err / (atol_i + rtol max(|s_i|, |s_new_i|))."""
    total = 0.0
    for i in range(N_STATE):
        scale = cfg[ATOL + i] + cfg[RTOL] * max(abs(s[i]), abs(s_new[i]))
        total += (err[i] / scale) ** 2
    return math.sqrt(total / N_STATE)


@per_program(inline=True)
def hermite_weights(theta):
    """The cubic Hermite basis at theta in [0, 1]: weights of s, h f, s_new and h f_new."""
    t2 = theta * theta
    t3 = t2 * theta
    return 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + theta, -2 * t3 + 3 * t2, t3 - t2


@per_program
def hermite(s, f, s_new, f_new, h, theta, out):
    """Cubic Hermite interpolation of each component from values and slopes at both ends."""
    h00, h10, h01, h11 = hermite_weights(theta)
    for i in range(N_STATE):
        out[i] = h00 * s[i] + h10 * h * f[i] + h01 * s_new[i] + h11 * h * f_new[i]


@per_program(inline=True)
def hermite_one(s, f, s_new, f_new, h, theta, i):
    """Component i of ``hermite`` (the same arithmetic, so the same value)."""
    h00, h10, h01, h11 = hermite_weights(theta)
    return h00 * s[i] + h10 * h * f[i] + h01 * s_new[i] + h11 * h * f_new[i]


@per_program
def dense_component(s, f, work, h, theta, i):
    """Component i of the full ``dense`` output: the program's ``dense_one`` for an integrator that
    does not define its own ``<name>_dense_one`` (slower: the whole state is interpolated)."""
    out = np.empty(N_STATE)
    dense(s, f, work, h, theta, out)
    return out[i]


@per_program(inline=True)
def crossing_value(p, t, s, f, work, h, comp, target, tmp, gp, theta):
    """g(theta) of ``locate``: dense(theta)[comp] - target for a state component comp >= 0; for
    comp < 0, switching function -1 - comp at the dense state (``gp``: room for them). Only what
    g needs is evaluated: the one component (``dense_one``), for a switching function of the
    height alone (``height_switch``) the height; ``tmp`` is scratch."""
    if comp >= 0:
        return dense_one(s, f, work, h, theta, comp) - target
    if -1 - comp < N_HEIGHT_SWITCHES:
        return height_switch(-1 - comp, dense_one(s, f, work, h, theta, 1), p)
    dense(s, f, work, h, theta, tmp)
    effect_switches(t + theta * h, tmp, p, gp)
    return gp[-1 - comp]


@per_program
def locate(p, t, s, f, work, h, comp, target, tmp, gp, a, ga, b, gb):
    """(theta, evaluations): theta in (a, b] where g(theta) = 0 (``crossing_value``), given
    g(a) = ga and g(b) = gb of opposite signs (Illinois variant of regula falsi), and the number
    of dense-output evaluations it took."""
    # converged when |g| is 1e-12 of its bracket values (a relative 1e-12 in the located time)
    g_tol = 1e-12 * max(abs(ga), abs(gb))
    side = 0
    n = 0
    for _ in range(100):
        if gb == ga:
            break
        n += 1
        c = b - gb * (b - a) / (gb - ga)
        if not (a < c < b):
            c = 0.5 * (a + b)
        gc = crossing_value(p, t, s, f, work, h, comp, target, tmp, gp, c)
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
    return b, n


@per_program
def first_seam(p, t, s, f, work, h, g0, g1, gp, tmp, est, gap):
    """(theta, evaluations): where the step must end to land on a seam, and the dense-output
    evaluations it took. theta is the earliest theta in (0, 1] at which a switching function that
    changed sign over the step (values g0 at its start, g1 at its end) crosses zero on the dense
    output (``locate``), if that lies in (gap, 1 - gap); otherwise theta is outside that range
    (2.0 if none changed sign): the step is then not retaken.

    A crossing is located only where it can decide theta: one sign test on the dense output
    (one crossing per switching function and step) shows a root beyond an earlier one already
    located, or within 1 - gap .. 1 (either cannot change where the step ends), or within
    0 .. gap (no landing at all); the candidates are taken in the order of their root
    estimated from g0, g1 (``est``: room for N_SWITCH entries), so the earliest usually comes
    first. The theta returned is the one ``locate`` gives for the earliest crossing."""
    changed = 0
    for i in range(N_SWITCH):
        est[i] = 3.0
        if g0[i] * g1[i] < 0.0:
            est[i] = g0[i] / (g0[i] - g1[i])
            changed += 1
    best = 2.0
    n = 0
    for _ in range(changed):
        i = 0
        for j in range(1, N_SWITCH):
            if est[j] < est[i]:
                i = j
        guess = est[i]
        est[i] = 3.0
        comp = -1 - i
        if best < 2.0:
            n += 1
            if crossing_value(p, t, s, f, work, h, comp, 0.0, tmp, gp, best) * g0[i] > 0.0:
                continue   # not yet crossed at best: its crossing lies beyond
        elif guess < 0.5:
            n += 1
            if crossing_value(p, t, s, f, work, h, comp, 0.0, tmp, gp, gap) * g1[i] > 0.0:
                return 0.0, n   # crossed by gap: the step starts on this seam and is not retaken
        else:
            n += 1
            if crossing_value(p, t, s, f, work, h, comp, 0.0, tmp, gp, 1.0 - gap) * g0[i] > 0.0:
                continue   # crossed after 1 - gap: no landing on it
        th, k = locate(p, t, s, f, work, h, comp, 0.0, tmp, gp, 0.0, g0[i], 1.0, g1[i])
        n += k
        best = min(best, th)
    return best, n


@numba.njit(cache=True, error_model="numpy")
def finite(x):
    """True if every entry of the 1-D array x is finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def put_row(traj, n, t, s):
    """Write (t, s) as row n of traj if it fits; returns n + 1 (rows wanted so far)."""
    if n < traj.shape[0]:
        traj[n, 0] = t
        for i in range(s.shape[0]):
            traj[n, 1 + i] = s[i]
    return n + 1


@numba.njit(cache=True, error_model="numpy")
def halve_rows(traj, n):
    """Keep rows 0, 2, 4, ... of the first n rows of traj; returns how many are kept."""
    m = 0
    for i in range(0, n, 2):
        traj[m] = traj[i]
        m += 1
    return m


@numba.njit(cache=True, error_model="numpy")
def next_step(h, log_err, h_acc, log_err_acc, nacc, just_rejected, exponent):
    """The step after an accepted step h with error exp(log_err): the smaller of the standard
    controller (safety 0.9, growth at most 5, none right after a rejection) and, from the
    second accepted step on, Gustafsson's predictive controller, which extrapolates the
    error's trend from the previous accepted step (h_acc, exp(log_err_acc)) (Hairer & Wanner,
    Solving ODEs II, sec. IV.8). Near the bed the error constant grows several-fold per step
    (the log law's derivatives grow as the grain's lowest point nears y0); the predictive
    factor avoids the rejection after nearly every step that the standard controller then
    makes. Logarithms of the errors are passed, so a step costs one log and two exps."""
    grow = min(1.0 if just_rejected else 5.0, 0.9 * math.exp(-exponent * log_err))
    if nacc > 1:
        grow = min(grow, 0.9 * (h / h_acc) * math.exp(exponent * (log_err_acc - 2.0 * log_err)))
    return h * max(0.2, grow)


@per_program
def drive_hop(p, s0, cfg, traj, work, res):
    """Integrate one hop from state s0; results into ``res`` (R_* indices).

    ``traj`` receives rows (t, state): the launch, the accepted step ends if cfg[REC_STEPS] > 0,
    dense-output samples every cfg[REC_DT] s if that is > 0, and the bed contact (zero rows:
    no recording; recording never changes the steps). When traj is full it is halved (every
    other row kept, sample spacing doubled) if cfg[REC_COMPACT] > 0; otherwise later rows are
    dropped and res[R_TRAJ_NEEDED] says how many rows the whole hop needs.
    """
    s, f, tmp = work[S_ROW], work[F_ROW], work[TMP_ROW]
    assign(s, s0)
    t = 0.0
    y_c = cfg[Y_CONTACT]
    adaptive = cfg[ADAPTIVE] > 0.0
    start(p, t, s, f, work)
    seams = np.zeros((4, max(N_SWITCH, 1)))   # switching functions: step start, step end, probe; estimates
    g0, g1, gp, est = seams[0], seams[1], seams[2], seams[3]
    if N_SWITCH > 0:
        switches(t, s, p, g0)
    landings = 0        # retakes of the current step to land on a seam
    gap = min(cfg[RTOL], LANDING_GAP)
    nland = 0
    h_seam, err_seam = 0.0, 0.0   # the step that first crossed the seam, and its error
    n_ctrl = 0          # accepted steps since the start or the last seam (step-size history)
    nfev = 1
    nacc = 0
    nrej = 0
    ndense = 0
    recording = traj.shape[0] > 0
    compact = cfg[REC_COMPACT] > 0.0 and traj.shape[0] >= 3
    rec_dt = cfg[REC_DT]
    t_sample = rec_dt
    ntraj = 0
    if recording:
        ntraj = put_row(traj, ntraj, t, s)
    ymax = s[1]
    tymax = 0.0
    armed = s[1] > y_c
    status = OK
    res[R_LAUNCH_FAILED] = 0.0
    if not armed and s[3] <= 0.0:
        status = STARTS_IN_BED
    h = cfg[DT]
    h_acc, log_err_acc = h, 0.0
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
        err, n = step(p, t, s, f, h, work, cfg)
        nfev += n
        if err < 0.0:
            status = UNSTABLE_STEP
            break
        s_new = work[0]
        if not (finite(s_new) and math.isfinite(err)):
            if adaptive and h > cfg[DT_MIN]:
                nrej += 1
                landings = 0
                h *= 0.25
                continue
            status = NON_FINITE
            break
        if N_SWITCH > 0:
            switches(t + h, s_new, p, g1)
            th = 2.0
            if landings < MAX_LANDINGS:
                th, k = first_seam(p, t, s, f, work, h, g0, g1, gp, tmp, est, gap)
                ndense += k
            if gap < th < 1.0 - gap and th * h > cfg[DT_MIN]:
                if landings == 0:
                    h_seam, err_seam = h, err
                landings += 1
                nland += 1
                h *= th
                continue
        if adaptive and err > 1.0:
            nrej += 1
            landings = 0
            just_rejected = True
            h *= max(0.2, 0.9 * err ** (-cfg[ERR_EXPONENT]))
            if h < cfg[DT_MIN]:
                status = STEP_TOO_SMALL
            continue
        nacc += 1
        # peak height: the bed-normal velocity changes sign from + to -
        if s[3] > 0.0 and s_new[3] <= 0.0:
            th, k = locate(p, t, s, f, work, h, 3, 0.0, tmp, gp, 0.0, s[3], 1.0, s_new[3])
            dense(s, f, work, h, th, tmp)
            ndense += k + 1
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
                th, k = locate(p, t, s, f, work, h, 3, 0.0, tmp, gp, 0.0, s[3], 1.0, s_new[3])
                dense(s, f, work, h, th, tmp)
                ndense += k + 1
                if tmp[1] <= y_c:
                    contact = True
                    tb, gb = th, tmp[1] - y_c
        elif s_new[3] <= 0.0 and s_new[1] <= y_c:
            # launched from at or below the contact height and falling at the step's end
            th = 0.0
            if s[3] > 0.0:
                th, k = locate(p, t, s, f, work, h, 3, 0.0, tmp, gp, 0.0, s[3], 1.0, s_new[3])
                ndense += k
            dense(s, f, work, h, th, tmp)
            ndense += 1
            if tmp[1] > y_c:
                # it cleared the contact height within the step: the crossing after the peak
                contact = True
                ta, ga = th, tmp[1] - y_c
            else:
                # it never cleared it: the grain meets the bed at its peak (a failed launch)
                t += th * h
                assign(s, tmp)
                s[3] = 0.0
                res[R_LAUNCH_FAILED] = 1.0
                break
        t_end = t + h
        if contact:
            if not adaptive and nacc < MIN_FIXED_STEPS:
                status = TOO_FEW_STEPS
                break
            th, k = locate(p, t, s, f, work, h, 1, y_c, tmp, gp, ta, ga, tb, gb)
            ndense += k
            t_end = t + th * h
        # dense samples inside the step (before the contact), then the step end
        while recording and rec_dt > 0.0 and t_sample < t_end:
            if compact and ntraj >= traj.shape[0] - 1:
                ntraj = halve_rows(traj, ntraj)
                rec_dt *= 2.0
                t_sample = traj[ntraj - 1, 0] + rec_dt
                continue
            dense(s, f, work, h, (t_sample - t) / h, tmp)
            ndense += 1
            ntraj = put_row(traj, ntraj, t_sample, tmp)
            t_sample += rec_dt
        if contact:
            dense(s, f, work, h, th, tmp)
            ndense += 1
            t = t_end
            assign(s, tmp)
            s[1] = y_c
            break
        if s_new[1] > y_c:
            armed = True
        t = t_end
        assign(s, s_new)
        assign(f, work[1])
        assign(work[2], work[3])
        for i in range(N_SWITCH):
            g0[i] = g1[i]
        if recording and cfg[REC_STEPS] > 0.0:
            if compact and ntraj >= traj.shape[0] - 1:
                ntraj = halve_rows(traj, ntraj)
                rec_dt *= 2.0
                t_sample = traj[ntraj - 1, 0] + rec_dt
            ntraj = put_row(traj, ntraj, t, s)
        if landings > 0:
            # on a seam: go on with the step that reached it (smaller if that one failed its
            # error test), with no step-size history across the seam
            landings = 0
            n_ctrl = 0
            just_rejected = False
            h = h_seam if err_seam <= 1.0 else h_seam * max(0.2, 0.9 * err_seam ** (-cfg[ERR_EXPONENT]))
            if not adaptive:
                h = cfg[DT]
        elif adaptive:
            n_ctrl += 1
            log_err = math.log(max(err, 1e-10))
            h_new = next_step(h, log_err, h_acc, log_err_acc, n_ctrl, just_rejected, cfg[ERR_EXPONENT])
            h_acc, log_err_acc = h, max(log_err, LOG_ERR_FLOOR)
            h = h_new
            just_rejected = False
    if recording and status == OK:
        ntraj = put_row(traj, ntraj, t, s)  # the contact (compact mode always keeps room for it)
    res[R_STATUS] = status
    res[R_T] = t
    for i in range(N_STATE):
        res[R_STATE + i] = s[i]
    res[R_YMAX] = ymax
    res[R_TYMAX] = tymax
    res[R_NFEV] = nfev
    res[R_NACC] = nacc
    res[R_NREJ] = nrej
    res[R_NDENSE] = ndense
    res[R_NLAND] = nland
    res[R_TRAJ_NEEDED] = ntraj
    res[R_NTRAJ] = min(ntraj, traj.shape[0])


@per_program
def hop_refined(p, s0, cfg, traj, work, res):
    """drive_hop; a fixed-step hop resolved by fewer than MIN_FIXED_STEPS steps is integrated
    again with a step small enough for 2 MIN_FIXED_STEPS (up to REFINEMENTS times).
    ``cfg`` is changed during the call and restored."""
    dt0 = cfg[DT]
    for _ in range(REFINEMENTS):
        drive_hop(p, s0, cfg, traj, work, res)
        if res[R_STATUS] != TOO_FEW_STEPS:
            break
        cfg[DT] *= (res[R_NACC] + 1) / (2 * MIN_FIXED_STEPS)
    cfg[DT] = dt0


@per_program(parallel=True)
def first_hops(p, states, cfg):
    """First hops of many grains (rows of ``states``) in one call, in parallel; one result row each."""
    n = states.shape[0]
    out = np.zeros((n, N_RESULT_FIXED + N_STATE))
    for i in numba.prange(n):
        work = new_work()
        traj = np.zeros((0, 1 + N_STATE))
        hop_refined(p, states[i], cfg.copy(), traj, work, out[i])
    return out
