"""Fixtures for the LIGGGHTS tests: the run store and the default DEM case."""
from __future__ import annotations

import pytest

from dem_validation.config import load_impact_case


@pytest.fixture
def runs_dir(session_run_store):
    """The session's run store (tests/conftest.py): calibrations and beds are cached there."""
    return session_run_store


@pytest.fixture
def cfg():
    """The DEM case of cases/dem_impact."""
    return load_impact_case()
