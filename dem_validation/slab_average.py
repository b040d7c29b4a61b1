"""Volume averages of grains over horizontal slabs (the cells of a 1-D fluid column), SI.

Each sphere's volume is split exactly among the slabs it crosses (spherical caps), so that a
slab's solid fraction phi, drag coefficient beta and drag-weighted grain velocity u_p are sums
over the grains of their volume share, and a grain's fluid velocity is the volume-share mean of
the slab velocities. With the same weights both ways the drag the fluid column takes,
sum_c beta_c A dz_c (U_c - u_p,c), equals the drag sum_i K_i (u_f,i - v_x,i) the grains get
(the averaging of Maurin et al. 2015, on slabs).

A grain reaches only the few slabs its diameter spans: :class:`SlabShares` keeps each grain's
shares in a band of slabs from its lowest, and sums them per slab with ``np.bincount`` (the same
order as the dense (grains, slabs) sums of the functions below, which stay as the reference).
"""
from __future__ import annotations

import math

import numpy as np


def volume_below(height, radius: float) -> np.ndarray:
    """Volume (m^3) of a sphere of ``radius`` (m) below a plane ``height`` (m) above its centre."""
    t = np.clip(height, -radius, radius)
    return math.pi * (radius + t) ** 2 * (2.0 * radius - t) / 3.0


def slab_weights(z_centres, diameter: float, faces) -> np.ndarray:
    """(grains, slabs) shares of each grain's volume in the slabs between ``faces`` (m); rows sum
    to 1 for grains inside the faces."""
    r = 0.5 * diameter
    below = volume_below(np.asarray(faces)[None, :] - np.asarray(z_centres)[:, None], r)
    # a slab the sphere does not reach differences two equal cap volumes: round-off of either sign
    return np.maximum(np.diff(below, axis=1), 0.0) / (4.0 / 3.0 * math.pi * r**3)


def solid_fraction(weights, grain_volume: float, area: float, widths) -> np.ndarray:
    """phi per slab: the grains' volume in it over its volume (``area`` m^2 times ``widths`` m)."""
    return weights.sum(axis=0) * grain_volume / (area * np.asarray(widths))


def drag_coefficient(weights, drag, area: float, widths) -> np.ndarray:
    """beta per slab, kg m^-3 s^-1: sum of the grains' K (kg/s) times their volume share, per slab volume."""
    return (np.asarray(drag)[:, None] * weights).sum(axis=0) / (area * np.asarray(widths))


def weighted_mean(weights, values, by) -> np.ndarray:
    """Per slab: sum of w by values / sum of w by (``by``: K for the drag-weighted velocity, 1 for
    the volume mean); 0 in a slab no grain reaches."""
    wb = weights * np.asarray(by, dtype=float)[:, None]
    total = wb.sum(axis=0)
    out = np.zeros(weights.shape[1])
    np.divide((wb * np.asarray(values)[:, None]).sum(axis=0), total, out=out, where=total > 0.0)
    return out


def at_grains(weights, slab_values) -> np.ndarray:
    """Per grain: the volume-share mean of ``slab_values`` (a fluid velocity, a solid fraction)."""
    return weights @ np.asarray(slab_values)


BAND_MARGIN = 3   # slabs beyond the diameter's span in a grain's band: the band's ends never hold a share


class SlabShares:
    """Each grain's volume shares in the slabs it reaches: ``cells`` and ``weights``, (grains, band)
    arrays, slab indices and volume shares; the values of :func:`slab_weights` in those slabs,
    exactly 0 in the band's slabs the grain does not reach."""

    def __init__(self, z_centres, diameter: float, faces):
        faces = np.asarray(faces, dtype=float)
        z = np.asarray(z_centres, dtype=float)
        r = 0.5 * diameter
        self.slabs = faces.size - 1
        band = int(math.ceil(diameter / float(np.diff(faces).min()))) + BAND_MARGIN
        first = np.clip(np.searchsorted(faces, z - r, side="right") - 2, 0, max(self.slabs - band, 0))
        edges = np.minimum(first[:, None] + np.arange(min(band, self.slabs) + 1), self.slabs)
        below = volume_below(faces[edges] - z[:, None], r)
        self.cells = edges[:, :-1]
        self.weights = np.maximum(np.diff(below, axis=1), 0.0) / (4.0 / 3.0 * math.pi * r**3)

    @classmethod
    def _of(cls, cells, weights, slabs: int) -> "SlabShares":
        out = cls.__new__(cls)
        out.cells, out.weights, out.slabs = cells, weights, slabs
        return out

    def subset(self, mask) -> "SlabShares":
        """The shares of the grains where ``mask`` (boolean per grain) holds."""
        return SlabShares._of(self.cells[mask], self.weights[mask], self.slabs)

    def per_slab(self, per_grain=None) -> np.ndarray:
        """Per slab: the sum over grains of share times ``per_grain`` (one value per grain; 1 if None)."""
        return self.band_sum(self.weights if per_grain is None
                             else self.weights * np.asarray(per_grain, dtype=float)[:, None])

    def band_sum(self, values) -> np.ndarray:
        """Per slab: the sum over grains of ``values`` (a (grains, band) array like ``weights``)."""
        return np.bincount(self.cells.ravel(), weights=np.asarray(values).ravel(), minlength=self.slabs)

    def dense(self) -> np.ndarray:
        """The (grains, slabs) shares of :func:`slab_weights`."""
        out = np.zeros((self.weights.shape[0], self.slabs))
        np.put_along_axis(out, self.cells, self.weights, axis=1)
        return out

    def solid_fraction(self, grain_volume: float, area: float, widths) -> np.ndarray:
        """phi per slab, as :func:`solid_fraction`."""
        return self.per_slab() * grain_volume / (area * np.asarray(widths))

    def drag_coefficient(self, drag, area: float, widths) -> np.ndarray:
        """beta per slab, kg m^-3 s^-1, as :func:`drag_coefficient` (``drag``: K per grain, kg/s)."""
        return self.per_slab(drag) / (area * np.asarray(widths))

    def weighted_mean(self, values, by) -> np.ndarray:
        """Per slab: sum of w by values / sum of w by, 0 where no grain reaches, as :func:`weighted_mean`."""
        wb = self.weights * np.asarray(by, dtype=float)[:, None]
        cells = self.cells.ravel()
        total = np.bincount(cells, weights=wb.ravel(), minlength=self.slabs)
        out = np.zeros(self.slabs)
        np.divide(np.bincount(cells, weights=(wb * np.asarray(values)[:, None]).ravel(), minlength=self.slabs),
                  total, out=out, where=total > 0.0)
        return out

    def at_grains(self, slab_values) -> np.ndarray:
        """Per grain: the volume-share mean of ``slab_values``, as :func:`at_grains`."""
        return (self.weights * np.asarray(slab_values)[self.cells]).sum(axis=1)
