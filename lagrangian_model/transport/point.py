"""One point of the transport curve: a Shields number -> the ensemble (clear water, and coupled
to the flow if asked) -> n_m, <u_p>, <F_x> two ways, q_s and Q*, beside every published law.

Below the case's threshold (theta <= theta_c) and where the grains cannot saltate the point is
Q* = 0 with the reason. Units SI; Q*, theta dimensionless.
"""
from __future__ import annotations

import math
import time

from ..threshold import transport_stage
from . import closures as c
from . import ensemble
from .coupling import fixed_point
from .laws import LAWS, all_rates


def scene_at(scene, theta: float):
    """The scene with U* = sqrt(theta (s - 1) g D) (m/s)."""
    d, g = scene.grain["diameter"], scene.fluid["gravity"]
    r = scene.grain["density"] / scene.fluid["density"] - 1.0
    return scene.replace({"flow": {"ustar": math.sqrt(theta * r * g * d)}})


def shields_of(scene, ustar: float) -> float:
    """theta = U*^2 / ((s - 1) g D) of a friction velocity (m/s)."""
    r = scene.grain["density"] / scene.fluid["density"] - 1.0
    return ustar**2 / (r * scene.fluid["gravity"] * scene.grain["diameter"])


def evaluate(scene, opts, profile=None, threads=None):
    """The point's numbers from one ensemble in ``profile`` (None: the scene's log law), the
    force samples and the sampled grains' total time (s): (dict, samples, seconds). ``n_m`` is
    per m^2, forces in N, stresses in Pa, velocities in m/s (``u_p_ustar`` in U*)."""
    stage = transport_stage(scene)
    rho = scene.fluid["density"]
    tau, tau_c = rho * scene.flow["ustar"] ** 2, rho * stage["ustar_critical"] ** 2
    t0 = time.perf_counter()
    ens = ensemble.run(ensemble.make_model(scene, profile), opts.hops, opts.grains, opts.sampled_grains,
                       scene.run["seed"], threads)
    samples = c.force_samples(ens)
    f_drag, f_bed = c.force_drag_integral(ens, samples), c.force_bed_impulse(ens)
    u_p = c.mean_velocity(ens)
    deposits = c.deposition_rate(ens)
    if opts.closure == "momentum":
        n_m = c.moving_grains_momentum(tau, tau_c, f_drag)
    else:
        n_m = c.moving_grains_exchange(scene, deposits)
    r = scene.grain["density"] / rho
    stuck = ens.grains.at_rest_for_good
    if stuck:   # a grain the flow never picks up again: over a long time the population stops
        u_p = c.Estimate(0.0, 0.0)
    q, q_star = c.transport_rate(n_m, u_p, scene.grain["diameter"], r, scene.fluid["gravity"])
    spread = math.hypot(f_drag.se, f_bed.se)
    point = {
        "closure": opts.closure, "n_m": n_m.as_dict(), "u_p_m_s": u_p.as_dict(),
        "u_p_ustar": u_p.value / scene.flow["ustar"],
        "force_drag_integral_N": f_drag.as_dict(), "force_bed_impulse_N": f_bed.as_dict(),
        "force_difference_in_se": abs(f_drag.value - f_bed.value) / spread if spread > 0 else None,
        "grain_stress_Pa": n_m.value * f_drag.value, "fluid_stress_at_bed_Pa": tau - n_m.value * f_drag.value,
        "deposition_rate_per_s": deposits.as_dict(), "q_s_m2_s": q.as_dict(), "Q_star": q_star.as_dict(),
        "grains_at_rest_for_good": ens.grains.at_rest_for_good, "failed_launches": ens.grains.failed_launches,
        "hops": int(ens.grains.hops.sum()), "seconds": time.perf_counter() - t0,
    }
    if stuck:
        point["reason"] = (f"{stuck} of {opts.grains} grains deposited and were never picked up again: the flow at "
                           f"the resting grain cannot move it (bed.entrainment = {scene.bed['entrainment']!r}, mean "
                           "flow only), so <u_p> = 0 and Q* = 0")
    return point, samples, float(c.total_time(ens.sampled).sum())


def transport_point(scene, theta: float, opts, threads=None) -> dict:
    """Q* at Shields number ``theta`` of ``scene`` (module docstring): ``clear_water`` (the case's
    log law), ``coupled`` (the fixed point, if ``opts.coupling``), the laws, the threshold."""
    sc = scene_at(scene, theta)
    stage = transport_stage(sc)
    theta_c = stage["shields_critical"]
    out = {"shields": theta, "ustar_m_s": sc.flow["ustar"], "shields_critical": theta_c,
           "criterion": stage["criterion_source"], "excess_shields": theta - theta_c,
           "laws": all_rates(theta, theta_c), "law_thresholds": {n: law.threshold(theta_c) for n, law in LAWS.items()}}
    if theta <= theta_c:
        out.update(Q_star=0.0, reason=f"theta = {theta:.4g} is at or below theta_c = {theta_c:.4g} "
                                      f"({stage['criterion_source']}): no transport")
        return out
    t0 = time.perf_counter()
    try:
        out["clear_water"] = evaluate(sc, opts, None, threads)[0]
    except (ensemble.NoSaltation, c.NoBalance) as exc:
        out.update(Q_star=0.0, reason=f"clear water: {exc}")
        return out
    if opts.coupling:
        try:
            fp = fixed_point(sc, opts.cells, lambda profile: evaluate(sc, opts, profile, threads), opts.max_iterations,
                             opts.tolerance, opts.relaxation,
                             sc.grain["diameter"] if opts.solid_fraction else None)
        except (ensemble.NoSaltation, c.NoBalance) as exc:
            out.update(Q_star=0.0, reason=f"coupled: {exc}", seconds=time.perf_counter() - t0)
            return out
        out["coupled"] = fp.iterates[-1].point
        out["column_clear_water"] = fp.iterates[0].point   # iterate 0: the column's own clear water
        out["coupling"] = {"iterations": len(fp.iterates), "residual": fp.residual, "converged": fp.converged,
                           "stopped": fp.stopped, "faces_m": fp.faces_m.tolist(), "iterates": [it.as_dict() for it in fp.iterates]}
    final = out["coupled"] if opts.coupling else out["clear_water"]
    out["Q_star"] = final["Q_star"]["value"]
    if "reason" in final:
        out["reason"] = f"coupled, {fp.stopped}" if opts.coupling else final["reason"]
    out["seconds"] = time.perf_counter() - t0
    return out
