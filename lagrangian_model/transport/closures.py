"""The bed-load rate of an ensemble of saltating grains: the mean grain velocity, the mean fluid
force per moving grain, and the closures that fix the number of moving grains per bed area.

    q_s = n_m <u_p> V,  V = pi D^3 / 6,  Q* = q_s / sqrt((s - 1) g D^3)

- ``<u_p>`` (m/s): distance over time, rests counted (each grain's distance over its time in
  flight plus at rest), pooled over grains as a ratio estimator with its standard error.
- ``<F_x>`` (N): the time-averaged streamwise fluid force on a member of the moving population
  (zero while it rests), two ways: (a) ``drag_integral``, the fluid force along the recorded
  flights of the sampled grains, F_x = V (rho_s du/dt - W'_x) with W'_x = (rho_s - rho) g sin(slope)
  the downslope submerged weight per volume (drag, lift and added mass: every fluid term of the
  model), integrated over each flight; (b) ``bed_impulse``, the bed's tangential impulse on the
  main grains (rebounds, depositions, pick-ups) per unit time, with the sign changed, less the
  downslope weight over the flights, plus the grain's momentum at the end of its run over the
  run's time (it started at rest): what the fluid and the weight give a grain, the bed takes or
  the grain keeps. (b) leaves out the failed launches' flights (counted in the outputs).
- ``momentum`` closure (Bagnold 1956; Owen 1964; Wiberg & Smith 1989; Niño & García 1998): the
  grains carry tau_p = n_m <F_x>, and the fluid stress left at the bed is the threshold stress:
  tau - tau_p(0) = tau_c, so n_m = (tau - tau_c) / <F_x> (per m^2).
- ``entrainment_deposition`` closure: n_m r_d = E, r_d the depositions per unit time of a
  member of the moving population, E = bed.entrainment_rate x the grains per m^2 of bed
  surface (hex layer 2/(sqrt 3 D^2), row or flat 1/D^2): needs a stated pick-up rate
  (``bed.entrainment = "rate"``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, IntegrationError
from .ensemble import Ensemble, GrainTotals

SURFACE_PACKING = {"hex": 2.0 / math.sqrt(3.0), "row": 1.0, "flat": 1.0}   # grains per D^2 of bed


class NoBalance(IntegrationError):
    """The closure has no solution for this ensemble (e.g. the grains take no momentum from the flow)."""


@dataclass(frozen=True)
class Estimate:
    """A pooled mean and its standard error (unit of the quantity)."""

    value: float
    se: float

    def as_dict(self) -> dict:
        return {"value": self.value, "se": self.se}


def ratio_estimate(numerator, denominator) -> Estimate:
    """sum(numerator)/sum(denominator) over independent grains, with the standard error of a
    ratio estimator (delta method); se is inf for fewer than 2 grains, nan-free."""
    a, b = np.asarray(numerator, float), np.asarray(denominator, float)
    total = b.sum()
    if a.size == 0 or total <= 0.0:
        raise InputError("ensemble", "has no time in motion or at rest to average over")
    r = a.sum() / total
    n = a.size
    if n < 2:
        return Estimate(float(r), math.inf)
    bbar = total / n
    se = math.sqrt(np.sum((a - r * b) ** 2) / (n * (n - 1))) / bbar
    return Estimate(float(r), float(se))


def grain_volume(diameter: float) -> float:
    """V = pi D^3 / 6, m^3 (D in m)."""
    return math.pi * diameter**3 / 6.0


def downslope_weight(model) -> float:
    """W'_x = (rho_s - rho) g V sin(slope), N, if gravity is a named effect; else 0."""
    sc = model.scene
    if "gravity" not in sc.effect_names:
        return 0.0
    return (sc.grain["density"] - sc.fluid["density"]) * sc.fluid["gravity"] * grain_volume(model.diameter) \
        * math.sin(sc.flow["slope"])


def total_time(t: GrainTotals) -> np.ndarray:
    """Each grain's time in flight and at rest, s."""
    return t.moving_s + t.resting_s


def mean_velocity(ens: Ensemble) -> Estimate:
    """<u_p>, m/s: distance over time in flight and at rest, pooled over the main grains."""
    return ratio_estimate(ens.grains.distance_m, total_time(ens.grains))


def flight_forces(model, flight) -> np.ndarray:
    """Streamwise fluid force F_x (N) at each recorded row of a flight (module docstring (a))."""
    sc = model.scene
    volume = grain_volume(model.diameter)
    accel = np.array([model.acceleration(s)[2] for s in flight.states])
    return volume * sc.grain["density"] * accel - downslope_weight(model)


def _trapezoid_weights(t: np.ndarray) -> np.ndarray:
    """Weights w with sum(w f) the trapezoidal integral of f over the samples t (s)."""
    dt = np.diff(t)
    w = np.zeros_like(t)
    w[:-1] += 0.5 * dt
    w[1:] += 0.5 * dt
    return w


def force_samples(ens: Ensemble) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per sampled grain: (heights y in m, force x time weight in N s, time weight in s) of every
    recorded row."""
    out = []
    for flights in ens.flights:
        ys, impulses, weights = [np.zeros(0)], [np.zeros(0)], [np.zeros(0)]
        for f in flights:
            w = _trapezoid_weights(f.t)
            ys.append(f.states[:, 1])
            impulses.append(flight_forces(ens.model, f) * w)
            weights.append(w)
        out.append((np.concatenate(ys), np.concatenate(impulses), np.concatenate(weights)))
    return out


def force_drag_integral(ens: Ensemble, samples=None) -> Estimate:
    """<F_x> (N) by way (a): the fluid force integrated over the sampled grains' flights, over
    their time in flight and at rest."""
    samples = force_samples(ens) if samples is None else samples
    return ratio_estimate([s[1].sum() for s in samples], total_time(ens.sampled))


def force_bed_impulse(ens: Ensemble) -> Estimate:
    """<F_x> (N) by way (b): minus the bed's tangential impulse per unit time, less the downslope
    weight over the recorded flights, plus the final momentum over the time, pooled over the main grains."""
    t = ens.grains
    return ratio_estimate(-t.bed_impulse_Ns - downslope_weight(ens.model) * t.hop_flight_s + t.final_momentum_Ns,
                          total_time(t))


def deposition_rate(ens: Ensemble) -> Estimate:
    """Depositions per second of a member of the moving population (1/s)."""
    return ratio_estimate(ens.grains.deposits, total_time(ens.grains))


def surface_grains_per_area(scene) -> float:
    """Grains per m^2 of bed surface of the scene's bed geometry (module docstring)."""
    from ..beds import make_bed

    return SURFACE_PACKING[make_bed(scene).pocket().name] / scene.grain["diameter"] ** 2


def moving_grains_momentum(tau: float, tau_c: float, force: Estimate) -> Estimate:
    """n_m (1/m^2) = (tau - tau_c)/<F_x>: the momentum closure (stresses Pa, force N); 0 at
    and below threshold."""
    if tau <= tau_c:
        return Estimate(0.0, 0.0)
    if not force.value > 0.0:
        raise NoBalance(f"the mean streamwise fluid force per moving grain is {force.value:.3g} N, not > 0: "
                        "the grains take no momentum from the flow, the momentum closure has no solution")
    n = (tau - tau_c) / force.value
    return Estimate(n, n * force.se / force.value)


def moving_grains_exchange(scene, deposits: Estimate) -> Estimate:
    """n_m (1/m^2) = E / r_d: the entrainment-deposition closure (module docstring)."""
    bed = scene.bed
    if bed["entrainment"] != "rate":
        raise InputError("bed.entrainment", f"is {bed['entrainment']!r}: the entrainment_deposition closure "
                                            "needs a stated pick-up law (bed.entrainment = 'rate' with "
                                            "bed.entrainment_rate); use transport.closure = 'momentum'")
    if not deposits.value > 0.0:
        raise NoBalance("the ensemble deposits no grain: the entrainment_deposition closure has no balance; "
                        "use transport.closure = 'momentum' or more transport.hops")
    e = bed["entrainment_rate"] * surface_grains_per_area(scene)
    n = e / deposits.value
    return Estimate(n, n * deposits.se / deposits.value)


def transport_rate(n_m: Estimate, u_p: Estimate, diameter: float, density_ratio: float,
                   gravity: float) -> tuple[Estimate, Estimate]:
    """(q_s in m^2/s, Q* dimensionless) with standard errors (relative errors of n_m and <u_p>
    added in quadrature, as if independent)."""
    v = grain_volume(diameter)
    q = n_m.value * u_p.value * v
    rel = math.hypot(n_m.se / n_m.value if n_m.value else 0.0, u_p.se / u_p.value if u_p.value else 0.0)
    scale = math.sqrt((density_ratio - 1.0) * gravity * diameter**3)
    return Estimate(q, abs(q) * rel), Estimate(q / scale, abs(q) * rel / scale)
