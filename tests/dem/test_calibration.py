"""Head-on impacts on a frozen grain realise the requested restitution."""
from __future__ import annotations

import pytest

from dem_validation.calibration import head_on, input_restitution

pytestmark = pytest.mark.liggghts


@pytest.mark.parametrize("e", [0.9, 0.6])
def test_head_on_realises_requested_restitution_within_one_percent(liggghts_binary, cfg, tmp_path, e):
    e_in = input_restitution(cfg, e, 1.0)
    result = head_on(cfg.replace(calibrate_restitution=False), e_in, 0.0, 1.0, tmp_path)
    assert abs(result.e_realised / e - 1.0) < 0.01
    assert result.dt_fraction == pytest.approx(0.02)
    assert result.dt_fraction_liggghts < 0.05   # LIGGGHTS' own Hertz-time estimate agrees roughly


def test_uncalibrated_hertz_is_within_one_percent_at_e_09(liggghts_binary, cfg, tmp_path):
    result = head_on(cfg.replace(calibrate_restitution=False), 0.9, 0.0, 1.0, tmp_path)
    assert abs(result.relative_error) < 0.01
