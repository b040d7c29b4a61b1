"""Least-squares log-law fits of a mean velocity profile: U(y) = U*/kappa ln(y / y0).

A profile alone fixes only the slope ``a = U*/kappa`` and ``y0``: the free fit is the straight
line ``U = a ln y + b`` over a band of heights, with U* from the bed shear stress giving
``kappa = U*_wall / a``, ``y0 = exp(-b/a)`` and ``B = ln(ks/y0)/kappa = U(ks)/U*_wall``.
``ustar_fit = 0.41 a`` is the U* a log-law fit with kappa = 0.41 would infer. The
``kappa_fixed_fit`` keeps kappa = 0.41 and U* = U*_wall and fits y0 alone (what a model that
assumes kappa = 0.41 should use). Uncertainties are one-sigma least-squares errors from the
scatter of the residuals about the fitted line (a measure of how log-like the profile is, not
of any random error).
"""
from __future__ import annotations

import math

import numpy as np

from lagrangian_model.errors import InputError

KAPPA_FIXED = 0.41


def band_mask(y: np.ndarray, depth: float, band: tuple[float, float]) -> np.ndarray:
    """Cells with ``band[0] * depth <= y <= band[1] * depth``."""
    return (y >= band[0] * depth) & (y <= band[1] * depth)


def fit_loglaw(y: np.ndarray, u: np.ndarray, depth: float, ustar_wall: float, ks: float,
               band: tuple[float, float] = (0.03, 0.2)) -> dict:
    """Free (kappa, y0) fit and the kappa = 0.41 fit over the band (fractions of ``depth``); SI units."""
    y, u = np.asarray(y, float), np.asarray(u, float)
    mask = band_mask(y, depth, band)
    n = int(mask.sum())
    if n < 3:
        raise InputError("openfoam.fit_band", f"[{band[0]:g}, {band[1]:g}] of the depth holds {n} cell "
                         "centres; at least 3 are needed: refine the mesh or widen the band")
    ln_y, ub = np.log(y[mask]), u[mask]
    design = np.column_stack([ln_y, np.ones(n)])
    (a, b), *_ = np.linalg.lstsq(design, ub, rcond=None)
    residual = ub - (a * ln_y + b)
    s2 = float(residual @ residual) / (n - 2) if n > 2 else 0.0
    cov = s2 * np.linalg.inv(design.T @ design)

    def sigma(grad) -> float:
        g = np.asarray(grad, float)
        return float(math.sqrt(max(g @ cov @ g, 0.0)))

    kappa = ustar_wall / a
    ln_y0 = -b / a
    y0 = math.exp(ln_y0)
    B = (a * math.log(ks) + b) / ustar_wall

    ln_y0_fixed_all = ln_y - KAPPA_FIXED * ub / ustar_wall
    ln_y0_fixed = float(ln_y0_fixed_all.mean())
    fixed_residual = ub - ustar_wall / KAPPA_FIXED * (ln_y - ln_y0_fixed)
    sigma_ln_y0_fixed = float(ln_y0_fixed_all.std(ddof=1) / math.sqrt(n))
    y0_fixed = math.exp(ln_y0_fixed)

    return {
        "ustar": float(ustar_wall),
        "ustar_wall": float(ustar_wall),
        "ustar_fit": float(KAPPA_FIXED * a),
        "ustar_fit_sigma": float(KAPPA_FIXED * math.sqrt(cov[0, 0])),
        "kappa": float(kappa),
        "kappa_sigma": float(ustar_wall / a**2 * math.sqrt(cov[0, 0])),
        "y0_m": float(y0),
        "y0_m_sigma": float(y0 * sigma([b / a**2, -1.0 / a])),
        "B": float(B),
        "B_sigma": sigma([math.log(ks) / ustar_wall, 1.0 / ustar_wall]),
        "ks_m": float(ks),
        "slope_m_s": float(a),
        "rms_residual_m_s": float(math.sqrt(np.mean(residual**2))),
        "band": [float(band[0]), float(band[1])],
        "band_m": [float(band[0] * depth), float(band[1] * depth)],
        "band_points": n,
        "kappa_fixed_fit": {
            "kappa": KAPPA_FIXED,
            "ustar": float(ustar_wall),
            "y0_m": y0_fixed,
            "y0_m_sigma": y0_fixed * sigma_ln_y0_fixed,
            "B": float((math.log(ks) - ln_y0_fixed) / KAPPA_FIXED),
            "B_sigma": sigma_ln_y0_fixed / KAPPA_FIXED,
            "rms_residual_m_s": float(math.sqrt(np.mean(fixed_residual**2))),
        },
    }


def loglaw(y: np.ndarray, ustar: float, kappa: float, y0: float) -> np.ndarray:
    """U(y) = U*/kappa ln(y/y0) (m/s), zero for y <= y0."""
    y = np.asarray(y, float)
    return np.where(y > y0, ustar / kappa * np.log(np.maximum(y, y0) / y0), 0.0)
