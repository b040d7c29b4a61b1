"""Hop bookkeeping: failed launches, contacts inside a step, the scipy backend, offsets, records."""
import json
import math

import numpy as np
import pytest

from lagrangian_model.errors import IntegrationError
from lagrangian_model.reference_sequence import run_hops
from lagrangian_model.model import SaltationModel
from lagrangian_model.scene import load_case, scene_from_dict
from scripts.scene_options import DEFAULT_CASE
from support import run_cli


@pytest.fixture(scope="module")
def run4():
    return SaltationModel(load_case(DEFAULT_CASE))


def weak_launch_scene(bed="splash"):
    # launched below the contact height, too slowly to clear it, and no lift to help
    return scene_from_dict({"initial": {"height_D": 0.3, "u_ustar": 1.0, "v_ustar": 0.05},
                            "effects": {"names": ["drag", "added_mass", "gravity"]}, "bed": {"model": bed}})


@pytest.mark.parametrize("method", ["dopri5", "exponential", "scipy_rk45"])
def test_a_launch_that_never_clears_the_bed_is_not_a_hop(method):
    model = SaltationModel(weak_launch_scene())
    hop = model.hop(method=method, rtol=1e-8)
    assert not hop.cleared_bed
    assert hop.impact[3] == 0.0 and hop.impact[1] < model.y_contact


@pytest.mark.parametrize("bed", ["flat", "splash"])
def test_hops_refuse_to_invent_saltation_from_failed_launches(bed):
    with pytest.raises(IntegrationError, match="no saltation"):
        run_hops(SaltationModel(weak_launch_scene(bed)), 5, np.random.default_rng(0))


def test_contact_inside_a_step_is_found(run4):
    # a shallow dip: the grain goes below the contact height and lift lifts it again within
    # one large step; the contact must be where a fine-step run finds it
    d = run4.diameter
    state = np.array([0.0, 0.501 * d, 0.05, -0.005454])
    coarse = run4.hop(state, rtol=1e-6)
    fine = run4.hop(state, rtol=1e-6, h_max=1e-6)
    reference = run4.hop(state, method="scipy_rk45", rtol=1e-10)
    assert coarse.duration_s == pytest.approx(fine.duration_s, rel=1e-5)
    assert coarse.duration_s == pytest.approx(reference.duration_s, rel=1e-5)


@pytest.mark.parametrize("method", ["scipy_rk45", "scipy_lsoda"])
def test_scipy_backend_hops_from_the_contact_height(run4, method):
    state = np.array([0.0, run4.y_contact, 0.3, 0.15])
    ours = run4.hop(state, rtol=1e-10)
    theirs = run4.hop(state, method=method, rtol=1e-10)
    assert theirs.cleared_bed and theirs.n_rejected is None
    assert theirs.length_m == pytest.approx(ours.length_m, rel=1e-6)


def test_hop_does_not_depend_on_the_start_position(run4):
    a = run4.hop(np.array([0.0, *run4.initial_state()[1:]]))
    b = run4.hop(np.array([1.0, *run4.initial_state()[1:]]))
    assert b.length_m == pytest.approx(a.length_m, rel=1e-12) and b.n_rhs == a.n_rhs
    assert b.impact[0] == pytest.approx(1.0 + a.impact[0], abs=1e-15)


def test_recorded_trajectory_is_never_truncated(run4):
    hop = run4.hop(record=True, method="rk4", dt=2e-6)
    assert hop.trajectory[-1, 0] == pytest.approx(hop.duration_s)
    assert len(hop.trajectory) > 20000


def test_short_fixed_step_hops_are_refined_not_fatal():
    model = SaltationModel(load_case(DEFAULT_CASE).replace(
        {"grain": {"diameter": 1e-3}, "integrator": {"method": "rk4", "dt": 1e-5}}))
    seq = run_hops(model, 100, np.random.default_rng(1))
    assert all(math.isfinite(h.length_m) for h in seq.hops)


def test_fluid_acceleration_includes_the_added_mass_share():
    base = load_case(DEFAULT_CASE)
    names = ["drag", "lift", "added_mass", "gravity"]
    state = np.array([0.0, 1.5 * 2.47e-3, 0.3, 0.1])
    without = SaltationModel(base.replace({"effects": {"names": names}})).acceleration(state)
    model = SaltationModel(base.replace({"effects": {"names": names + ["fluid_acceleration"]}}))
    extra = model.acceleration(state)[2] - without[2]
    dudy = model.profile.gradient(state[1])[0]
    assert extra == pytest.approx(1000.0 * 1.5 * dudy * 0.1 / (2640.0 + 500.0), rel=1e-12)


# A launch from below the bed-contact height, moving up, is kept: ``initial.height_D`` is also where a
# deposited grain rests in its pocket before re-entrainment (``bed_exchange``), and a grain between two
# bed grains sits lower than one on their crests (a row of touching spheres: 0.366 D above the crest
# plane against a contact height of 0.5 D). But a launch that falls back before clearing the contact
# height made no hop (``hop`` once printed its numbers, height -0.198 D, with no message, exit 0).
def _pocket_case(tmp_path, v_ustar):
    case = tmp_path / "low"
    case.mkdir()
    (case / "case.toml").write_text(f"[initial]\nheight_D = 0.3\nv_ustar = {v_ustar}\n")
    return case


def test_a_pocket_launch_that_falls_back_is_flagged_and_exits_1(tmp_path, capsys):
    case = _pocket_case(tmp_path, 0.05)
    code, out, _ = run_cli(capsys, "hop", "--case", case, "--json")
    r = json.loads(out)
    assert code == 1 and r["cleared_bed"] is False and r["launched_below_contact"] is True
    assert "no hop" in r["message"] and "initial.height_D = 0.3 D" in r["message"]
    code, out, _ = run_cli(capsys, "hop", "--case", case)
    assert code == 1 and "error: no hop: the launch from initial.height_D = 0.3 D" in out


def test_a_pocket_launch_that_clears_the_bed_is_a_hop_and_says_where_it_started(tmp_path, capsys):
    case = _pocket_case(tmp_path, 2.0)
    code, out, _ = run_cli(capsys, "hop", "--case", case, "--json")
    r = json.loads(out)
    assert code == 0 and r["cleared_bed"] is True and r["launched_below_contact"] is True and r["message"] is None
    assert r["height_D"] > 0
    code, out, _ = run_cli(capsys, "hop", "--case", case)
    assert code == 0 and "a pick-up from a pocket" in out
