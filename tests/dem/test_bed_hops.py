"""The mobile bed's hop tracker (dem_validation.bed_hops) on hand-made samples: contacts across
the periodic box, a hop across the periodic x, rattles and flights that took off unseen."""
from __future__ import annotations

import numpy as np
import pytest

from dem_validation.bed_hops import HopTracker, touching

D, L, W, DT = 1.0, 10.0, 4.0, 0.01


def _samples(tracker, positions):
    for n, x in enumerate(positions):
        tracker.sample(n, np.array(x, dtype=float), touching(x, D, L, W))


def test_contacts_reach_across_the_periodic_box():
    x = np.array([[0.2, 1.0, 1.0], [L - 0.7, 1.0, 1.0], [5.0, 1.0, 1.0]])
    assert touching(x, D, L, W).tolist() == [True, True, False]
    x[1, 0] = L - 0.9    # 1.1 D apart through the x boundary
    assert touching(x, D, L, W).tolist() == [False, False, False]
    x[0], x[1] = [0.2, 0.2, 1.0], [0.2, W - 0.3, 1.0]   # 0.5 D apart through the y boundary
    assert touching(x, D, L, W).tolist() == [True, True, False]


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


@pytest.mark.liggghts
def test_liggghts_counts_the_contacts_the_positions_give(tmp_path):
    """On the settled CI bed, after some steps sliding down a steep slope: a mobile grain has a
    LIGGGHTS contact (``bed_hops.contact_commands``) where another grain's centre is closer than D."""
    from dem_validation import bed_hops, fluid_forcing, mobile_bed, two_way
    from dem_validation.config import load_bedload_case
    from support import CASES

    cfg, bed = load_bedload_case(CASES / "dem_bedload_ci")
    dt = mobile_bed.time_step(cfg, two_way.design_speed(bed))
    length, width = mobile_bed.box_size(bed)
    lmp, types = mobile_bed.open_settled(cfg, bed, tmp_path, dt)
    with lmp:
        lmp.commands([fluid_forcing.hydrostatic_gravity_command("grains", bed.gravity, bed.density, bed.fluid_density,
                                                                0.5)])
        lmp.run(0, True)
        lmp.commands(bed_hops.contact_commands(50))
        lmp.run(0, True)
        mobile = types == mobile_bed.MOBILE
        for _ in range(4):
            x, counts = lmp.batch([("run", (50,)), ("gather", ("x",)), ("gather_fix", (bed_hops.CONTACT_FIX, 0))])[1:]
            geometric = touching(x, bed.diameter, length, width)
            np.testing.assert_array_equal(counts[mobile] > 0, geometric[mobile])
        assert (counts[mobile] > 0).sum() > 0.5 * mobile.sum()
