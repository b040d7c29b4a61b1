"""Binary collision of two smooth-or-rough spheres without rotation (seed eqs. 15-22, 31-32).

Conventions (DESIGN §2): ``alpha`` is the angle from +x of the line from particle 2's
centre (the bed grain / "other" grain) to particle 1's centre at contact. The unit normal
from 1 to 2 is ``n = -(cos alpha, sin alpha)``; the unit tangent used here is
``t = (-sin alpha, cos alpha)``, the direction of increasing alpha (counter-clockwise
around particle 2).

Normal impulse on particle 1 (eq. 19): ``J_n = -mu (1 + e) (n . V0)``, ``V0 = v1 - v2``,
``mu = m1 m2 / (m1 + m2)``; ``J_n <= 0`` so ``J_n n`` pushes 1 away from 2.

Friction models for the tangential impulse ``J_t t``:

* ``"coulomb"``: ``|J_t| = min(f |J_n|, mu |t . V0|)`` opposing the tangential slip
  ``t . V0``. The cap is the impulse that just stops the slip (stick), so friction never
  reverses the slip and kinetic energy never increases (for 0 <= e <= 1).
* ``"paper"``: the seed's eq. 31, ``v1 = v1^0 - (n - f t)(n . V0)(1 + e) m2/(m1 + m2)``,
  i.e. ``J_t = + f |J_n|`` along the fixed tangent ``t = (-sin alpha, cos alpha)``
  whatever the slip. (Eq. 20 writes ``J_t = f J_n e_t``; with ``J_n < 0`` that is the same
  impulse with ``e_t = -t``.) This ``t`` is the one that reproduces the seed's Fig. 6
  range (70°, 100°) for e = 0.6, f = 0.4; the opposite sign gives (75.6°, 120°). For a
  grain moving downstream onto the bed, the slip is along ``-t`` and "paper" equals
  uncapped Coulomb; where the slip is along ``+t`` the paper's friction speeds the slip
  up and can add energy.
* ``"coulomb_spin"``: Coulomb friction whose sticking limit allows for the spheres' spin:
  solid spheres free to rotate stop slipping after ``(2/7) mu |t . V0|`` (the contact point
  moves by ``J_t (1/mu + R^2/I_1 + R^2/I_2)`` with ``I = 2/5 m R^2``). LIGGGHTS impacts on a
  packed bed follow this variant, not ``coulomb`` or ``paper`` (docs/splash-vs-dem.md). The
  grains' spin after the collision is not tracked by the model.

Separating particles (``n . V0 <= 0``) do not collide: the impulse is zero and the
velocities are returned unchanged. ``m2 = math.inf`` (a fixed bed grain) is allowed.
"""
from __future__ import annotations

import math

import numpy as np

FRICTION_MODELS = ("coulomb", "paper", "coulomb_spin")
SPIN_STICK_FACTOR = 2.0 / 7.0   # stick impulse / (mu |v_t|) for solid spheres free to spin


def reduced_mass(m1: float, m2: float) -> float:
    """``m1 m2 / (m1 + m2)`` in kg; equals ``m1`` when ``m2`` is infinite."""
    if math.isinf(m2):
        return float(m1)
    return m1 * m2 / (m1 + m2)


def contact_frame(alpha) -> tuple[np.ndarray, np.ndarray]:
    """Unit normal ``n`` (from 1 to 2) and tangent ``t`` for collision angle(s) ``alpha`` (rad).

    Returns two arrays of shape ``alpha.shape + (2,)``.
    """
    a = np.asarray(alpha, dtype=float)
    c, s = np.cos(a), np.sin(a)
    n = np.stack([-c, -s], axis=-1)
    t = np.stack([-s, c], axis=-1)
    return n, t


def impulse(mu: float, V0, alpha, e: float, f: float, friction: str = "coulomb") -> np.ndarray:
    """Impulse on particle 1, N s, for relative velocity ``V0 = v1 - v2`` (m/s, shape (2,)).

    Vectorised over ``alpha`` (rad, any shape); returns ``alpha.shape + (2,)``.
    ``mu`` is the reduced mass (kg); zero impulse where the particles separate.
    """
    if friction not in FRICTION_MODELS:
        raise ValueError(f"friction must be one of {FRICTION_MODELS}, got {friction!r}")
    V0 = np.asarray(V0, dtype=float)
    n, t = contact_frame(alpha)
    vn = n @ V0
    vt = t @ V0
    approaching = vn > 0.0
    jn = np.where(approaching, -mu * (1.0 + e) * vn, 0.0)
    if friction == "paper":
        jt = f * np.abs(jn)
    else:
        stick = SPIN_STICK_FACTOR if friction == "coulomb_spin" else 1.0
        jt = -np.sign(vt) * np.minimum(f * np.abs(jn), stick * mu * np.abs(vt))
    return jn[..., None] * n + jt[..., None] * t


def binary_collision(m1: float, m2: float, v1, v2, alpha: float, e: float, f: float,
                     friction: str = "coulomb") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Collide particle 1 (mass m1 kg, velocity v1 m/s) with particle 2 at angle ``alpha`` rad.

    ``e`` restitution (0..1), ``f`` friction coefficient (>= 0), ``friction`` one of
    ``FRICTION_MODELS``. Returns ``(J, v1_after, v2_after)``: the impulse on
    particle 1 (N s, shape (2,)) and both post-collision velocities (m/s). Particle 2 gets
    ``-J``; with ``m2 = math.inf`` its velocity is unchanged.
    """
    v1 = np.asarray(v1, dtype=float)
    v2 = np.asarray(v2, dtype=float)
    J = impulse(reduced_mass(m1, m2), v1 - v2, float(alpha), e, f, friction)
    v1_after = v1 + J / m1
    v2_after = v2.copy() if math.isinf(m2) else v2 - J / m2
    return J, v1_after, v2_after
