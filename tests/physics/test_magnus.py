"""The ``magnus`` effect (effects/magnus.py): spin state, Rubinow-Keller lift, Stokes spin
relaxation, rebound spin from the bed's tangential impulse, and finiteness over the hard box."""
import math
from pathlib import Path

import numpy as np
import pytest

from lagrangian_model import compiled_sequences as sequences
from lagrangian_model.collision import impulse
from lagrangian_model.beds.base import launch_impulse
from lagrangian_model.errors import IntegrationError
from lagrangian_model.effects.magnus import Magnus, magnus_launch, magnus_spin_rates, oesterle_bui_dinh, rubinow_keller
from lagrangian_model.reference_sequence import run_hops
from lagrangian_model.model import SaltationModel
from lagrangian_model.random_streams import StreamGenerator, grain_states
from lagrangian_model.scene import default_scene, load_case, scene_from_dict
from lagrangian_model.compiled_sequences import H_ALPHA, H_IMPACT_U, H_IMPACT_V, H_REBOUND_U, H_REBOUND_V, H_REBOUNDS
from lagrangian_model.threshold import critical_ustar

CASES = Path(__file__).resolve().parents[2] / "cases"
SEED = ["drag", "lift", "added_mass", "gravity"]
RHO, RHO_S, NU = 1000.0, 2640.0, 1e-6


def magnus_scene(base=None, **options):
    """The scene with magnus added; the low-Reynolds-number laws unless ``options`` say otherwise."""
    options = {"law": "rubinow_keller", "torque": "stokes", **options}
    base = base or default_scene()
    return base.replace({"effects": {"names": list(base.effect_names) + ["magnus"], "magnus": options}})


def test_force_in_uniform_flow_is_rubinow_keller_with_the_golf_ball_sign():
    eff = Magnus(magnus_scene())
    p, d = eff.parameters(), eff.scene.grain["diameter"]
    a = d / 2
    omega, speed = 300.0, 0.4          # back spin (counter-clockwise) for motion in +x
    s = np.array([0.0, 0.01, speed, 0.0, omega])   # still fluid, uniform (dU/dy = 0)
    fx, fy, sp = rubinow_keller(None, None, 0.0, s, 0.0, 0.0, 0.0, p, 0, 4)
    volume = 4.0 / 3.0 * math.pi * a**3
    assert fy > 0 and sp == 0.0        # a golf ball with back spin is lifted
    assert fy * volume == pytest.approx(math.pi * a**3 * RHO * omega * speed, rel=1e-12)   # F = pi a^3 rho Omega V
    assert fx == 0.0
    # grain at rest in a stream (V = u_p - u_f = -U x): the force turns with V
    fx, fy, _ = rubinow_keller(None, None, 0.0, np.array([0.0, 0.01, 0.0, 0.0, omega]), speed, 0.0, 0.0, p, 0, 4)
    assert fy * volume == pytest.approx(-math.pi * a**3 * RHO * omega * speed, rel=1e-12)
    # a falling grain with back spin drifts: Omega z x (0, -w) = (Omega w, 0)
    fx, fy, _ = rubinow_keller(None, None, 0.0, np.array([0.0, 0.01, 0.0, -speed, omega]), 0.0, 0.0, 0.0, p, 0, 4)
    assert fx * volume == pytest.approx(math.pi * a**3 * RHO * omega * speed, rel=1e-12) and fy == 0.0
    half = Magnus(magnus_scene(coefficient=0.5)).parameters()
    assert half[0] == pytest.approx(0.5 * p[0], rel=1e-15)


def test_the_model_applies_it_to_the_spin_relative_to_the_fluid_rotation():
    plain = SaltationModel(default_scene())
    model = SaltationModel(magnus_scene())
    y = 3e-3
    uf, dudy = type(model.profile).kernel(y, model.profile.params)
    u, v = 0.3, -0.1
    m_eff = model.mass_per_volume
    base = plain.acceleration([0.0, y, u, v])[2:4]
    for omega in (-400.0, 0.0, 250.0):
        extra = model.acceleration([0.0, y, u, v, omega])[2:4] - base
        relative = omega + 0.5 * dudy      # the fluid rotates at -dU/dy / 2
        expected = 0.75 * RHO * relative * np.array([-v, u - uf]) / m_eff
        assert extra == pytest.approx(expected, rel=1e-9, abs=1e-12 * np.abs(base).max())
    # spinning with the fluid: no Magnus force
    extra = model.acceleration([0.0, y, u, v, -0.5 * dudy])[2:4] - base
    assert np.abs(extra).max() < 1e-12 * np.abs(base).max()
    # a top-spinning grain lagging the flow is lifted (saltation)
    assert u < uf
    assert model.acceleration([0.0, y, u, 0.0, -400.0])[3] > plain.acceleration([0.0, y, u, 0.0])[3]


def test_oesterle_bui_dinh_is_their_fit_and_rubinow_keller_at_low_reynolds_number():
    eff = Magnus(magnus_scene(law="oesterle_bui_dinh"))
    p, d = eff.parameters(), eff.scene.grain["diameter"]
    a, volume = d / 2, math.pi * d**3 / 6
    omega = -300.0
    for vx, vy in [(-0.2, 0.05), (-0.02, -0.01), (0.1, 0.0)]:
        s = np.array([0.0, 0.01, vx, vy, omega])
        fx, fy, sp = oesterle_bui_dinh(None, None, 0.0, s, 0.0, 0.0, 0.0, p, 0, 4)
        speed = math.hypot(vx, vy)
        spin, re = a * abs(omega) / speed, speed * d / NU
        cl = 0.45 + (2 * spin - 0.45) * math.exp(-0.075 * spin**0.4 * re**0.7)
        magnitude = 0.5 * RHO * cl * math.pi * a**2 * speed**2 / volume
        rk = np.array(rubinow_keller(None, None, 0.0, s, 0.0, 0.0, 0.0, p, 0, 4)[:2])
        assert math.hypot(fx, fy) == pytest.approx(magnitude, rel=1e-12)
        assert np.dot([fx, fy], rk) > 0 and abs(fx * vx + fy * vy) < 1e-12 * magnitude * speed   # same side, normal to V
        assert sp == 0.0
    # Re_p -> 0 (a very viscous fluid): Rubinow & Keller
    slow = eff.parameters().copy()
    slow[5] = 1e3                                    # NU
    s = np.array([0.0, 0.01, -0.2, 0.05, omega])
    assert oesterle_bui_dinh(None, None, 0.0, s, 0.0, 0.0, 0.0, slow, 0, 4)[:2] == pytest.approx(
        rubinow_keller(None, None, 0.0, s, 0.0, 0.0, 0.0, slow, 0, 4)[:2], rel=1e-3)
    # no spin or no relative velocity: no force, and finite
    for state in ([0.0, 0.01, -0.2, 0.05, 0.0], [0.0, 0.01, 0.0, 0.0, omega]):
        assert oesterle_bui_dinh(None, None, 0.0, np.array(state), 0.0, 0.0, 0.0, p, 0, 4) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("omega,factor", [(2.0, 1.0), (100.0, None)])
def test_dennis_torque_is_stokes_below_re_32_and_their_coefficient_above(omega, factor):
    eff = Magnus(magnus_scene(torque="dennis"))
    p, d = eff.parameters(), eff.scene.grain["diameter"]
    re = d * d * omega / NU
    if factor is None:
        assert 32 < re < 1000
        factor = (12.9 / math.sqrt(re) + 128.4 / re) / (64 * math.pi / re)      # C_R / C_R,Stokes
    else:
        assert re < 31
    a, b = np.zeros(5), np.zeros(5)
    magnus_spin_rates(None, None, 0.0, np.array([0.0, 0.01, 0.0, 0.0, omega]), 0.0, 0.0, 0.0, p, 0, 4, a, b)
    assert b[4] == pytest.approx(factor * 60 * RHO * NU / (2640.0 * d * d), rel=1e-12) and a[4] == 0.0


@pytest.mark.parametrize("method", ["dopri5", "rk4", "exponential", "rosenbrock"])
def test_spin_decays_at_the_stokes_rate(method):
    d = 1e-3
    scene = magnus_scene(scene_from_dict({
        "grain": {"diameter": d}, "flow": {"ustar": 1e-12, "depth": 50.0},     # still water
        "initial": {"height_D": 15.0, "u_ustar": 0.0, "v_ustar": 0.0},
        "effects": {"names": SEED}, "integrator": {"t_max": 100.0}}))   # lift is nil in still water; the
    # seed's effects make this the program of the other magnus tests (one compilation less per method)
    model = SaltationModel(scene)
    omega0 = 200.0
    rtol = 1e-10 if method == "dopri5" else 1e-8
    hop = model.hop(state=[0.0, 15.0 * d, 0.0, 0.0, omega0], method=method, rtol=rtol, dt=1e-4)
    a = d / 2
    rate = 8 * math.pi * RHO * NU * a**3 / (0.4 * RHO_S * 4 / 3 * math.pi * a**3 * a**2)   # torque / I per Omega
    assert rate == pytest.approx(60 * RHO * NU / (RHO_S * d * d), rel=1e-12)
    assert 10.0 > hop.duration_s * rate > 2.0                # decayed well past its first e-folding
    # measured: 4e-11 (rosenbrock 3e-9); the fluid's rotation in still water is ~1e-10 rad/s
    assert hop.impact[4] == pytest.approx(omega0 * math.exp(-rate * hop.duration_s), rel=1e-8)


def test_rebound_spin_from_the_tangential_impulse():
    d = default_scene().grain["diameter"]
    p = Magnus(magnus_scene()).parameters()
    # flat bed, grain sliding in +x: friction pushes back (jt < 0) and gives top spin
    jn, jt = launch_impulse(1.0, -1.0, 0.36, 0.6, math.nan)
    s = np.array([0.0, 0.0, 0.36, 0.6, 77.0])
    magnus_launch(s, 4, p, 0, jn, jt, np.zeros(4, np.uint64), 0.1)
    assert s[4] == pytest.approx(5 * (-0.64) / d, rel=1e-12) and s[4] < 0     # "bed": 5 jt / D
    s[4] = 77.0
    magnus_launch(s, 4, Magnus(magnus_scene(rebound_spin="add")).parameters(), 0, jn, jt, np.zeros(4, np.uint64), 0.1)
    assert s[4] == pytest.approx(77.0 + 5 * (-0.64) / d, rel=1e-12)
    s[4] = 0.0
    magnus_launch(s, 4, p, 0, 0.0, 0.0, np.zeros(4, np.uint64), math.inf)      # a fresh start keeps 0
    assert s[4] == 0.0


def test_a_sticking_coulomb_spin_rebound_leaves_the_contact_point_at_rest():
    """coulomb_spin's sticking impulse (2/7 of the slip, a fixed bed grain) with the spin 5 jt / D:
    the contact point of the launched grain does not slip (the bed model and the spin agree)."""
    d = 2e-3
    v0, alpha = np.array([1.0, -0.6]), math.radians(100.0)
    J = impulse(1.0, v0, alpha, 0.6, 5.0, "coulomb_spin")      # f = 5: the sticking limit applies
    v1 = v0 + J
    jn, jt = launch_impulse(v0[0], v0[1], v1[0], v1[1], alpha)
    s = np.array([0.0, 0.0, v1[0], v1[1], 0.0])
    magnus_launch(s, 4, Magnus(magnus_scene(base=default_scene().replace({"grain": {"diameter": d}}))).parameters(),
                  0, jn, jt, np.zeros(4, np.uint64), 0.1)
    e_t = np.array([math.sin(alpha), -math.cos(alpha)])
    slip = v1 @ e_t + s[4] * d / 2       # contact point r = -(D/2) e_n: omega z x r = omega D/2 e_t
    assert abs(slip) < 1e-12 * np.hypot(*v0)
    assert v0 @ e_t > 0 and s[4] < 0     # it arrived sliding downstream, it leaves with top spin


def test_sequences_launch_with_the_rebound_spin():
    model = SaltationModel(magnus_scene())
    n, seed = 20, 2
    run = sequences.simulate(model, n, seed, keep_records=True)
    rec = run.records[0]
    ref = run_hops(model, n, StreamGenerator(grain_states(seed, 1)[0]))
    checked = 0
    d = model.diameter
    for k in range(n):
        if rec[k, H_REBOUNDS]:
            jn, jt = launch_impulse(rec[k, H_IMPACT_U], rec[k, H_IMPACT_V], rec[k, H_REBOUND_U], rec[k, H_REBOUND_V],
                                    rec[k, H_ALPHA])
            assert ref.hops[k + 1].launch[4] == pytest.approx(5 * jt / d, rel=1e-6)
            checked += 1
        else:
            assert ref.hops[k + 1].launch[4] == 0.0
    assert checked > n // 2


LAWS = {"Rubinow-Keller, Stokes torque": {}, "Oesterle-Bui Dinh, Dennis torque": {"law": "oesterle_bui_dinh",
                                                                                 "torque": "dennis"}}


@pytest.mark.parametrize("options", list(LAWS.values()), ids=list(LAWS))
def test_run4_hop_with_magnus_is_finite_and_differs(options):
    scene = load_case(CASES / "lee_hsu_run4")
    plain, spun = SaltationModel(scene).hop(), SaltationModel(magnus_scene(scene, **options)).hop()
    assert np.all(np.isfinite(spun.impact)) and spun.duration_s > 0
    assert abs(spun.length_m / plain.length_m - 1) > 1e-3
    # the grain starts without spin and is spun up towards the fluid's (clockwise) rotation
    assert spun.impact[4] < 0


def hard_scene(diameter, stage=3.0, **options):
    ustar = stage * critical_ustar(diameter, 2.64, 1e-6)
    y0 = diameter * math.exp(-0.41 * 8.5)
    return magnus_scene(scene_from_dict({
        "grain": {"diameter": diameter},
        "flow": {"ustar": ustar, "roughness": diameter, "depth": max(0.05, 20 * diameter)},
        "initial": {"height_D": y0 / diameter + 1e-6},
        "integrator": {"method": "exponential", "rtol": 1e-6}}), **options)


@pytest.mark.parametrize("options", list(LAWS.values()), ids=list(LAWS))
@pytest.mark.parametrize("diameter", [2e-4, 1e-5, 1.5e-2], ids=["fine sand", "10 um", "gravel"])
def test_stiff_box_stays_finite_from_the_roughness_height(diameter, options):
    model = SaltationModel(hard_scene(diameter, **options))
    for method in ("exponential", "rosenbrock"):
        try:
            hop = model.hop(method=method)
        except IntegrationError as err:
            # A 10 um grain launched at the roughness height rises to where lift balances its
            # weight (0.127 D, below the contact height) and hovers there, with or without
            # magnus: the driver ends the flight where v crosses 0 if round-off makes it cross,
            # else at t_max ("stays in suspension"). Anything else (non-finite) fails.
            assert diameter < 1e-4 and "suspension" in str(err)
            continue
        assert np.all(np.isfinite(hop.impact)) and np.isfinite(hop.peak_y_m) and hop.duration_s > 0
    if diameter >= 1e-4:   # a 10 um grain launched at the roughness height never clears the contact
        seq = run_hops(model, 5, np.random.default_rng(0))   # height, with or without magnus: no sequence
        assert all(np.all(np.isfinite(h.impact)) for h in seq.hops)
