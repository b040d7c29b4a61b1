"""Two-way coupling: the grains' force profile, the column's answer, the fixed point."""
import numpy as np
import pytest

from lagrangian_model.errors import InputError, IntegrationError
from lagrangian_model.scene import load_case
from lagrangian_model.threshold import transport_stage
from lagrangian_model.transport import coupling
from lagrangian_model.transport.point import scene_at, transport_point
from support import CASES

SCENE = load_case(CASES / "transport_run4")


def _samples():
    """Synthetic rows (y, force x time, time): heights between 1 and 4 D, forces 1e-5 N over 1e-3 s each."""
    d = SCENE.grain["diameter"]
    y = np.linspace(1.0, 4.0, 200) * d
    return [(y, np.full(y.size, 1e-5 * 1e-3), np.full(y.size, 1e-3))]


def test_force_density_integrates_to_moving_grains_times_mean_force():
    column = coupling.scene_column(SCENE, 60)
    f = coupling.force_density(column.grid, _samples(), 2.0, 3.0e4)
    assert np.sum(f * column.grid.widths) == pytest.approx(3.0e4 * 200 * 1e-8 / 2.0, rel=1e-12)
    assert np.all(f[column.grid.faces[1:] < 0.99 * SCENE.grain["diameter"]] == 0.0)


def test_no_moving_grains_reproduce_the_clear_water_profile_exactly():
    column = coupling.scene_column(SCENE, 60)
    clear = column.steady(coupling.ColumnForcing.clear_water(column.grid))
    none = column.steady(coupling.forcing_of(column.grid, coupling.force_density(column.grid, _samples(), 2.0, 0.0)))
    assert np.array_equal(none.u, clear.u)
    faint = column.steady(coupling.forcing_of(column.grid, coupling.force_density(column.grid, _samples(), 2.0, 1e-6)))
    assert np.max(np.abs(faint.u - clear.u)) / np.max(clear.u) < 1e-9


@pytest.mark.parametrize("case", ["transport_run4", "transport_sand_0p5mm"])
def test_clear_water_column_is_the_case_log_law_on_its_rough_wall(case):
    # kappa U* y0 = 1.4 nu (Run 4) and 0.11 nu (sand) at 1.2 theta_c: with the viscous stress and no
    # slip at y0 the column was 10 % (Run 4) and 58 % (sand) slower than the log law at 0.6 D; on the
    # fully rough wall (turbulent flux only) it is the case's rough log law
    base = load_case(CASES / case)
    scene = scene_at(base, 1.2 * transport_stage(base)["shields_critical"])
    column = coupling.scene_column(scene, 80)
    state = column.steady(coupling.ColumnForcing.clear_water(column.grid))
    fl = scene.flow
    y = column.grid.centres
    above = y > 0.5 * scene.grain["diameter"]
    log_law = fl["ustar"] / fl["kappa"] * np.log(y[above] / fl["y0"])
    assert np.max(np.abs(state.u[above] / log_law - 1.0)) < 3e-3


def test_column_without_viscous_stress_needs_a_roughness_length():
    grid = coupling.ColumnGrid.uniform(0.0, 0.01, 10)
    with pytest.raises(InputError, match="mixing_length.viscous_stress"):
        coupling.FluidColumn(grid, 1000.0, 1e-6, 1.0, "mixing_length", viscous_stress=False).steady(
            coupling.ColumnForcing.clear_water(grid))


def test_sand_coupled_grains_are_picked_up_and_transport():
    # the coupled near-bed flow (fluid stress tau_c at the bed) on the rough wall moves the resting
    # sand grain (mobility > 1), so the coupled Q* is not 0
    scene = load_case(CASES / "transport_sand_0p5mm")
    opts = scene.case.transport.model_copy(update={"hops": 20, "grains": 8, "sampled_grains": 4})
    p = transport_point(scene, 0.09, opts, threads=1)
    assert "reason" not in p, p.get("reason")
    assert p["coupled"]["grains_at_rest_for_good"] == 0 and p["Q_star"] > 0.0


def _synthetic_evaluate(gain):
    """An ensemble stand-in: n_m answers the velocity at 1 D with slope ``gain``; force rows at 1-4 D."""
    def evaluate(profile):
        u = float(profile.velocity([SCENE.grain["diameter"]])[0])
        n_m = 1e4 * (1.0 + gain * (u - 0.5))
        return {"n_m": {"value": n_m, "se": 0.0}}, _samples(), 2.0
    return evaluate


def test_fixed_point_of_a_contraction_converges():
    fp = coupling.fixed_point(SCENE, 40, _synthetic_evaluate(0.5), 20, 1e-6, 0.7)
    assert fp.converged and fp.residual < 1e-6 and len(fp.iterates) < 20
    assert fp.iterates[0].grain_stress_Pa[0] == 0.0   # the first iterate is clear water


def test_fixed_point_not_converging_names_iterations_residual_and_remedy():
    with pytest.raises(IntegrationError) as err:
        coupling.fixed_point(SCENE, 40, _synthetic_evaluate(0.5), 3, 1e-12, 0.7)
    text = str(err.value)
    assert "3 iterations" in text and "residual" in text and "transport.relaxation" in text
    assert err.value.exit_code == 3


def test_coupled_point_leaves_the_threshold_stress_to_the_fluid():
    opts = SCENE.case.transport
    theta = 0.11
    p = transport_point(SCENE, theta, opts, threads=1)
    assert p["coupling"]["converged"] and p["coupling"]["iterations"] <= opts.max_iterations
    sc = scene_at(SCENE, theta)
    tau_c = sc.fluid["density"] * transport_stage(sc)["ustar_critical"] ** 2
    for it in p["coupling"]["iterates"][1:]:
        assert it["fluid_stress_Pa"][0] == pytest.approx(tau_c, rel=1e-8)
    last, first = p["coupling"]["iterates"][-1], p["coupling"]["iterates"][0]
    assert last["residual_u"] < opts.tolerance and last["residual_n"] < opts.tolerance
    assert last["u_m_s"][0] < first["u_m_s"][0]     # the grains slow the flow near the bed


def test_more_grain_stress_than_the_bed_stress_has_no_coupled_flow():
    def evaluate(profile):
        return {"n_m": {"value": 1e9, "se": 0.0}}, _samples(), 2.0
    from lagrangian_model.transport.closures import NoBalance
    with pytest.raises(NoBalance, match="more moving grains than the flow can carry"):
        coupling.fixed_point(SCENE, 40, evaluate, 20, 1e-6, 0.7)


def test_solid_fraction_holds_the_moving_grains_volume_spread_over_each_sphere():
    # rows of one grain between 1 and 4 D, 1e-3 s each over 2 s: n_m V x (0.2 s / 2 s) of grain volume
    # per m^2 in the column, none of it below 0.5 D (the lowest centre less the radius)
    column = coupling.scene_column(SCENE, 60)
    grid, d = column.grid, SCENE.grain["diameter"]
    y = np.linspace(1.0, 4.0, 200) * d
    samples = [(y, np.zeros(y.size), np.full(y.size, 1e-3))]
    n_m = 3.0e4
    phi = coupling.solid_fraction(grid, samples, 2.0, n_m, d)
    volume = np.pi * d**3 / 6.0
    assert np.sum(phi * grid.widths) == pytest.approx(n_m * volume * 0.2 / 2.0, rel=1e-9)
    assert np.all(phi[grid.faces[1:] <= 0.5 * d - 1e-12] == 0.0) and np.all(phi[grid.faces[:-1] >= 4.5 * d] == 0.0)
    # one grain at 2 D for all the time: its volume, and in the cells (thinner than 2 D / 3 there,
    # where a whole grain over the width would exceed it) at most the sphere's largest slice
    one = coupling.solid_fraction(grid, [(np.array([2.0 * d]), np.zeros(1), np.array([1.0]))], 1.0, 1.0, d)
    assert np.sum(one * grid.widths) == pytest.approx(volume, rel=1e-9)
    cell = np.searchsorted(grid.faces, 2.0 * d) - 1
    assert grid.widths[cell] < 2.0 * d / 3.0 and one.max() <= np.pi * (d / 2) ** 2 * (1 + 1e-12)


def test_too_many_moving_grains_for_their_layer_is_no_balance():
    column = coupling.scene_column(SCENE, 60)
    d = SCENE.grain["diameter"]
    y = np.full(10, 1.0 * d)
    with pytest.raises(coupling.NoBalance, match="volume fraction"):
        coupling.solid_fraction(column.grid, [(y, np.zeros(10), np.full(10, 0.1))], 1.0, 1e7, d)


def test_solid_fraction_in_the_column_changes_the_coupled_flow():
    fp0 = coupling.fixed_point(SCENE, 40, _synthetic_evaluate(0.5), 20, 1e-6, 0.7)
    fp1 = coupling.fixed_point(SCENE, 40, _synthetic_evaluate(0.5), 20, 1e-6, 0.7,
                               grain_diameter_m=SCENE.grain["diameter"])
    assert fp1.converged and fp1.iterates[-1].solid_fraction.max() > 0.0
    assert fp0.iterates[-1].solid_fraction is None and "solid_fraction" not in fp0.iterates[-1].as_dict()
    assert np.max(np.abs(fp1.iterates[-1].u_m_s - fp0.iterates[-1].u_m_s)) > 1e-4 * np.max(fp0.iterates[-1].u_m_s)
