"""Mean impulse over the contact angle (seed eq. 23, Table 1, Figs. 2-3)."""
import math

import numpy as np
import pytest

from lagrangian_model.mean_impulse import impulse_curve, mean_impulse, sphere_mass

M = 3.48e-6                       # kg, the seed's 0.00348 g
V1, V2 = (1.25, 0.485), (1.30, -0.20)
V0 = np.subtract(V1, V2)
PHI = math.degrees(math.atan2(V0[1], V0[0]))      # 94.17 deg: direction of V0
# seed Table 1 as printed (units as printed, "g m/s")
TABLE1 = {(1.0, 0.2): (0.373, 0.402), (1.0, 0.4): (0.28, 0.469), (1.0, 0.6): (0.187, 0.536),
          (0.2, 0.2): (0.224, 0.241), (0.2, 0.4): (0.168, 0.282), (0.2, 0.6): (0.112, 0.322)}


def test_seed_mass_is_a_quartz_sphere():
    assert sphere_mass(1.36e-3, 2640.0) == pytest.approx(M, rel=2e-3)


@pytest.mark.parametrize("e", [0.0, 0.2, 0.6, 1.0])
@pytest.mark.parametrize("v1,v2", [(V1, V2), ((0.3, -1.0), (0.0, 0.0)), ((-2.0, 0.5), (1.0, 1.5))])
def test_frictionless_approach_mean_is_half_head_on(e, v1, v2):
    """Over the approach half circle, J_mean = -mu (1 + e) V0 / 2 (closed form)."""
    J = mean_impulse(M, M, v1, v2, e, 0.0, alpha_range="approach")
    expected = -(M / 2) * (1 + e) * np.subtract(v1, v2) / 2
    assert np.allclose(J, expected, rtol=1e-7, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("f", [0.2, 0.4, 0.6])
def test_table1_restitution_scaling_paper_model(f):
    """Table 1: e = 0.2 row = 0.6 x e = 1 row, i.e. (1 + e) scaling, as eqs. 19-20 give."""
    ratio = mean_impulse(M, M, V1, V2, 0.2, f, "paper") / mean_impulse(M, M, V1, V2, 1.0, f, "paper")
    assert np.allclose(ratio, 1.2 / 2.0, rtol=1e-12)
    printed = np.divide(TABLE1[(0.2, f)], TABLE1[(1.0, f)])
    assert np.allclose(printed, 0.6, atol=0.0035)     # printed to 3 digits


def test_coulomb_cap_breaks_restitution_scaling():
    """With the stick cap (independent of e) the (1 + e) scaling is lost."""
    ratio = mean_impulse(M, M, V1, V2, 0.2, 0.6, "coulomb") / mean_impulse(M, M, V1, V2, 1.0, 0.6, "coulomb")
    assert np.all(np.abs(ratio - 0.6) > 0.01)


def test_paper_model_is_linear_in_f():
    """Table 1 is linear in f; so is the paper model (the tangential term is f |J_n| t)."""
    J = [mean_impulse(M, M, V1, V2, 1.0, f, "paper") for f in (0.2, 0.4, 0.6)]
    assert np.allclose(J[1] - J[0], J[2] - J[1], rtol=1e-10)


def test_table1_magnitudes_are_not_reproduced():
    """Documented discrepancy (docs/seed-paper-check.md): our frictionless mean is
    (0.085, -1.192) x 1e-6 N s, the table's f -> 0 extrapolation (0.466, 0.335)."""
    J0 = mean_impulse(M, M, V1, V2, 1.0, 0.0) * 1e6
    assert np.allclose(J0, [0.0850, -1.1919], atol=5e-4)
    printed0 = 2 * np.array(TABLE1[(1.0, 0.2)]) - np.array(TABLE1[(1.0, 0.4)])
    assert np.allclose(printed0, [0.466, 0.335], atol=1e-3)


def test_quadrature_converged():
    a = mean_impulse(M, M, V1, V2, 0.6, 0.4, "coulomb", n_points=20001)
    b = mean_impulse(M, M, V1, V2, 0.6, 0.4, "coulomb", n_points=160001)
    assert np.allclose(a, b, rtol=1e-7, atol=1e-7 * np.abs(b).max())


def _crossings(alpha, y):
    i = np.flatnonzero(np.diff(np.sign(y)) != 0)
    return np.degrees(alpha[i] - y[i] * (alpha[i + 1] - alpha[i]) / (y[i + 1] - y[i])) - 180.0  # seed angle


def test_fig2_max_normal_impulse_where_n_parallel_to_V0():
    a, J = impulse_curve(M, M, V1, V2, 1.0, 0.0, n_points=360001)
    seed_angle = math.degrees(a[np.argmax(np.hypot(J[:, 0], J[:, 1]))]) - 180.0
    assert seed_angle == pytest.approx(PHI, abs=1e-3)
    assert seed_angle == pytest.approx(94.5, abs=0.5)           # the seed's value


def test_fig2_frictionless_jx_changes_sign_at_90():
    a, J = impulse_curve(M, M, V1, V2, 1.0, 0.0, n_points=36001)
    crossings = _crossings(a, J[:, 0])
    assert crossings[-1] == pytest.approx(90.0, abs=1e-6)
    assert crossings[0] == pytest.approx(PHI - 90.0, abs=1e-2)  # contact stops (n . V0 = 0)


@pytest.mark.parametrize("friction,expected", [("paper", math.degrees(math.atan(1 / 0.4))),   # 68.20
                                               ("coulomb", 85.78)])
def test_fig2_jx_sign_change_with_friction(friction, expected):
    """The seed says 50.6 deg for f = 0.4; neither friction model gives that (see docs)."""
    a, J = impulse_curve(M, M, V1, V2, 1.0, 0.4, friction, n_points=36001)
    assert _crossings(a, J[:, 0])[-1] == pytest.approx(expected, abs=0.01)
