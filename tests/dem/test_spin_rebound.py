"""The spin-aware Coulomb variant against hand values (no LIGGGHTS)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from dem_validation.spin_rebound import rebound_with_spin
from lagrangian_model.splash import rebound_velocity


def test_equals_coulomb_when_sliding_throughout():
    v0 = np.array([math.cos(0.2), -math.sin(0.2)])      # grazing: slides throughout
    alpha = math.radians(80.0)
    np.testing.assert_allclose(rebound_with_spin(v0, alpha, 0.6, 0.1, math.inf),
                               rebound_velocity(v0, alpha, 0.6, 0.1, math.inf, "coulomb"), atol=1e-12)


def test_sticking_keeps_five_sevenths_of_the_tangential_velocity():
    alpha = math.radians(120.0)
    t = np.array([-math.sin(alpha), math.cos(alpha)])
    n = -np.array([math.cos(alpha), math.sin(alpha)])
    v0 = 1.0 * n + 0.3 * t                                # approaching, small slip, large friction
    out = rebound_with_spin(v0, alpha, 0.5, 5.0, math.inf)
    assert out @ t == pytest.approx(0.3 * 5.0 / 7.0)
    assert out @ n == pytest.approx(-0.5)
