"""The banded slab shares (slab_average.SlabShares) equal the dense (grains, slabs) averaging on
random beds: grains anywhere in the column, partly below its floor or above its surface, on
uniform and graded slabs."""
from __future__ import annotations

import numpy as np
import pytest

from dem_validation import slab_average
from lagrangian_model.fluid_column import ColumnGrid


def _bed(seed: int, grid: ColumnGrid, d: float, n: int):
    rng = np.random.Generator(np.random.PCG64(seed))
    z = rng.uniform(grid.faces[0] - 0.4 * d, grid.faces[-1] + 0.4 * d, n)
    return rng, z


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("grid", [ColumnGrid.uniform(0.0, 0.17, 290), ColumnGrid.uniform(0.0, 0.03, 7),
                                  ColumnGrid.graded(0.0, 0.1, 120, 2e-4)], ids=["fine", "coarse", "graded"])
def test_banded_shares_equal_the_dense_ones(seed, grid):
    d = 6e-3
    rng, z = _bed(seed, grid, d, 1200)
    dense = slab_average.slab_weights(z, d, grid.faces)
    shares = slab_average.SlabShares(z, d, grid.faces)
    assert shares.weights.shape[1] < dense.shape[1] or grid.cells < 20
    np.testing.assert_array_equal(shares.dense(), dense)
    area, widths, v = 3.6e-3, grid.widths, rng.normal(0.0, 0.3, z.size)
    k = rng.uniform(1e-3, 2e-2, z.size)
    u = rng.uniform(0.0, 1.0, grid.cells)
    np.testing.assert_array_equal(shares.solid_fraction(2.6e-7, area, widths),
                                  slab_average.solid_fraction(dense, 2.6e-7, area, widths))
    np.testing.assert_array_equal(shares.drag_coefficient(k, area, widths),
                                  slab_average.drag_coefficient(dense, k, area, widths))
    for by in (k, np.ones(z.size)):
        np.testing.assert_array_equal(shares.weighted_mean(v, by), slab_average.weighted_mean(dense, v, by))
    # a matrix product sums in its own order: equal to round-off
    np.testing.assert_allclose(shares.at_grains(u), slab_average.at_grains(dense, u), rtol=1e-13, atol=0.0)
    mask = rng.uniform(size=z.size) < 0.5
    np.testing.assert_array_equal(shares.subset(mask).dense(), dense[mask])


def test_a_grain_on_a_face_keeps_its_shares_in_its_band():
    """A grain whose edge sits on a face: the dense shares equal the banded ones, and the band's end
    slabs (its margin) hold at most the round-off of two nearly equal cap volumes."""
    grid = ColumnGrid.uniform(0.0, 0.06, 100)
    d = 6e-3
    z = grid.faces[10:80] + 0.5 * d
    shares = slab_average.SlabShares(z, d, grid.faces)
    dense = slab_average.slab_weights(z, d, grid.faces)
    np.testing.assert_array_equal(shares.dense(), dense)
    assert shares.weights[:, [0, -1]].max() < 1e-12


def test_the_coupling_forcing_equals_the_dense_averaging():
    """two_way.Coupling.forcing on a random bed: phi, beta, u_p and K as the dense shares give them."""
    from dem_validation import mobile_bed, two_way
    from dem_validation.config import load_bedload_case
    from support import CASES

    _, bed = load_bedload_case(CASES / "dem_bedload_ci")
    d = bed.diameter
    grid = ColumnGrid.uniform(0.0, 12.0 * d, 120)
    rng = np.random.Generator(np.random.PCG64(5))
    n = 100
    types = np.where(np.arange(n) < 16, mobile_bed.FIXED, mobile_bed.MOBILE)
    x = np.column_stack([rng.uniform(0.0, 4.0 * d, (n, 2)), rng.uniform(0.2 * d, 11.0 * d, n)])
    v = rng.normal(0.0, 0.2, (n, 3))
    u = np.linspace(0.0, 0.8, grid.cells)
    area = 16.0 * d * d
    coupling = two_way.Coupling(bed, types, grid, area)
    forcing, k, w = coupling.forcing(x, v, u)
    dense = slab_average.slab_weights(x[:, 2], d, grid.faces)
    vm = np.where((types == mobile_bed.MOBILE)[:, None], v, 0.0)
    phi = slab_average.solid_fraction(dense, bed.grain_volume, area, grid.widths)
    slip = vm.copy()
    slip[:, 0] -= dense @ u
    k_dense = coupling.drag.coefficient(np.linalg.norm(slip, axis=1), dense @ phi)
    np.testing.assert_array_equal(forcing.solid_fraction, phi)
    np.testing.assert_allclose(k, k_dense, rtol=1e-13, atol=0.0)
    np.testing.assert_allclose(forcing.drag_coefficient,
                               slab_average.drag_coefficient(dense, k_dense, area, grid.widths), rtol=1e-13, atol=0.0)
    np.testing.assert_allclose(forcing.particle_velocity, slab_average.weighted_mean(dense, vm[:, 0], k_dense),
                               rtol=1e-12, atol=1e-15)
