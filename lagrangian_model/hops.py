"""Successive hops of one grain: integrate to the bed, ask the bed model for the rebound, repeat.

The first hop starts from the scene's initial condition; statistics are taken over the
hops that follow it (each launched by a bed collision, or by a fresh start after a
deposition), so the artificial launch does not bias continuous-saltation numbers.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .bed import make_bed
from .errors import IntegrationError
from .hop import Hop

MAX_FAILED_LAUNCHES = 100  # in a row, before the grain is declared unable to leave the bed


@dataclass
class HopSequence:
    """The hops of one grain (the first one included) and the number of depositions."""

    hops: list[Hop]
    deposits: int = 0
    failed_launches: int = 0
    resamples: int = 0
    alphas: list = field(default_factory=list)

    def statistics(self, ustar: float) -> dict:
        """Mean and standard deviation of length/D, height/D, duration (s), velocity/U* after hop 1."""
        return pooled_statistics([self], ustar)


def pooled_statistics(sequences: list[HopSequence], ustar: float) -> dict:
    """Statistics over the hops after the first of every grain's sequence (an ensemble)."""
    later = [h for seq in sequences for h in seq.hops[1:]]
    d = later[0].diameter_m if later else 1.0

    def stat(values):
        a = np.asarray(values, dtype=float)
        if a.size == 0:
            return {"mean": None, "std": None}
        return {"mean": float(a.mean()), "std": float(a.std(ddof=1)) if len(a) > 1 else 0.0}

    deposits = sum(seq.deposits for seq in sequences)
    return {
        "hops": len(later),
        "grains": len(sequences),
        "length_D": stat([h.length_m / d for h in later]),
        "height_D": stat([h.height_m / d for h in later]),
        "duration_s": stat([h.duration_s for h in later]),
        "velocity_ustar": stat([h.mean_velocity / ustar for h in later]),
        "impact_angle_deg": stat([h.impact_angle_deg for h in later]),
        "deposits": deposits,
        "failed_launches": sum(seq.failed_launches for seq in sequences),
        "deposition_rate": deposits / max(len(later), 1),
        "first_hop": sequences[0].hops[0].as_dict(),
    }


def grain_generators(seed: int, n_grains: int) -> list[np.random.Generator]:
    """One independent random stream per grain from one seed (SeedSequence.spawn)."""
    return [np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(n_grains)]


def run_hops(model, n_hops: int, rng: np.random.Generator, record: bool = False, progress=None) -> HopSequence:
    """``n_hops`` hops after the first one; ``progress(i)`` is called after each hop if given."""
    bed = make_bed(model.scene)
    start = model.initial_state()
    seq = HopSequence(hops=[])
    state = start
    failed_in_a_row = 0
    while len(seq.hops) < n_hops + 1:
        hop = model.hop(state, record=record)
        if hop.impact[3] >= 0.0:
            # the grain fell back before clearing the contact height: it rests in the bed;
            # not a hop. A new one starts from the initial condition.
            seq.failed_launches += 1
            failed_in_a_row += 1
            if failed_in_a_row >= MAX_FAILED_LAUNCHES:
                raise IntegrationError(f"{failed_in_a_row} launches in a row fell back into the bed "
                                       "before clearing the contact height: no saltation")
            state = start.copy()
            state[0] = hop.impact[0]
            continue
        failed_in_a_row = 0
        seq.hops.append(hop)
        rebound = bed.rebound(hop.impact[2:4], rng)
        seq.resamples += rebound.resampled
        if rebound.alpha is not None:
            seq.alphas.append(rebound.alpha)
        if rebound.velocity is None:
            seq.deposits += 1
            state = start.copy()
            state[0] = hop.impact[0]
        else:
            state = np.array([hop.impact[0], model.y_contact, rebound.velocity[0], rebound.velocity[1]])
        if progress is not None:
            progress(len(seq.hops) - 1)
    return seq
