"""The mobile bed's hop tracker (dem_validation.bed_hops) on hand-made samples: contacts across
the periodic box, a hop across the periodic x, rattles and flights that took off unseen."""
from __future__ import annotations

import numpy as np
import pytest

from dem_validation.bed_hops import HopTracker

D, L, W, DT = 1.0, 10.0, 4.0, 0.01


def _samples(tracker, positions):
    for n, x in enumerate(positions):
        tracker.sample(n, np.array(x, dtype=float))


def test_contacts_reach_across_the_periodic_box():
    t = HopTracker([True, True, True], D, L, W, DT)
    x = np.array([[0.2, 1.0, 1.0], [L - 0.7, 1.0, 1.0], [5.0, 1.0, 1.0]])
    assert t.contacts(x).tolist() == [True, True, False]
    x[1, 0] = L - 0.9    # 1.1 D apart through the x boundary
    assert t.contacts(x).tolist() == [False, False, False]


def test_a_hop_across_the_x_boundary():
    """Grain 1 leaves fixed grain 2 at x = 8.5, flies 3 samples (peak z 3.5 D) over the x boundary
    and lands on fixed grain 3 at x = 12.5 - L: length 4 D, 4 intervals, height above z_s = 1."""
    fixed = [[8.5, 2.0, 0.5], [2.5, 2.0, 0.5]]
    path = [[8.5, 2.0, 1.45], [9.5, 2.0, 2.5], [10.5 - L, 2.0, 3.5], [11.5 - L, 2.0, 2.5], [12.5 - L, 2.0, 1.45],
            [12.5 - L, 2.0, 1.45]]
    t = HopTracker([True, False, False], D, L, W, DT)
    _samples(t, [[p, *fixed] for p in path])
    [hop] = t.hops(bed_surface=2.0)
    assert hop.grain == 1
    assert hop.length == pytest.approx(4.0, abs=1e-12)
    assert hop.duration == pytest.approx(4 * DT, rel=1e-12)
    assert hop.height == pytest.approx(3.5 - 2.0 - 0.5, abs=1e-12)
    assert t.hops(bed_surface=3.0) == []   # no higher than the bed surface: a rattle


def test_a_one_sample_flight_and_an_unseen_take_off_make_no_hop():
    fixed = [[5.0, 2.0, 0.5]]
    one_sample = [[5.0, 2.0, 1.45], [5.0, 2.0, 3.0], [5.0, 2.0, 1.45]]
    t = HopTracker([True, False], D, L, W, DT)
    _samples(t, [[p, *fixed] for p in one_sample])
    assert t.flights == []
    unseen = [[5.0, 2.0, 3.0], [5.0, 2.0, 4.0], [5.0, 2.0, 3.0], [5.0, 2.0, 1.45]]
    t = HopTracker([True, False], D, L, W, DT)
    _samples(t, [[p, *fixed] for p in unseen])
    assert t.flights == []
