"""Terminal settling: a grain falling through still water reaches the force-balance velocity."""
import math

import pytest
from scipy.optimize import brentq

from lagrangian_model.drag_laws import drag_coefficient
from lagrangian_model.model import SaltationModel
from lagrangian_model.scene import scene_from_dict


def settling_velocity(d, rho_s, rho, nu, g, law):
    """Solve (rho_s - rho) g = 3/4 C_D(Re) rho w^2 / D for w (m/s)."""
    def balance(w):
        re = w * d / nu
        return 0.75 * drag_coefficient(re, law) * rho * w * w / d - (rho_s - rho) * g
    return brentq(balance, 1e-9, 10.0, xtol=1e-14)


@pytest.mark.parametrize("law", ["schiller_naumann", "cheng2009", "morsi_alexander"])
@pytest.mark.parametrize("diameter", [1e-4, 2.47e-3, 2e-2])
def test_terminal_settling_matches_force_balance(law, diameter):
    scene = scene_from_dict({
        "grain": {"diameter": diameter},
        "flow": {"ustar": 1e-12, "depth": 50.0},                # still water
        "initial": {"height_D": 2000.0, "u_ustar": 0.0, "v_ustar": 0.0},
        "effects": {"names": ["drag", "gravity", "added_mass"], "drag": {"law": law}},
        "integrator": {"t_max": 100.0},
    })
    hop = SaltationModel(scene).hop(rtol=1e-10)
    w = settling_velocity(diameter, 2640.0, 1000.0, 1e-6, 9.81, law)
    assert -hop.impact[3] == pytest.approx(w, rel=1e-7)
    assert abs(hop.impact[2]) < 1e-9


def test_stokes_limit_for_fine_silt():
    d = 2e-5
    w_stokes = (2640.0 - 1000.0) * 9.81 * d * d / (18 * 1e-3)
    w = settling_velocity(d, 2640.0, 1000.0, 1e-6, 9.81, "schiller_naumann")
    assert w == pytest.approx(w_stokes, rel=0.01)
    assert math.isfinite(w)
