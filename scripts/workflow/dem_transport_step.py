"""The ``dem_transport`` step of ``saltation run``: the case's two-way coupled mobile DEM bed
(``dem_validation.two_way``: LIGGGHTS through its library under the 1-D fluid column), its
transport rate Q* with a block-averaged error, Shields numbers, momentum balance and the hops of
its grains. The settled bed is a run-store entry (``dem_validation.mobile_bed``); the transport
run itself is redone.

Outputs (also written by ``saltation dem-transport`` into its run directory): the grains at the
end (VTK vertices with ID, type, radius and velocity; z bed-normal), the fluid column over the
window (a VTK line along z: phi, phi of the mobile grains, u_p and U_f per cell, tau_f and tau_p
at the faces), the plot of Q*(t) with its block means, and the plot of the profiles. The report
shows Q*, the Shields numbers, the momentum balance and the hop statistics.
"""
from __future__ import annotations

import html
import tempfile
from pathlib import Path

import numpy as np

from .step import Step


def _views(scene):
    from dem_validation.config import bedload_view, dem_config
    return dem_config(scene), bedload_view(scene)


def check(scene) -> None:
    """The mobile-bed view of the case exists (InputError naming the key), before any run."""
    _views(scene)


def run(state, update) -> tuple[bool, None, str]:
    """Fill ``state.dem_transport``; (cached, entry, detail)."""
    from dem_validation import two_way

    cfg, bed = _views(state.scene)
    with tempfile.TemporaryDirectory(prefix="saltation-dem-transport-") as work:
        result = two_way.run(cfg, bed, Path(work))
    state.dem_transport = result
    q = result["q_star"]
    return False, None, (f"{result['grains']['mobile']} mobile grains, Q* = {q['mean']:.4g} +- {q['error']:.2g}, "
                         f"Shields (rho g h S) {result['shields_depth']:.3g}")


def summary(state) -> dict:
    """``dem_transport``: Q*, the Shields numbers, grain counts, the relative momentum-balance residual
    and the hop statistics."""
    r = state.dem_transport
    b = r["balance_pa"]
    return {"dem_transport": {
        "q_star": r["q_star"], "shields": r["shields"], "shields_depth": r["shields_depth"],
        "shields_fluid": r["shields_fluid"], "shields_fluid_max": r["shields_fluid_max"], "grains": r["grains"],
        "balance_residual_relative": abs(b["residual"]) / b["driving"], "balance_pa": b, "hops": r["hops"]}}


GRAINS_VTK = "dem_transport_grains.vtk"
COLUMN_VTK = "dem_transport_column.vtk"
CAPTIONS = {
    "dem_transport_q_star.png": "Q*(t) of the coupled mobile bed: the series, its steady window's mean +- "
                                "standard error and the block means the error is taken from",
    "dem_transport_profiles.png": "over z/D, means over the steady window: solid fraction phi (all grains, "
                                  "mobile grains), grain velocity <u_p> and fluid velocity U_f, fluid shear stress "
                                  "tau_f and grain stress tau_p; the dashed line is the bed surface",
}


def write_outputs(out: Path, r: dict, title: str) -> list:
    """The VTK files and plots of the module docstring for the two_way result ``r`` into ``out``;
    [(file name, caption or None)]."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import meshio

    from .vtk import write_particles

    out = Path(out)
    g = r["final_grains"]
    x = np.asarray(g["x_m"])
    write_particles(out / GRAINS_VTK, x, {
        "id": np.arange(1, len(x) + 1, dtype=np.int32), "type": np.asarray(g["type"], dtype=np.int32),
        "radius_m": np.full(len(x), g["radius_m"]), "velocity_m_s": np.asarray(g["v_m_s"])})
    p = r["profiles"]
    faces = np.asarray(p["z_faces_m"])
    points = np.column_stack([np.zeros_like(faces), np.zeros_like(faces), faces])
    segments = np.column_stack([np.arange(len(faces) - 1), np.arange(1, len(faces))])
    meshio.Mesh(points, [("line", segments)],
                point_data={"tau_f_pa": np.asarray(p["tau_f_pa"]), "tau_p_pa": np.asarray(p["tau_p_pa"])},
                cell_data={name: [np.asarray(p[key])] for name, key in
                           (("phi", "phi"), ("phi_mobile", "phi_mobile"), ("u_p_m_s", "u_p_m_s"),
                            ("u_f_m_s", "u_f_m_s"))}).write(str(out / COLUMN_VTK), file_format="vtk", binary=True)

    d = r["diameter_m"]
    t, q = np.asarray(r["series"]["t"]), np.asarray(r["series"]["q_star"])
    qs = r["q_star"]
    start = t[-1] - r["window_s"]
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    ax.plot(t, q, lw=0.6, color="0.5", label="Q*(t)")
    edges = np.linspace(start, t[-1], qs["blocks"] + 1)
    ax.hlines(qs["block_means"], edges[:-1], edges[1:], color="C0", lw=2, label=f"{qs['blocks']} block means")
    ax.axhspan(qs["mean"] - qs["error"], qs["mean"] + qs["error"], xmin=0, xmax=1, color="C1", alpha=0.3,
               label=f"Q* = {qs['mean']:.3g} +- {qs['error']:.2g}")
    ax.axvline(start, color="k", ls=":", lw=0.8)
    ax.set(xlabel="t (s)", ylabel="Q*", title=title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "dem_transport_q_star.png", dpi=110)
    plt.close(fig)

    zc, zf = np.asarray(p["z_cells_m"]) / d, faces / d
    z_s = r["bed_surface_m"] / d
    fig, axes = plt.subplots(1, 3, figsize=(11, 4.2), sharey=True)
    axes[0].plot(p["phi"], zc, label="phi")
    axes[0].plot(p["phi_mobile"], zc, label="phi, mobile grains")
    axes[0].set(xlabel="solid fraction", ylabel="z / D")
    axes[1].plot(p["u_p_m_s"], zc, label="<u_p>")
    axes[1].plot(p["u_f_m_s"], zc, label="U_f")
    axes[1].set(xlabel="velocity (m/s)")
    axes[2].plot(p["tau_f_pa"], zf, label="tau_f")
    axes[2].plot(p["tau_p_pa"], zf, label="tau_p")
    axes[2].plot(np.asarray(p["tau_f_pa"]) + np.asarray(p["tau_p_pa"]), zf, "k:", lw=0.8, label="tau_f + tau_p")
    axes[2].set(xlabel="stress (Pa)")
    for ax in axes:
        ax.axhline(z_s, color="k", ls="--", lw=0.7)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "dem_transport_profiles.png", dpi=110)
    plt.close(fig)
    return [(GRAINS_VTK, None), (COLUMN_VTK, None)] + list(CAPTIONS.items())


def write(state, out: Path, title: str) -> list:
    """The step's outputs (:func:`write_outputs`) into the result directory ``out``."""
    return write_outputs(out, state.dem_transport, title)


def _number(value, spec: str = ".4g") -> str:
    return "-" if value is None else format(value, spec)


def report_section(summary: dict) -> str:
    """HTML: Q*, the Shields numbers, the momentum balance and the grains' hop statistics."""
    r = summary["dem_transport"]
    q, b, h = r["q_star"], r["balance_pa"], r["hops"]
    rows = [("Q* (block-averaged)", f"{q['mean']:.4g} +- {q['error']:.2g}"),
            ("block means of Q*", ", ".join(f"{m:.3g}" for m in q["block_means"])),
            ("Shields, rho g h S above the bed surface", f"{r['shields_depth']:.4g}"),
            ("Shields, tau_f + tau_p at the bed surface", f"{r['shields']:.4g}"),
            ("Shields, tau_f at the bed surface", f"{r['shields_fluid']:.4g}"),
            ("Shields, largest tau_f", f"{r['shields_fluid_max']:.4g}"),
            ("momentum balance (Pa): driving = d/dt + tau_f(bottom) + tau_p(bottom)",
             f"{b['driving']:.4g} = {b['momentum_rate']:.3g} + {b['tau_f_bottom']:.4g} + {b['tau_p_bottom']:.4g}, "
             f"residual {r['balance_residual_relative']:.2%} of the driving"),
            ("grains", f"{r['grains']['mobile']} mobile, {r['grains']['fixed']} fixed, {r['grains']['lost']} lost")]
    hop_rows = [(name, _number(h[name]["mean"]), _number(h[name]["std"]), _number(h[name]["se"]))
                for name in ("length_D", "height_D", "duration_s", "velocity_ustar")]
    cells = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in rows)
    hops = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in hop_rows)
    return (f"<h3>two-way coupled mobile bed</h3><table>{cells}</table>"
            f"<h3>hops of the mobile grains</h3><p>{h['hops']} hops of {h['flights']} flights between contacts "
            f"(sampled every coupling interval), U* = {h['ustar_m_s']:.3g} m/s (rho g h S)</p>"
            "<table><tr><th>quantity</th><th>mean</th><th>std</th><th>SE</th></tr>" + hops + "</table>")


STEP = Step(name="dem_transport", run=run, check=check, tables=("dem",), state=("dem_transport",),
            summary=summary, quantities=("dem_transport.q_star.mean", "dem_transport.shields",
                                         "dem_transport.shields_depth", "dem_transport.balance_residual_relative"),
            report_section=report_section, write=write)
