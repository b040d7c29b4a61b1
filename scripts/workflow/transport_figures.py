"""The plots of a bed-load curve (``lagrangian_model.transport.curve.transport_curve``'s result),
for ``saltation transport --out`` and the ``transport`` step of ``saltation run``:

- ``q_star.png``: Q* against theta on log axes, clear water and coupled, beside every published law;
- ``moving_grains.png``: n_m and <u_p> (rests counted) against the excess Shields number;
- ``profiles.png`` (coupled points only): clear-water and coupled U(y), and the fluid and grain
  stress over the depth at the last iterate.
"""
from __future__ import annotations

from pathlib import Path

from lagrangian_model.transport.laws import LAWS


def write_plots(out: Path, r: dict) -> list[str]:
    """The transport plots (module docstring) of a ``transport_curve`` result ``r`` into the
    directory ``out``; their file names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    pts = r["points"]
    moving = [p for p in pts if "clear_water" in p]
    names = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        names.append(name)

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    theta_c = pts[0]["shields_critical"]
    grid = np.geomspace(theta_c * 1.01, max(p["shields"] for p in pts) * 1.2, 120)
    for i, (name, law) in enumerate(LAWS.items()):
        ax.plot(grid, [law(t, theta_c) or np.nan for t in grid], lw=1, color=f"C{i % 10}", label=law.source)
    ax.errorbar([p["shields"] for p in moving], [p["clear_water"]["Q_star"]["value"] for p in moving],
                yerr=[p["clear_water"]["Q_star"]["se"] for p in moving], fmt="ks", mfc="none", label="model, clear water")
    coupled = [p for p in moving if p.get("coupled")]
    if coupled:
        ax.errorbar([p["shields"] for p in coupled], [p["coupled"]["Q_star"]["value"] for p in coupled],
                    yerr=[p["coupled"]["Q_star"]["se"] for p in coupled], fmt="ko", label="model, coupled")
    ax.set(xscale="log", yscale="log", xlabel="Shields number theta", ylabel="Q*",
           title=f"D = {r['grain']['diameter_m'] * 1e3:.3g} mm, {r['closure']} closure")
    ax.legend(fontsize=6)
    save(fig, "q_star.png")

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
    for key, fmt, label in (("clear_water", "s", "clear water"), ("coupled", "o", "coupled")):
        sel = [p for p in moving if p.get(key)]
        if not sel:
            continue
        x = [p["excess_shields"] for p in sel]
        a1.errorbar(x, [p[key]["n_m"]["value"] for p in sel], yerr=[p[key]["n_m"]["se"] for p in sel], fmt=fmt,
                    label=label)
        a2.errorbar(x, [p[key]["u_p_m_s"]["value"] for p in sel], yerr=[p[key]["u_p_m_s"]["se"] for p in sel],
                    fmt=fmt, label=label)
    a1.set(xlabel="theta - theta_c", ylabel="n_m (grains per m^2)")
    a2.set(xlabel="theta - theta_c", ylabel="<u_p> (m/s), rests counted")
    a1.legend(fontsize=7)
    save(fig, "moving_grains.png")

    coupled = [p for p in moving if "coupling" in p]
    if coupled:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4.2))
        for j, p in enumerate(coupled):
            its = p["coupling"]["iterates"]
            d = r["grain"]["diameter_m"]
            for k, it in enumerate(its):
                last = k == len(its) - 1
                if k == 0 or last:
                    a1.plot(it["u_m_s"], np.array(it["y_m"]) / d, color=f"C{j}", ls="-" if last else "--",
                            label=f"theta {p['shields']:.3g} {'coupled' if last else 'clear water'}")
            faces = np.array(p["coupling"]["faces_m"]) / d
            tau = its[-1]["fluid_stress_Pa"][0] + its[-1]["grain_stress_Pa"][0]
            a2.plot(np.array(its[-1]["fluid_stress_Pa"]) / tau, faces, color=f"C{j}", label=f"tau_f, theta {p['shields']:.3g}")
            a2.plot(np.array(its[-1]["grain_stress_Pa"]) / tau, faces, color=f"C{j}", ls=":", label="tau_p")
        a1.set(yscale="log", xlabel="U (m/s)", ylabel="y / D", title="flow the grains ran in")
        a2.set(yscale="log", xlabel="stress / tau(0)", ylabel="y / D", title="fluid and grain stress (last iterate)")
        a1.legend(fontsize=6)
        a2.legend(fontsize=6)
        save(fig, "profiles.png")
    return names
