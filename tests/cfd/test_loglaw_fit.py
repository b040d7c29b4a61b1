"""Log-law fit on synthetic profiles (no OpenFOAM)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from lagrangian_model.errors import InputError
from scripts.openfoam.loglaw_fit import fit_loglaw, loglaw

DEPTH = 0.0464
KS = 1.235e-3


@pytest.mark.parametrize("kappa,y0,ustar", [(0.41, KS / 30.0, 0.075), (0.36, 1.0e-4, 0.05), (0.45, 2.0e-5, 0.1)])
def test_fit_recovers_exact_loglaw(kappa, y0, ustar):
    y = np.geomspace(1e-4, DEPTH, 60)
    fit = fit_loglaw(y, loglaw(y, ustar, kappa, y0), DEPTH, ustar, KS)
    assert fit["kappa"] == pytest.approx(kappa, rel=1e-10)
    assert fit["y0_m"] == pytest.approx(y0, rel=1e-9)
    assert fit["B"] == pytest.approx(math.log(KS / y0) / kappa, rel=1e-9)
    assert fit["ustar_fit"] == pytest.approx(0.41 * ustar / kappa, rel=1e-10)
    assert fit["kappa_sigma"] < 1e-9 and fit["rms_residual_m_s"] < 1e-12


def test_kappa_fixed_fit_recovers_y0_when_kappa_is_041():
    y = np.geomspace(1e-4, DEPTH, 40)
    fit = fit_loglaw(y, loglaw(y, 0.075, 0.41, 4e-5), DEPTH, 0.075, KS)
    fixed = fit["kappa_fixed_fit"]
    assert fixed["kappa"] == 0.41
    assert fixed["y0_m"] == pytest.approx(4e-5, rel=1e-10)
    assert fixed["B"] == pytest.approx(math.log(KS / 4e-5) / 0.41, rel=1e-10)


def test_band_limits_the_fit_and_is_reported():
    y = np.geomspace(1e-4, DEPTH, 60)
    u = loglaw(y, 0.075, 0.41, 4e-5)
    u[y > 0.2 * DEPTH] += 1.0  # outside the band: no effect
    fit = fit_loglaw(y, u, DEPTH, 0.075, KS, band=(0.03, 0.2))
    assert fit["kappa"] == pytest.approx(0.41, rel=1e-10)
    assert fit["band"] == [0.03, 0.2]
    assert fit["band_m"] == pytest.approx([0.03 * DEPTH, 0.2 * DEPTH])


def test_noisy_profile_gives_honest_uncertainty():
    rng = np.random.default_rng(1)
    y = np.geomspace(1e-4, DEPTH, 200)
    u = loglaw(y, 0.075, 0.41, 4e-5) + rng.normal(0.0, 0.01, y.size)
    fit = fit_loglaw(y, u, DEPTH, 0.075, KS)
    assert abs(fit["kappa"] - 0.41) < 4 * fit["kappa_sigma"]
    assert 0 < fit["kappa_sigma"] < 0.05


def test_too_few_points_in_band_names_the_key():
    y = np.linspace(0.002, DEPTH, 5)
    with pytest.raises(InputError, match="openfoam.fit_band"):
        fit_loglaw(y, loglaw(y, 0.075, 0.41, 4e-5), DEPTH, 0.075, KS)
