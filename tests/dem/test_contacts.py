"""Contact-history bookkeeping on a synthetic contact table (no LIGGGHTS)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from dem_validation.contacts import history
from dem_validation.dumps import CONTACT_COLUMNS


def _table(rows):
    table = {name: np.array([r.get(name, 0.0) for r in rows]) for name in CONTACT_COLUMNS}
    for key in ("id1", "id2", "periodic"):
        table[key] = table[key].astype(int)
    table["step"] = np.array([r["step"] for r in rows])
    return table


@pytest.mark.parametrize("bed_x", [0.0, 0.01])   # 0.01: the bed grain's image across a periodic x boundary
def test_alpha_uses_the_nearest_periodic_image(bed_x):
    d = 1e-3
    alpha = math.radians(100.0)
    me = np.array([d * math.cos(alpha), 0.0, d * math.sin(alpha)]) % np.array([0.01, 1.0, 1.0])
    rows = [dict(step=s, id1=1, id2=2, x1=bed_x, x2=me[0], z2=me[2], fz=-1e-3) for s in (10, 11, 12)]
    h = history(_table(rows), 2, 1e-6, 1e-7, 100, periods=(0.01, None))
    assert math.degrees(h.alpha) == pytest.approx(100.0)
    assert math.degrees(h.alpha_impulse) == pytest.approx(100.0)
    assert h.contacts == 1 and not h.overlapping and not h.in_contact_at_end


def test_two_separate_contacts_are_counted():
    rows = [dict(step=s, id1=2, id2=j, z1=1e-3) for s, j in ((5, 1), (6, 1), (20, 3), (21, 3))]
    h = history(_table(rows), 2, 1e-6, 1e-7, 100)
    assert h.contacts == 2 and h.first_grain == 1
