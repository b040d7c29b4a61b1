"""Hops of the mobile bed's grains (``two_way``), by the rules of the fluid-forced DEM saltation's
hop extraction (``saltation``), SI.

A grain is in contact at a sample when it touches another grain (mobile or fixed, across the
periodic x and y: centres closer than D), as LIGGGHTS's ``compute contact/atom`` counts it
(:func:`contact_commands`; :func:`touching` is the same test from the positions). A hop is a
flight between two contact periods: take-off at the last sample in contact, landing at the
first sample in contact again; its length is the
streamwise travel (x unwrapped across the periodic box), its duration the time between those
samples, its height the peak centre height of the samples in flight above the bed surface
minus D/2; a flight of fewer than 2 samples or of no positive height is a rattle, not a hop
(as ``saltation``'s hops). The samples are the coupling intervals of the run, not the 5-step
contact dump of ``saltation``: contacts shorter than an interval are missed, so a hop may be two
joined by a graze, and take-off and landing are known to an interval.

Heights need the bed surface, known at the end of a run: flights are kept with their peak
centre height and measured by :meth:`HopTracker.hops`.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .saltation import DemHop

UNSEEN = -(2**62)   # flight samples of a grain whose take-off came before the first sample
CONTACT_FIX = "contact_count"


def contact_commands(every: int) -> list[str]:
    """LIGGGHTS commands that keep each grain's number of contacts in the per-atom fix
    CONTACT_FIX, refreshed every ``every`` steps (give them after a first run: ``fix store/state``
    of a compute defined before the neighbour lists exist ends LIGGGHTS with a segmentation fault)."""
    return ["compute contacts all contact/atom", f"fix {CONTACT_FIX} all store/state {int(every)} c_contacts"]


def touching(x, diameter: float, length: float, width: float) -> np.ndarray:
    """Per grain: whether another grain's centre is closer than ``diameter`` (m), for centres
    ``x`` (n, 3) m in a box periodic in x and y (``length``, ``width`` m)."""
    period = np.array([length, width])
    x = np.asarray(x, dtype=float)
    top = float(x[:, 2].max() - x[:, 2].min()) + 2.0 * diameter
    wrapped = np.column_stack([np.mod(x[:, :2], period), x[:, 2] - x[:, 2].min()])
    wrapped[:, :2] = np.where(wrapped[:, :2] >= period, 0.0, wrapped[:, :2])   # mod rounding up to the period
    pairs = cKDTree(wrapped, boxsize=[*period, 4.0 * top]).query_pairs(diameter, output_type="ndarray")
    out = np.zeros(len(x), dtype=bool)
    out[pairs.ravel()] = True
    return out


class HopTracker:
    """Flights of the grains where ``tracked`` (boolean per grain, ID order) in a box periodic in
    x and y (``length``, ``width`` m) of grains of ``diameter`` m, sampled every ``interval`` s."""

    def __init__(self, tracked, diameter: float, length: float, width: float, interval: float):
        self.tracked = np.flatnonzero(np.asarray(tracked, dtype=bool))
        self.d, self.period, self.interval = diameter, np.array([length, width]), interval
        n = self.tracked.size
        self.in_contact = np.ones(n, dtype=bool)     # every grain starts at rest on the bed
        self.take_off = np.zeros(n, dtype=np.int64)  # sample of the last contact
        self.x_take_off = np.zeros(n)
        self.peak = np.full(n, -np.inf)
        self.samples_in_flight = np.zeros(n, dtype=np.int64)
        self.x_last = None
        self.unwrap = np.zeros(n)
        self.flights: list[tuple[int, float, float, float]] = []   # (grain ID, length m, duration s, peak z m)

    def sample(self, n: int, x, in_contact) -> None:
        """Sample ``n`` (counted in intervals) with the grains at ``x`` (n, 3) m and whether each
        touches another (``in_contact``, boolean), ID order."""
        x = np.asarray(x, dtype=float)
        xs, z = x[self.tracked, 0], x[self.tracked, 2]
        if self.x_last is not None:
            self.unwrap += self.period[0] * np.round((self.x_last - xs) / self.period[0])
        first = self.x_last is None
        self.x_last = xs
        xu = xs + self.unwrap
        now = np.asarray(in_contact, dtype=bool)[self.tracked]
        flying = ~now
        if first:   # the first sample: a grain in flight took off unseen and makes no hop
            self.samples_in_flight[flying] = UNSEEN
            self.in_contact = now.copy()
        leaving = flying & self.in_contact
        landing = now & ~self.in_contact
        for i in np.flatnonzero(landing):
            if self.samples_in_flight[i] >= 2:
                self.flights.append((int(self.tracked[i] + 1), float(xu[i] - self.x_take_off[i]),
                                     float((n - self.take_off[i]) * self.interval), float(self.peak[i])))
        self.peak[flying] = np.maximum(np.where(leaving[flying], -np.inf, self.peak[flying]), z[flying])
        self.samples_in_flight[leaving] = 0
        self.samples_in_flight[flying] += 1
        self.in_contact = now
        self.take_off = np.where(now, n, self.take_off)
        self.x_take_off = np.where(now, xu, self.x_take_off)

    def hops(self, bed_surface: float) -> list[DemHop]:
        """The flights of positive height above ``bed_surface`` (m) as ``saltation.DemHop``."""
        out = []
        for grain, length, duration, peak in self.flights:
            height = peak - bed_surface - 0.5 * self.d
            if height > 0.0:
                out.append(DemHop(grain, length, height, duration))
        return out
