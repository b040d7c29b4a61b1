"""Comparison tables DEM vs splash model from a small ensemble."""
from __future__ import annotations

import math

import numpy as np
import pytest

from dem_validation import compare
from dem_validation.beds import row_bed
from dem_validation.impacts import ImpactSpec, run_ensemble

pytestmark = pytest.mark.liggghts


_CACHE = {}


@pytest.fixture
def ensemble(liggghts_binary, cfg, tmp_path_factory):
    """One small spin-free ensemble shared by this module's tests (run once)."""
    if "ens" not in _CACHE:
        nospin = cfg.replace(rotation=False)
        _CACHE["ens"] = run_ensemble(nospin, row_bed(nospin), ImpactSpec(math.radians(30), 1.0, 0.6, 0.4), 60, 2,
                                     tmp_path_factory.mktemp("cmp"), jobs=2)
    return _CACHE["ens"]


def test_per_impact_table_has_small_error_without_spin(ensemble):
    row = compare.per_impact(ensemble, "coulomb")
    assert row["n"] > 40 and 0.0 <= row["rms"] < 0.2


def test_distribution_table_keys_and_ks_range(ensemble):
    table = compare.distributions(ensemble, np.random.default_rng(0), n_model=2000)
    assert set(table) == set(compare.QUANTITIES)
    for entry in table.values():
        assert 0.0 <= entry["ks"] <= 1.0 and entry["dem"]["std"] >= 0.0


def test_alpha_follows_geometry_better_than_uniform(ensemble):
    verdict = compare.alpha_assumption(ensemble)
    assert verdict["ks_geometric"] < verdict["ks_uniform"]


def test_sliding_ratio_is_near_one_for_grazing_frictional_impacts(ensemble):
    verdict = compare.sliding_assumption(ensemble)
    assert verdict["applicable"] and 0.8 < verdict["ratio"]["mean"] <= 1.05
