"""The random walk of turbulent fluctuations at the mobile bed's grains (dem_validation.random_walk):
its draw has the covariance and rms of the Reynolds stress it is drawn from, it is held an eddy
lifetime and kept off the grains below the bed surface; in the coupled bed (real LIGGGHTS, the CI
case) the same seed gives the same bits, the box still closes its momentum balance, "none" is the
coupling without the model, and a bad value of the key is refused naming it."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dem_validation import fluid_forcing, mobile_bed, random_walk, two_way
from dem_validation.config import load_bedload_case
from lagrangian_model.errors import InputError
from lagrangian_model.fluid_column import ColumnForcing, ColumnGrid, FluidColumn
from support import CASES, run_cli

CI_CASE = CASES / "dem_bedload_ci"
SIGMAS = 5.0     # sampling-error bound of the moment checks


def _turbulent_column(d: float = 6e-3):
    """A clear-water mixing-length column 20 D deep under a slope of 0.02 (steady), its grid."""
    grid = ColumnGrid.uniform(0.0, 20.0 * d, 200)
    column = FluidColumn(grid, 1000.0, 1e-6, 1000.0 * 9.81 * 0.02, "mixing_length")
    return column.steady(ColumnForcing.clear_water(grid)), grid


def test_the_draw_has_the_covariance_and_rms_of_the_reynolds_stress():
    """<u'_x u'_z> = -u*^2, <u'_z^2> = <u'_y^2> = u*^2, <u'_x^2> = 2 u*^2, means 0, within sampling
    error (the variance of each product is known for Gaussians: xz 3, xx 8, yy and zz 2, in u*^4)."""
    n, ustar = 200_000, 0.07
    rng = np.random.Generator(np.random.PCG64(5))
    u = random_walk.draw(rng, np.full(n, ustar)) / ustar
    for value, expected, variance in ((u[:, 0] * u[:, 2], -1.0, 3.0), (u[:, 0] ** 2, 2.0, 8.0),
                                      (u[:, 1] ** 2, 1.0, 2.0), (u[:, 2] ** 2, 1.0, 2.0)):
        assert abs(value.mean() - expected) < SIGMAS * math.sqrt(variance / n)
    assert np.all(np.abs(u.mean(axis=0)) < SIGMAS * np.sqrt([2.0, 1.0, 1.0] / np.array(n)))
    assert abs((u[:, 1] * u[:, 2]).mean()) < SIGMAS * math.sqrt(1.0 / n)    # no spanwise stress


def test_the_reynolds_stress_is_the_closure_s_turbulent_stress():
    """u*^2 = nu_t |dU/dz| at the faces is what the column's fluid stress carries beyond the
    viscous part; zero at the free surface."""
    state, grid = _turbulent_column()
    u2, nu_t = random_walk.reynolds_stress(state)
    viscous = 1e-6 * np.abs(state.fluid_stress) / (1000.0 * (1e-6 + nu_t))
    np.testing.assert_allclose(u2 + viscous, state.fluid_stress / 1000.0, rtol=1e-12, atol=1e-15)
    assert u2[-1] == 0.0 and u2[1:-1].min() > 0.0


def test_fluctuations_are_held_an_eddy_lifetime_and_kept_off_the_bed():
    state, grid = _turbulent_column()
    u2, nu_t = random_walk.reynolds_stress(state)
    z = np.array([0.03, 0.06, 0.09, 0.02])
    above = np.array([True, True, True, False])
    walk = random_walk.RandomWalk(4, seed=3)
    first = walk.update(0.0, z, above, state).copy()
    assert not first[3].any() and np.all(first[:3] != 0.0)
    lifetime = np.interp(z[:3], grid.faces, nu_t) / np.interp(z[:3], grid.faces, u2)
    np.testing.assert_allclose(walk.expires[:3], lifetime, rtol=1e-15)
    # the mixing-length closure's l_m / u* = 1 / |dU/dz| (linear between the faces: close, not equal)
    shear = np.interp(z[:3], grid.faces[1:-1], u2[1:-1] / nu_t[1:-1])
    np.testing.assert_allclose(lifetime, 1.0 / shear, rtol=0.02)
    # before the shortest lifetime ends nothing changes; a grain that sinks loses its fluctuation
    early = 0.5 * lifetime.min()
    second = walk.update(early, z, np.array([True, False, True, False]), state)
    assert np.array_equal(second[[0, 2]], first[[0, 2]]) and not second[1].any()
    # after it ends only that grain draws again; the sunk one draws the interval it rises
    shortest = int(np.argmin(lifetime))
    third = walk.update(lifetime.min(), z, above, state)
    changed = np.flatnonzero(np.any(third != first, axis=1))
    assert set(changed) == {shortest, 1} - {3}
    # the same seed gives the same draws
    again = random_walk.RandomWalk(4, seed=3)
    assert np.array_equal(again.update(0.0, z, above, state), first)
    assert not np.array_equal(random_walk.RandomWalk(4, seed=4).update(0.0, z, above, state), first)


def test_no_reynolds_stress_gives_the_coupling_of_none_bit_for_bit():
    """The random walk in a laminar column (R_xz = 0: every fluctuation zero) writes the same per-atom
    values and column forcing as "none"; with stress it changes them and its sink stays the drag."""
    _, bed = load_bedload_case(CI_CASE)
    d = bed.diameter
    grid = ColumnGrid.uniform(0.0, 10.0 * d, 100)
    laminar = FluidColumn(grid, 1000.0, 1e-6, 50.0, "laminar").steady(ColumnForcing.clear_water(grid))
    # three fixed grains and a mobile one among them make the bed (phi above 0.3 up to ~0.9 D),
    # a mobile grain high above it
    types = np.array([mobile_bed.FIXED] * 3 + [mobile_bed.MOBILE] * 2)
    x = np.array([[0.0, 0.0, 0.5 * d], [d, 0.0, 0.5 * d], [0.0, d, 0.5 * d], [d, d, 0.6 * d],
                  [1.5 * d, 0.5 * d, 6.3 * d]])
    v = np.zeros((5, 3))
    v[3:] = [[0.01, 0.0, -0.002], [0.2, 0.01, 0.03]]
    area = 4.0 * d * d
    results = {}
    for name in random_walk.FLUCTUATIONS:
        coupling = two_way.Coupling(dataclasses.replace(bed, fluctuations=name), types, grid, area)
        forcing, k, w = coupling.forcing(x, v, laminar.u, laminar, 0.0)
        results[name] = (forcing, k, coupling.values(laminar, x, k, w))
    (f0, k0, v0), (f1, k1, v1) = results["none"], results["random_walk"]
    assert np.array_equal(k0, k1) and np.array_equal(v0, v1)
    for field in ("solid_fraction", "drag_coefficient", "particle_velocity", "force_density"):
        assert np.array_equal(getattr(f0, field), getattr(f1, field))
    # a turbulent column: the grain above the bed draws, the fixed and the buried ones do not
    state = FluidColumn(grid, 1000.0, 1e-6, 50.0, "mixing_length").steady(ColumnForcing.clear_water(grid))
    coupling = two_way.Coupling(dataclasses.replace(bed, fluctuations="random_walk"), types, grid, area)
    forcing, k, w = coupling.forcing(x, v, state.u, state, 0.0)
    values = coupling.values(state, x, k, w)
    u_prime = coupling.fluctuation()
    assert not u_prime[:4].any() and np.all(u_prime[4] != 0.0)
    np.testing.assert_array_equal(values[4, fluid_forcing.UY:fluid_forcing.UZ + 1], u_prime[4, 1:])
    slip = np.linalg.norm(np.array([w.at_grains(state.u)[4], 0.0, 0.0]) + u_prime[4] - v[4])
    assert k[4] == pytest.approx(float(coupling.drag.coefficient(slip, w.at_grains(forcing.solid_fraction)[4])),
                                 rel=1e-14)
    # what the fluid loses per cell, beta (U - u_p), sums to the streamwise drag the grains get
    sink = float((forcing.drag_coefficient * (state.u - forcing.particle_velocity) * grid.widths).sum()) * area
    grains = float((k * (w.at_grains(state.u) + u_prime[:, 0] - np.where(types[:, None] == mobile_bed.MOBILE,
                                                                          v, 0.0)[:, 0])).sum())
    assert sink == pytest.approx(grains, rel=1e-12)


def test_a_bad_value_is_refused_naming_the_key(capsys):
    with pytest.raises(InputError, match="dem.coupling.fluctuations"):
        load_bedload_case(CI_CASE, {"dem.coupling.fluctuations": "gaussian"})
    code, _, err = run_cli(capsys, "dem-transport", CI_CASE, "--fluctuations", "gaussian")
    assert code == 2 and "dem.coupling.fluctuations" in err and len(err.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def walk_run(tmp_path_factory):
    cfg, bed = load_bedload_case(CI_CASE, {"dem.coupling.fluctuations": "random_walk"})
    return two_way.run(cfg, bed, tmp_path_factory.mktemp("walk"))


@pytest.mark.liggghts
def test_the_coupled_bed_with_the_walk_closes_its_balance_and_draws_its_statistics(walk_run):
    b = walk_run["balance_pa"]
    total = b["driving"] - b["momentum_rate"]
    assert b["tau_f_bottom"] + b["tau_p_bottom"] == pytest.approx(total, rel=0.02)
    assert walk_run["grains"]["lost"] == 0
    f = walk_run["fluctuations"]
    n = f["draws"]
    assert f["model"] == "random_walk" and n > 30
    for key, expected, variance in (("xz_over_ustar2", -1.0, 3.0), ("xx_over_ustar2", 2.0, 8.0),
                                    ("yy_over_ustar2", 1.0, 2.0), ("zz_over_ustar2", 1.0, 2.0)):
        assert abs(f[key] - expected) < SIGMAS * math.sqrt(variance / n), key


@pytest.mark.liggghts
def test_the_walk_repeats_bit_for_bit_and_changes_the_transport(tmp_path):
    cfg, bed = load_bedload_case(CI_CASE, {"dem.coupling.fluctuations": "random_walk"})
    short = dataclasses.replace(bed, duration=0.15, average_from=0.0)   # the first draws come once grains rise
    a, b = (two_way.run(cfg, short, tmp_path / name) for name in ("a", "b"))
    assert a["fluctuations"]["draws"] > 0
    assert a["series"]["q_star"] == b["series"]["q_star"] and a["fluctuations"] == b["fluctuations"]
    assert a["profiles"] == b["profiles"] and a["balance_pa"] == b["balance_pa"]
    plain = two_way.run(cfg, dataclasses.replace(short, fluctuations="none"), tmp_path / "none")
    assert plain["fluctuations"] == {"model": "none"}
    assert plain["series"]["q_star"] != a["series"]["q_star"]
