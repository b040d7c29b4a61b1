"""Hop sequences of many grains in compiled code: hop -> bed rebound -> launch, in parallel.

The compiled counterpart of ``reference_sequence.run_hops`` (the readable reference, one Python
call per hop): the same rules, in one compiled call that advances M grains by up to N hops each.

- A hop starts from the scene's initial condition (the first one, and the pick-up after a
  deposition or a failed launch) or is launched by a bed rebound from the contact height.
  At every launch the named effects' launch hooks run (``launch_effects``, effects/base.py):
  after a rebound with its impulse (``beds.base.launch_impulse``) and the flight time,
  at a fresh start with zero impulse and an infinite flight time, after the reset.
- A launch that falls back before clearing the contact height is not a hop: the grain rests
  in the bed and starts afresh; 100 such launches in a row mean no saltation (an error).
- The bed rebound is the scene's bed model's kernel, generated into the program
  (``bed_rebound``, beds/base.py). The bed exchange (``bed_exchange``): a rebound whose hop does
  not rise out of the pocket deposits the grain (a *trapped* hop), as does a rebound the bed
  model cannot give; a
  deposited grain rests for a time drawn by the entrainment rule, then is picked up (or, if
  the flow can never move it, rests for good: its run ends). Hops shorter than
  ``bed.min_hop_length_D`` are sub-grain bounces. Every hop is recorded with its kind.
- Statistics are taken over the saltation hops only (launched by a rebound, out of the pocket,
  long enough), of the quantities of ``hop_quantities`` (``hop_values``), in streaming form:
  running mean and sum of squared deviations per grain (Welford), pooled over grains in grain
  order (``hop_quantities.pool``), so memory does not grow with the number of hops. Time moving
  (every hop's flight) and time resting are summed per grain.
- Each grain draws from its own random stream (``random_streams``) and is advanced by one
  thread, so the results do not depend on the number of threads or on how a run is cut into
  calls (``numba.prange`` over grains).
- Each hop is integrated from x = 0 (the error control then does not depend on how far
  downstream the grain is); the grain's position is kept apart.
- Optional outputs, all of bounded size: per-hop records (``hop_record``) of the hops of one call, and the
  recorded trajectory of grain 0's first and last hops (dense-output samples, halved when a
  hop would need more rows than a slot holds).

Compiled functions here are ``@per_program`` (see program_parts.py).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from . import hop_quantities as hq
from .bed_exchange import SALTATION, SUB_GRAIN, TRAPPED, draw_rest, exchange_parameters, hop_kind
from .beds.base import launch_impulse
from .errors import InputError, IntegrationError
from .hop_quantities import N_QUANTITIES, hop_values
from .hop_quantities import NAMES as QUANTITIES  # noqa: F401  (the order of the G_MEAN, G_M2 entries)
from .hop_record import (H_ALPHA, H_BY_BED, H_DURATION, H_IMPACT_U, H_IMPACT_V, H_INDEX, H_KIND,  # noqa: F401
                         H_LAUNCH_U, H_LAUNCH_V, H_LAUNCH_Y, H_LENGTH, H_NACC, H_NDENSE, H_NFEV, H_NREJ, H_PEAK_Y,
                         H_REBOUND_U, H_REBOUND_V, H_REBOUNDS, H_RESAMPLED, H_REST, H_X, N_RECORD, hop_from_record,
                         record_hop)
from .integrators import status_text
from .integrators.core import (N_RESULT_FIXED, OK, R_LAUNCH_FAILED, R_NFEV, R_NTRAJ, R_STATE, R_STATUS, R_T,
                               R_YMAX, Y_CONTACT, assign, hop_refined, new_work)
from .program_parts import N_STATE, bed_rebound, launch_effects, per_program
from .random_streams import grain_states
from .validity import free_surface

MAX_FAILED_LAUNCHES = 100   # in a row, before the grain is declared unable to leave the bed
NO_SALTATION = 100          # grain status: too many failed launches in a row
MAX_TOTAL_HOPS = 100_000_000  # grains x hops in one run (about 20 min on one core at 1e5 hops/s)
MAX_REFERENCE_HOPS = 100_000  # the same for the Python reference loop (scipy integrators, reference_sequence.run_hops):
                              # about 25 min at the 65 hops/s measured (hops --integrator scipy_rk45,
                              # 600 hops, 2026-12-22); it keeps every Hop for its statistics
# per-grain state (grains[g]); the launch state of the next hop (x = 0) follows from G_LAUNCH on
(G_STATUS, G_FAIL_T, G_HOPS, G_BY_BED, G_FAILED_ROW, G_DEPOSITS, G_FAILED, G_RESAMPLES, G_ELAPSED,
 G_NRHS, G_X, G_REST_T, G_RESTS, G_TRAPPED, G_SUB_GRAIN, G_FOR_GOOD, G_ABOVE_SURFACE, G_TOP_MAX, G_FRESH,
 G_COUNT) = range(20)   # G_FRESH: 1 = the launch state is a fresh start whose launch hooks have not run
G_MEAN = G_COUNT + 1        # then the running means and M2 of the hop quantities (hop_quantities.NAMES)
G_M2 = G_MEAN + N_QUANTITIES
G_LAUNCH = G_M2 + N_QUANTITIES
# trajectory windows of grain 0
FIRST_WINDOW = 20           # hops
LAST_WINDOW = 20            # hops
ROWS_PER_HOP = 400          # rows of one slot (a hop that needs more is halved)


@per_program
def add_sample(g, res, scales):
    """Welford update of the grain's running statistics with one saltation hop (scales: D, U*, depth)."""
    values = hop_values(res[R_STATE], res[R_YMAX], res[R_T], res[R_STATE + 2], res[R_STATE + 3], scales[0], scales[1])
    g[G_COUNT] += 1.0
    n = g[G_COUNT]
    for q in range(N_QUANTITIES):
        delta = values[q] - g[G_MEAN + q]
        g[G_MEAN + q] += delta / n
        g[G_M2 + q] += delta * (values[q] - g[G_MEAN + q])


@per_program
def note_top(g, res, scales):
    """Keep the highest grain top (centre + D/2, m) of any flight and count the flights whose top
    rose above the water surface (scales: D, U*, depth)."""
    top = res[R_YMAX] + 0.5 * scales[0]
    g[G_TOP_MAX] = max(g[G_TOP_MAX], top)
    if top > scales[2]:
        g[G_ABOVE_SURFACE] += 1.0


def leaves_trajectory_windows(k: int) -> int:
    """The hop whose recorded trajectory leaves grain 0's windows when hop k (0-based) is
    recorded: the first FIRST_WINDOW hops stay, the last LAST_WINDOW roll (as ``keep_trajectory``
    keeps them); -1 for none. For the Python reference loop (``reference_sequence.run_hops``)."""
    j = k - LAST_WINDOW
    return j if j >= FIRST_WINDOW else -1


@per_program
def keep_trajectory(k, g, hop_traj, res, traj_first, counts_first, traj_last, counts_last, index_last):
    """Copy hop k's recorded rows (times and x made absolute) into the first or last window."""
    if k < traj_first.shape[0]:
        slot, counts = traj_first[k], counts_first
        j = k
    else:
        j = (k - traj_first.shape[0]) % traj_last.shape[0]
        slot, counts = traj_last[j], counts_last
        index_last[j] = k
    rows = int(res[R_NTRAJ])
    for r in range(rows):
        for c in range(hop_traj.shape[1]):
            slot[r, c] = hop_traj[r, c]
        slot[r, 0] += g[G_ELAPSED]
        slot[r, 1] += g[G_X]
    counts[j] = rows


@per_program
def exchange_outcome(bp, bx, g, launch, res, by_bed, rng):
    """The bed exchange after a hop that cleared the contact height: (kind, rebounds, ux, uy,
    alpha, resampled, rest). A trapped hop (it did not rise out of the pocket) deposits
    without a rebound; otherwise the bed gives the rebound, or none (a deposit). A deposited
    grain draws its rest time (inf: for good). Updates the grain's exchange counters."""
    kind = hop_kind(bx, by_bed, res[R_YMAX] - launch[1], res[R_STATE])
    rebounds, ux, uy, alpha, resampled = False, 0.0, 0.0, math.nan, 0
    if kind == TRAPPED:
        g[G_TRAPPED] += 1.0
    else:
        rebounds, ux, uy, alpha, resampled = bed_rebound(bp, res[R_STATE + 2], res[R_STATE + 3], rng)
        if kind == SUB_GRAIN:
            g[G_SUB_GRAIN] += 1.0
    rest = 0.0
    if not rebounds:
        g[G_DEPOSITS] += 1.0
        rest = draw_rest(bx, rng)
        if math.isinf(rest):
            g[G_FOR_GOOD] = 1.0
        else:
            g[G_REST_T] += rest
            g[G_RESTS] += 1.0
    return kind, rebounds, ux, uy, alpha, resampled, rest


@per_program
def advance_grain(p, cfg, bp, bx, initial, scales, g, rng, target, records, first, hop_traj,
                  traj_first, counts_first, traj_last, counts_last, index_last, work, res):
    """Advance one grain until it has made ``target`` hops, failed, or come to rest for good;
    see module docstring."""
    launch = g[G_LAUNCH:G_LAUNCH + N_STATE]
    y_c = cfg[Y_CONTACT]
    n_rec = 0
    while g[G_HOPS] < target and g[G_STATUS] == 0.0 and g[G_FOR_GOOD] == 0.0:
        if g[G_FRESH] > 0.0:
            launch_effects(launch, p, 0.0, 0.0, rng, math.inf)
            g[G_FRESH] = 0.0
        hop_refined(p, launch, cfg, hop_traj, work, res)
        g[G_NRHS] += res[R_NFEV]
        if res[R_STATUS] != OK:
            g[G_STATUS] = res[R_STATUS]
            g[G_FAIL_T] = res[R_T]
            break
        note_top(g, res, scales)
        if res[R_LAUNCH_FAILED] > 0.0:
            g[G_FAILED] += 1.0
            g[G_FAILED_ROW] += 1.0
            g[G_ELAPSED] += res[R_T]
            g[G_X] += res[R_STATE]
            if g[G_FAILED_ROW] >= MAX_FAILED_LAUNCHES:
                g[G_STATUS] = NO_SALTATION
                break
            assign(launch, initial)
            g[G_BY_BED] = 0.0
            g[G_FRESH] = 1.0
            continue
        g[G_FAILED_ROW] = 0.0
        k = int(g[G_HOPS])
        g[G_HOPS] += 1.0
        by_bed = g[G_BY_BED] > 0.0
        kind, rebounds, ux, uy, alpha, resampled, rest = exchange_outcome(bp, bx, g, launch, res, by_bed, rng)
        if kind == SALTATION:
            add_sample(g, res, scales)
        if hop_traj.shape[0] > 0:
            keep_trajectory(k, g, hop_traj, res, traj_first, counts_first, traj_last, counts_last, index_last)
        g[G_RESAMPLES] += resampled
        if n_rec < records.shape[0]:
            record_hop(records[n_rec], k, g[G_X], launch, res, by_bed, rebounds, alpha, resampled, ux, uy,
                       kind, rest)
            n_rec += 1
        if k == 0:
            record_hop(first, k, g[G_X], launch, res, by_bed, rebounds, alpha, resampled, ux, uy, kind, rest)
        g[G_ELAPSED] += res[R_T]
        g[G_X] += res[R_STATE]
        if rebounds:
            assign(launch, res, R_STATE)
            launch[0] = 0.0
            launch[1] = y_c
            launch[2] = ux
            launch[3] = uy
            g[G_BY_BED] = 1.0
            jn, jt = launch_impulse(res[R_STATE + 2], res[R_STATE + 3], ux, uy, alpha)
            launch_effects(launch, p, jn, jt, rng, res[R_T])
        else:
            assign(launch, initial)
            g[G_BY_BED] = 0.0
            g[G_FRESH] = 1.0


@per_program(parallel=True)
def advance_grains(p, cfg, bp, bx, initial, scales, grains, rngs, target, records, first,
                   traj_first, counts_first, traj_last, counts_last, index_last):
    """Advance every grain (rows of ``grains``, streams ``rngs``) to ``target`` hops, in parallel;
    grain 0's hops are recorded into the trajectory windows if they have rows."""
    for g in numba.prange(grains.shape[0]):
        work = new_work()
        res = np.zeros(N_RESULT_FIXED + N_STATE)
        rows = traj_first.shape[1] if g == 0 else 0
        hop_traj = np.zeros((rows, 1 + N_STATE))
        advance_grain(p, cfg.copy(), bp, bx, initial, scales, grains[g], rngs[g], target, records[g], first[g],
                      hop_traj, traj_first, counts_first, traj_last, counts_last, index_last, work, res)


# ---------------------------------------------------------------- Python side
def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def max_threads() -> int:
    """The most threads a run may use (numba's thread pool size, fixed at start-up)."""
    return numba.config.NUMBA_NUM_THREADS


def default_threads() -> int:
    """Threads of a run that does not say: every available core, at most numba's pool."""
    return min(available_cores(), max_threads())


@dataclass
class SequenceRun:
    """What :func:`simulate` returns: pooled statistics and moments, and the optional bounded outputs."""

    statistics: dict
    grains: np.ndarray                       # final per-grain states (G_* fields)
    moments: hq.Moments | None = None        # the hop quantities' moments, pooled in grain order
    records: np.ndarray | None = None        # (grains, hops + 1, N_RECORD) if kept
    trajectory: list = field(default_factory=list)   # grain 0: [(hop index, rows t, x, y, u, v, ...)],
                                                     # t from the first launch, x absolute
    seconds: float = 0.0                     # wall time of the compiled calls


def check_run_size(n_hops: int, grains: int, threads: int, reference: bool = False) -> None:
    """Refuse a run above MAX_TOTAL_HOPS hops (grains x (hops + 1)), MAX_REFERENCE_HOPS for the
    Python reference loop (``reference``), or with more threads than numba's pool, naming the
    command's options (InputError)."""
    total = grains * (n_hops + 1)
    limit = MAX_REFERENCE_HOPS if reference else MAX_TOTAL_HOPS
    if total > limit:
        hint = "use a compiled integrator or split it over several seeds" if reference else "split it over several seeds"
        raise InputError("--grains x --hops", f"{grains} x {n_hops + 1} = {total:.3g} hops is above the limit of "
                                              f"{limit:.0e} per run{' of the scipy reference loop' if reference else ''}; "
                                              f"{hint}")
    if not 1 <= threads <= max_threads():
        raise InputError("--threads", f"must be in [1, {max_threads()}] (the cores available), got {threads}")


def simulate(model, n_hops: int, seed: int, grains: int = 1, threads: int | None = None,
             keep_records: bool = False, record_trajectory: bool = False, progress=None,
             call_seconds: float = 0.5, first_grain: int = 0) -> SequenceRun:
    """The first hop and ``n_hops`` more of each of ``grains`` grains, in compiled code.

    ``threads`` (default: every available core, at most numba's pool) run grains in parallel;
    results do not depend on it. ``keep_records``: per-hop records of every hop (memory
    grows with hops; for tests and benchmarks). ``record_trajectory``: grain 0's first
    FIRST_WINDOW and last LAST_WINDOW hops, sampled every 0.02 D/U*. ``progress(done, total)``
    is called after each compiled call (each about ``call_seconds`` of work). Raises
    IntegrationError if a hop fails (naming the first failing grain) or a grain cannot leave
    the bed. ``first_grain``: the run holds grains ``first_grain`` .. ``first_grain + grains - 1``
    of the seed's streams, so a large ensemble split into blocks gives every grain the stream it
    has in one run (the pooled result then depends on neither the blocks nor the workers).
    """
    threads = default_threads() if threads is None else threads
    check_run_size(n_hops, grains, threads)
    program = model.compiled()
    n_state = program.n_state
    scene = model.scene
    d, ustar = model.diameter, scene.flow["ustar"]
    record_dt = 0.02 * d / ustar if record_trajectory else 0.0
    cfg = model.config(record_dt=record_dt, record_compact=True)
    bp = model.bed.parameters()
    bx = exchange_parameters(model)
    initial = model.initial_state()
    initial[0] = 0.0
    scales = np.array([d, ustar, scene.flow["depth"]])
    state = np.zeros((grains, G_LAUNCH + n_state))
    state[:, G_LAUNCH:] = initial
    state[:, G_FRESH] = 1.0
    rngs = grain_states(seed, grains, first_grain)
    first = np.zeros((grains, N_RECORD))
    rows = ROWS_PER_HOP if record_trajectory else 0
    width = 1 + n_state
    traj_first = np.zeros((FIRST_WINDOW if rows else 0, rows, width))
    traj_last = np.zeros((LAST_WINDOW if rows else 1, rows, width))
    counts_first, counts_last = np.zeros(len(traj_first), np.int64), np.zeros(len(traj_last), np.int64)
    index_last = np.full(len(traj_last), -1, np.int64)
    all_records = np.zeros((grains, n_hops + 1, N_RECORD)) if keep_records else None
    total = n_hops + 1
    numba.set_num_threads(threads)
    done, per_call, seconds = 0, 0, 0.0
    per_call = max(1, min(total, 2000 // grains))
    while done < total:
        target = min(total, done + per_call)
        records = np.zeros((grains, target - done if keep_records else 0, N_RECORD))
        t0 = time.perf_counter()
        program.module.advance_grains(model.params, cfg, bp, bx, initial, scales, state, rngs, target, records, first,
                                      traj_first, counts_first, traj_last, counts_last, index_last)
        elapsed = time.perf_counter() - t0
        seconds += elapsed
        if keep_records:
            all_records[:, done:target] = records
        _raise_on_failure(state, model._compiled_method())
        done = target
        if progress is not None:
            progress(done * grains, total * grains)
        # calls of about call_seconds each, whatever the speed of the scene
        per_call = max(1, min(total, int(per_call * call_seconds / max(elapsed, 1e-3))))
    moments = grain_moments(state)
    stats = _statistics(state, moments, first, d, model.y_contact, ustar)
    stats["free_surface"] = free_surface(int(state[:, G_ABOVE_SURFACE].sum()), int(state[:, G_HOPS].sum()
                                         + state[:, G_FAILED].sum()), float(state[:, G_TOP_MAX].max()),
                                         scene.flow["depth"])
    trajectory = []
    if record_trajectory:
        trajectory = [(k, traj_first[k, :counts_first[k]].copy()) for k in range(min(len(traj_first), total))]
        order = np.argsort(index_last)
        trajectory += [(int(index_last[j]), traj_last[j, :counts_last[j]].copy()) for j in order
                       if index_last[j] >= 0]
    return SequenceRun(statistics=stats, grains=state, moments=moments, records=all_records, trajectory=trajectory,
                       seconds=seconds)


def _raise_on_failure(state: np.ndarray, method: str) -> None:
    failed = np.flatnonzero(state[:, G_STATUS] != 0)
    if failed.size == 0:
        return
    g = int(failed[0])
    status = int(state[g, G_STATUS])
    if status == NO_SALTATION:
        raise IntegrationError(f"grain {g}: {MAX_FAILED_LAUNCHES} launches in a row fell back into the bed "
                               "before clearing the contact height: no saltation")
    raise IntegrationError(f"grain {g}, hop {int(state[g, G_HOPS])}, at t = {state[g, G_FAIL_T]:.4g} s: "
                           f"{status_text(status, method)}")


def grain_moments(state: np.ndarray) -> hq.Moments:
    """The hop quantities' moments of the grains' streaming state (G_* fields), pooled in grain order."""
    return hq.pool(hq.Moments.of_grain(g[G_COUNT], g[G_MEAN:G_MEAN + N_QUANTITIES], g[G_M2:G_M2 + N_QUANTITIES])
                   for g in state)


def _statistics(state: np.ndarray, moments: hq.Moments, first: np.ndarray, diameter: float, y_contact: float,
                ustar: float) -> dict:
    """The keys of ``reference_sequence.pooled_statistics``, from the grains' streaming state."""
    out = {"hops": int(state[:, G_COUNT].sum()), "hops_simulated": int(state[:, G_HOPS].sum()), "grains": len(state)}
    out.update(hq.statistics(moments))
    out.update(exchange_statistics(
        hops=state[:, G_HOPS].sum(), deposits=state[:, G_DEPOSITS].sum(), trapped=state[:, G_TRAPPED].sum(),
        sub_grain=state[:, G_SUB_GRAIN].sum(), failed=state[:, G_FAILED].sum(), moving_s=state[:, G_ELAPSED].sum(),
        resting_s=state[:, G_REST_T].sum(), rests=state[:, G_RESTS].sum(), for_good=state[:, G_FOR_GOOD].sum(),
        distance_m=state[:, G_X].sum(), ustar=ustar))
    out["first_hop"] = hop_from_record(first[0], diameter, y_contact).as_dict() if len(state) else None
    return out


def exchange_statistics(hops, deposits, trapped, sub_grain, failed, moving_s, resting_s, rests, for_good,
                        distance_m, ustar) -> dict:
    """The bed-exchange numbers of an ensemble from its totals: impacts (landings of hops that
    left their pocket), deposits (no rebound, or trapped) per impact, the mean rest time (s),
    the saltation fraction (time moving / time moving and resting; 0 if a grain rests for good)
    and the velocity of a moving grain in U* (distance over time moving, every hop)."""
    impacts = int(hops - trapped)
    return {
        "impacts": impacts,
        "deposits": int(deposits),
        "trapped": int(trapped),
        "sub_grain_bounces": int(sub_grain),
        "failed_launches": int(failed),
        "deposition_rate": deposits / impacts if impacts else None,
        "rests": int(rests),
        "rest_time_s": resting_s / rests if rests else None,
        "grains_at_rest_for_good": int(for_good),
        "moving_time_s": float(moving_s),
        "moving_distance_m": float(distance_m),
        "resting_time_s": float(resting_s),
        "saltation_fraction": (0.0 if for_good else float(moving_s / (moving_s + resting_s)))
                              if moving_s + resting_s > 0 else None,
        "moving_velocity_ustar": float(distance_m / moving_s / ustar) if moving_s > 0 else None,
    }
