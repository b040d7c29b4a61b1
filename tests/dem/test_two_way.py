"""The two-way coupled bed (dem_validation.two_way) in real LIGGGHTS: a grain settling through the
coupled column reaches its hindered drag law's terminal velocity, the CI case closes the momentum
balance of the box with the force LIGGGHTS measures on the fixed bottom, loses no grain, and the
same seed gives the same bits."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from dem_validation import fluid_forcing, mobile_bed, slab_average, two_way
from dem_validation.config import load_bedload_case
from dem_validation.datafile import write_data
from dem_validation.liggghts_library import Liggghts
from lagrangian_model.errors import InputError, RunError
from lagrangian_model.fluid_column import ColumnGrid, FluidColumn
from support import CASES

pytestmark = pytest.mark.liggghts

CI_CASE = CASES / "dem_bedload_ci"


@pytest.fixture(scope="module")
def ci_case():
    return load_bedload_case(CI_CASE)


@pytest.fixture(scope="module")
def ci_run(ci_case, tmp_path_factory):
    cfg, bed = ci_case
    return two_way.run(cfg, bed, tmp_path_factory.mktemp("bedload"))


def _settling(cfg, bed, workdir, seconds: float):
    """One mobile grain released at rest mid-column in still fluid (no slope), coupled every
    interval as two_way.run couples the bed (LIGGGHTS needs atom type 1: one fixed grain on the
    floor, 20 D below the grain's end): (vertical velocity, K and phi the grain saw last,
    the largest fluid speed)."""
    d = bed.diameter
    length, width = mobile_bed.box_size(bed)
    top = 60.0 * d
    types = np.array([mobile_bed.FIXED, mobile_bed.MOBILE])
    write_data(workdir / "one.data", types, d, bed.density, [[0.5 * d, 0.5 * d, 0.5 * d],
                                                             [0.5 * length, 0.5 * width, 50.0 * d]],
               np.zeros((2, 3)), ((0.0, length), (0.0, width), (0.0, top)))
    dt = 1.0e-5
    every = 100
    grid = ColumnGrid.uniform(0.0, top, int(round(top / (bed.cell_size * d))))
    column = FluidColumn(grid, bed.fluid_density, bed.viscosity, 0.0, "mixing_length")
    coupling = two_way.Coupling(bed, types, grid, length * width)
    state = column.at_rest()
    with Liggghts(workdir, "one") as lmp:
        lmp.commands(mobile_bed.system_commands(cfg, bed, "one.data", dt)
                     + [fluid_forcing.hydrostatic_gravity_command("grains", bed.gravity, bed.density,
                                                                  bed.fluid_density, 0.0)]
                     + fluid_forcing.forcing_commands("grains", 0.0))
        lmp.run(0, True)
        x, v = lmp.gather("x"), lmp.gather("v")
        for _ in range(int(round(seconds / (every * dt)))):
            forcing, k, w = coupling.forcing(x, v, state.u)
            state = column.advance(state, forcing, every * dt)
            values = coupling.values(state, x, k, w)
            _, _, x, v = lmp.batch([("scatter_fix", (fluid_forcing.FLUID_FIX, len(fluid_forcing.COLUMNS), values)),
                                    ("run", (every,)), ("gather", ("x",)), ("gather", ("v",))])
        phi = w.at_grains(forcing.solid_fraction)
    return float(v[1, 2]), float(k[1]), float(phi[1]), float(np.abs(state.u).max())


@pytest.mark.parametrize("hindrance", ["none", "richardson_zaki"])
def test_a_grain_settles_at_its_hindered_terminal_velocity(ci_case, tmp_path, hindrance):
    """0.5 mm sand in water: K(w, phi) w = (rho_s - rho) g V at the phi the slabs give the grain.
    The vertical drag is not fed back (the column is streamwise), so the fluid stays at rest."""
    cfg, bed = ci_case
    bed = dataclasses.replace(bed, diameter=0.5e-3, density=2650.0, hindrance=hindrance, cell_size=0.5,
                              length=6.0, width=6.0)
    cfg = cfg.replace(diameter=bed.diameter, density=bed.density)
    w_z, k, phi, u_max = _settling(cfg, bed, tmp_path, 0.2)
    drag = two_way.drag_model(bed)
    weight = (bed.density - bed.fluid_density) * bed.gravity * bed.grain_volume
    terminal = brentq(lambda w: float(drag.coefficient(w, phi)) * w - weight, 1e-9, 10.0, xtol=1e-15, rtol=1e-15)
    assert 0.05 < terminal < 0.1
    assert u_max == 0.0
    if hindrance == "none":
        assert phi > 0.0
        # K frozen per interval at the current slip: the root is the update's fixed point
        assert w_z == pytest.approx(-terminal, rel=1e-9)
    else:
        # phi(1 grain in 6 D x 6 D) ~ 0.01: (1 - phi)^-3.1 ~ 3 % more drag. The grain-averaged
        # phi a lone grain sees depends on where it sits in the slabs (period: one cell), and the
        # grain falls 0.3 cells per interval, so its speed follows the terminal velocities of the
        # phi it swept over the last drag response times: it lies between their extremes
        assert 0.005 < phi < 0.03
        d = bed.diameter
        z = np.linspace(50.0 * d, 50.0 * d + bed.cell_size * d, 201)
        faces = np.arange(0.0, 60.0 * d + 1e-12, bed.cell_size * d)
        w = slab_average.slab_weights(z, d, faces)
        area = (bed.length * d) * (bed.width * d)
        swept = (w**2).sum(axis=1) * bed.grain_volume / (area * np.diff(faces)[0])
        speeds = [brentq(lambda u: float(drag.coefficient(u, p)) * u - weight, 1e-9, 10.0, xtol=1e-15)
                  for p in (swept.min(), swept.max())]
        assert speeds[1] < -w_z < speeds[0]
        assert speeds[0] / speeds[1] - 1.0 < 2e-3      # the spread is small beside the hindrance
        plain = brentq(lambda u: float(fluid_forcing.DragModel(bed.drag_law, d, bed.fluid_density,
                                                               bed.viscosity).coefficient(u)) * u - weight,
                       1e-9, 10.0)
        assert -w_z < plain * (1.0 - 0.5 * phi)         # hindered: slower than a lone sphere


def test_the_box_closes_its_momentum_balance_on_the_fixed_bottom(ci_run):
    """Driving (fluid and grain weight along the slope) = d(momentum)/dt + the fluid's stress on
    the fixed bottom + the contact force LIGGGHTS's fix freeze measures on the fixed grains, per
    area, over the window: the drag the fluid column loses is the drag the grains get."""
    b = ci_run["balance_pa"]
    total = b["driving"] - b["momentum_rate"]
    assert b["tau_p_bottom"] > 0.5 * total            # the grains carry most of it to the bottom
    assert b["tau_f_bottom"] + b["tau_p_bottom"] == pytest.approx(total, rel=0.02)


def test_no_grain_is_lost_and_the_bed_stays_in_the_box(ci_run, ci_case):
    _, bed = ci_case
    g = ci_run["grains"]
    assert g["lost"] == 0
    assert g["mobile"] == round(mobile_bed.PACKING * bed.layers * 16 / (math.pi / 6.0))
    assert 0.0 < ci_run["bed_surface_m"] < ci_run["box_m"][2]


def test_profiles_and_transport_have_their_shapes(ci_run):
    p = ci_run["profiles"]
    u = np.array(p["u_f_m_s"])
    above = np.array(p["z_cells_m"]) > ci_run["bed_surface_m"]
    # the fluid speeds up away from the bed (below the rough bottom's grains, on the box floor,
    # the slope drives a thin laminar film of its own: the 1-D column's floor is below them)
    assert np.all(np.diff(u[above]) > 0.0)
    assert np.all((np.array(p["phi"]) >= 0.0) & (np.array(p["phi"]) < 0.8))
    assert np.array(p["tau_f_pa"])[-1] == 0.0          # free surface
    assert ci_run["q_star"]["mean"] > 0.0 and ci_run["q_star"]["error"] > 0.0
    assert ci_run["shields"] > ci_run["shields_fluid"] > 0.0
    assert ci_run["shields_fluid_max"] >= ci_run["shields_fluid"]
    assert ci_run["shields_depth"] > 0.0   # below shields only once the fluid is steady (not in 0.3 s)


def assert_twice_the_same_bits(cfg, bed, tmp_path, monkeypatch) -> None:
    """Pour, settle and transport ``bed`` twice for 0.016 s, each in a run store of its own
    (nothing reused), and check that the two runs are the same bits."""
    short = dataclasses.replace(bed, duration=0.016, average_from=0.0)
    runs = []
    for name in ("a", "b"):
        monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / f"runs_{name}"))
        runs.append(two_way.run(cfg, short, tmp_path / name))
    a, b = runs
    assert a["bed_surface_start_m"] == b["bed_surface_start_m"]
    assert a["series"]["q_star"] == b["series"]["q_star"]
    assert a["final_grains"] == b["final_grains"]
    assert a["profiles"] == b["profiles"] and a["balance_pa"] == b["balance_pa"]


def test_same_seed_gives_identical_bits(ci_case, tmp_path, monkeypatch):
    assert_twice_the_same_bits(*ci_case, tmp_path, monkeypatch)


def test_a_long_coupling_interval_is_refused_naming_its_key():
    mass = 1e-4
    two_way.check_coupling([0.99 * two_way.MAX_COUPLING * mass / 1e-3], mass, 1e-3)
    with pytest.raises(RunError, match=r"dem.coupling.interval: 0.001 s is 0.2 drag response times .* below 0.0005 s"):
        two_way.check_coupling([0.2 * mass / 1e-3], mass, 1e-3)


def test_a_case_that_is_not_a_bedload_case_is_refused():
    with pytest.raises(InputError, match="run.steps"):
        load_bedload_case(CASES / "dem_saltation")


def test_slab_shares_are_exact_sphere_volumes():
    faces = np.linspace(0.0, 3.0, 31)
    w = slab_average.slab_weights(np.array([1.0, 1.234]), 1.0, faces)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=1e-14)
    # a hemisphere below the centre
    assert w[0, faces[:-1] < 1.0].sum() == pytest.approx(0.5, rel=1e-14)
    assert slab_average.volume_below(0.0, 0.5) == pytest.approx(math.pi / 12.0, rel=1e-15)
    # slabs a grain does not reach: zero, not round-off of either sign (phi must be >= 0)
    d = 6e-3
    w = slab_average.slab_weights(np.array([0.5 * d]), d, np.linspace(0.0, 10.0 * d, 101))
    assert (w >= 0.0).all() and not w[0, 10:].any()


def test_dem_transport_command(capsys):
    from support import run_cli, run_json

    out = run_json(capsys, "dem-transport", CI_CASE, "--duration", "0.016", "--average-from", "0")
    assert out["grains"]["lost"] == 0
    assert len(out["series"]["q_star"]) == math.ceil(0.016 / out["coupling_interval_s"])
    theta = out["shields_depth"]
    assert out["laws_at_shields_depth"]["meyer_peter_mueller"] == pytest.approx(8.0 * (theta - 0.047) ** 1.5, rel=1e-12)
    code, _, err = run_cli(capsys, "dem-transport", CI_CASE, "--average-from", "5")
    assert code == 2 and "dem.bed.average_from" in err


@pytest.mark.parametrize("lift", [0.0, 0.2])
def test_lift_values_only_where_the_case_names_lift(ci_case, lift):
    """U at the grain's top and bottom go to LIGGGHTS only with a lift coefficient; u_f is the
    volume-share mean of the cell velocities either way."""
    from lagrangian_model.fluid_column import ColumnForcing

    _, bed = ci_case
    bed = dataclasses.replace(bed, lift_coefficient=lift)
    d = bed.diameter
    grid = ColumnGrid.uniform(0.0, 10.0 * d, 100)
    state = FluidColumn(grid, 1000.0, 1e-6, 50.0, "laminar").steady(ColumnForcing.clear_water(grid))
    types = np.array([mobile_bed.FIXED, mobile_bed.MOBILE])
    x = np.array([[0.0, 0.0, 0.5 * d], [0.0, 0.0, 4.3 * d]])
    coupling = two_way.Coupling(bed, types, grid, 16.0 * d * d)
    forcing, k, w = coupling.forcing(x, np.zeros((2, 3)), state.u)
    values = coupling.values(state, x, k, w)
    np.testing.assert_allclose(values[:, fluid_forcing.UX], w.dense() @ state.u, rtol=1e-15)
    assert 0.0 < values[1, fluid_forcing.UX] < state.velocity_at(4.8 * d)
    if lift:
        np.testing.assert_allclose(values[:, fluid_forcing.U_TOP], state.velocity_at(x[:, 2] + 0.5 * d), rtol=1e-15)
        np.testing.assert_allclose(values[:, fluid_forcing.U_BOTTOM], state.velocity_at(x[:, 2] - 0.5 * d),
                                   rtol=1e-15)
    else:
        assert not values[:, [fluid_forcing.U_TOP, fluid_forcing.U_BOTTOM]].any()
