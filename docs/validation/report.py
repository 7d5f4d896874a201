"""docs/validation.md and its plots from the runs of docs/validation/run.py."""
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cases import runs  # noqa: E402
from sph import validation as V  # noqa: E402
from sph.output import read_pvd  # noqa: E402
from sph.scene import load_scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
STYLE = {("coarse", "implicit"): ("C0", "--"), ("default", "implicit"): ("C0", "-"),
         ("coarse", "explicit"): ("C3", "--"), ("default", "explicit"): ("C3", "-")}
MM = {"martin_moyce_square": ("square", 1.0), "martin_moyce_2to1": ("2to1", 2.0)}


def load_run(folder):
    summary = json.loads((folder / "summary.json").read_text())
    probes = np.genfromtxt(folder / "probes.csv", delimiter=",", names=True)
    return summary, probes


def martin_moyce_rows(base, figdir, case):
    column, n2 = MM[case]
    exp = V.martin_moyce(column)
    a = 0.057 if column == "square" else 0.05715
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(*exp["front"], "ko", label="Martin & Moyce 1952")
    ax[1].plot(*exp["height"], "ko", label="Martin & Moyce 1952")
    rows = []
    for c, label, scheme, sets in runs():
        if c != case or not (base / f"{c}_{label}_{scheme}" / "summary.json").exists():
            continue
        folder = base / f"{c}_{label}_{scheme}"
        summary, p = load_run(folder)
        dx = summary["scene"]["numerics"]["dx"]
        model = V.martin_moyce_model(p["time"], p["front"], p["residual_height"], a, n2, dx)
        color, ls = STYLE[(label, scheme)]
        name = f"{scheme}, dx = a/{a / dx:.0f}"
        ax[0].plot(*model["front"], color=color, ls=ls, label=name)
        ax[1].plot(*model["height"], color=color, ls=ls, label=name)
        e = V.martin_moyce_errors(model, exp)
        rows.append((case, f"a/{a / dx:.0f}", scheme, summary, e["front"], e["height"]))
    ax[0].set(xlabel="T = n t sqrt(g/a)", ylabel="Z = x_front / a", xlim=(0, 3.5), title=f"{case}: surge front")
    ax[1].set(xlabel="tau = t sqrt(g/a)", ylabel="h(x=0) / (n^2 a)", xlim=(0, 3.5), title=f"{case}: residual height")
    for x in ax:
        x.legend(fontsize=8)
        x.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(figdir / f"{case}.png", dpi=90)
    plt.close(fig)
    return rows


def zhou_rows(base, figdir):
    exp = V.zhou()
    fig, ax = plt.subplots(3, 1, figsize=(9, 10))
    for i, name in enumerate(("H1", "H2", "P")):
        ax[i].plot(*exp[name], "k.", ms=4, label=f"Zhou et al. 1999 (t0 = {V.ZHOU_T0} s)")
    rows = []
    for c, label, scheme, sets in runs():
        folder = base / f"{c}_{label}_{scheme}"
        if c != "zhou_1999" or not (folder / "summary.json").exists():
            continue
        summary, p = load_run(folder)
        model = V.zhou_model(p["time"], p["H1"], p["H2"], p["P"])
        color, ls = STYLE[(label, scheme)]
        dx = summary["scene"]["numerics"]["dx"]
        for i, name in enumerate(("H1", "H2", "P")):
            ax[i].plot(*model[name], color=color, ls=ls, lw=1, label=f"{scheme}, dx = {dx} m")
        e = V.zhou_errors(model, exp)
        rows.append((f"dx = {dx}", scheme, summary, e["H1"], e["H2"], *e["rise"], *e["peak"], e["noise"]))
    for i, (name, yl) in enumerate((("H1", "h/H at x = 2.725 m"), ("H2", "h/H at x = 2.228 m"),
                                    ("P", "p/(rho g H), right wall 0.115-0.205 m"))):
        ax[i].set(xlabel="t sqrt(g/H)", ylabel=yl, xlim=(0, 8), ylim=(-0.3, 2.0) if name == "P" else (0, 0.8))
        ax[i].legend(fontsize=7)
        ax[i].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(figdir / "zhou_1999.png", dpi=90)
    plt.close(fig)
    return rows


def particle_frame(folder, t):
    import pyvista as pv

    frames = read_pvd(folder / "particles.pvd")
    time, name = min(frames, key=lambda f: abs(f[0] - t))
    return time, pv.read(folder / name)


def zhou_snapshots(base, figdir):
    """Pressure field of the impact, rendered off-screen with pyvista."""
    import pyvista as pv

    folder = base / "zhou_1999_default_implicit"
    if not (folder / "summary.json").exists():
        return []
    _, p = load_run(folder)
    rise = V.first_rise(p["time"], p["P"] / (1000 * 9.81 * V.ZHOU_H))
    names = []
    for t in ((rise + 0.05, rise + 0.3) if np.isfinite(rise) else (0.8, 1.1)):
        time, m = particle_frame(folder, t)
        m.point_data["p/(rho g H)"] = m.point_data["pressure"] / (1000 * 9.81 * V.ZHOU_H)
        plotter = pv.Plotter(off_screen=True, window_size=(1200, 420))
        plotter.add_mesh(m, scalars="p/(rho g H)", clim=(0, 1.2), cmap="viridis", point_size=9,
                         render_points_as_spheres=True, scalar_bar_args={"title": "p / (rho g H)"})
        plotter.add_text(f"Zhou, implicit, t = {time:.2f} s (wall-pressure rise at {rise:.2f} s)", font_size=10)
        plotter.view_xy()
        plotter.camera.focal_point = (2.6, 0.35, 0.0)
        plotter.camera.position = (2.6, 0.35, 3.0)
        plotter.camera.parallel_projection = True
        plotter.camera.parallel_scale = 0.42
        name = f"zhou_pressure_t{time:.2f}.png"
        plotter.screenshot(str(figdir / name))
        plotter.close()
        names.append(name)
    return names


def wet_bed(base, figdir):
    scene = load_scene(ROOT / "cases" / "janosi_wet_bed.toml")
    times = scene.output.frames
    fig, ax = plt.subplots(len(times), 1, figsize=(10, 2.2 * len(times)), sharex=True)
    have = False
    for scheme, color in (("implicit", "C0"), ("explicit", "C3")):
        folder = base / f"janosi_wet_bed_default_{scheme}"
        if not (folder / "summary.json").exists():
            continue
        have = True
        dx = json.loads((folder / "summary.json").read_text())["scene"]["numerics"]["dx"]
        for a, t in zip(ax, times):
            time, m = particle_frame(folder, t)
            a.set(ylabel="y [m]", title=f"t = {t:.2f} s", xlim=(0, 2.5), ylim=(0, 0.2))
            if abs(time - t) > 0.01:  # the run stopped before this time
                continue
            fluid = m.point_data["kind"] == 0
            x, y = m.points[fluid, 0], m.points[fluid, 1]
            bins = np.arange(0, 3.93 + dx, dx)
            idx = np.digitize(x, bins)
            top = np.full(len(bins), np.nan)
            np.fmax.at(top, idx - 1, y + 0.5 * dx)
            a.plot(bins + 0.5 * dx, top, color=color, lw=1, label=f"{scheme}")
    if not have:
        plt.close(fig)
        return None
    for a in ax:
        if a.lines:
            a.legend(fontsize=8)
    ax[-1].set_xlabel("x [m]")
    fig.tight_layout()
    fig.savefig(figdir / "janosi_wet_bed.png", dpi=90)
    plt.close(fig)
    return "janosi_wet_bed.png"


def pct(x):
    return f"{100 * x:.1f}%" if np.isfinite(x) else "-"


def write_report(base, docs):
    figdir = docs / "validation" / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    lines = ["# Validation against the experiments", "",
             "Generated by `python docs/validation/run.py` (runs in `runs/validation/`, not committed).",
             "Each case runs with the implicit scheme (C = 0.12, shifting 0.08) and the explicit",
             "scheme (C = 0.05, shifting 0.10) at two resolutions; all other keys are the case",
             "file's (consistent operators, paper weight; artificial viscosity c_a = 0.05 with the",
             "pressure floor for Martin & Moyce, c_a = 0.2 without it for Zhou and the wet bed).",
             "What the numbers mean, and where model and experiment differ: docs/validation_notes.md.", ""]
    lines += ["## Martin & Moyce 1952: dry-bed collapse", "",
              "Errors over the experimental points up to T = 3 (front) and tau = 3 (height): the",
              "largest relative error and the RMS of the differences in Z and in h/h0.", "",
              "| case | dx | scheme | fluid particles | steps | iterations/step | wall-clock | status | front: max rel. error | front RMS (Z) | height: max rel. error | height RMS |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for case in MM:
        for case_, dx, scheme, s, f, h in martin_moyce_rows(base, figdir, case):
            lines.append(f"| {case_} | {dx} | {scheme} | {s['fluid_particles']} | {s['steps']} | "
                         f"{s['iterations_mean']:.1f} | {s['wall_clock_s']:.0f} s | {s['status']} | "
                         f"{pct(f['max_relative'])} | {f['rms']:.3f} | {pct(h['max_relative'])} | {h['rms']:.3f} |")
    lines += [""] + [f"![{case}](validation/figures/{case}.png)" for case in MM] + [""]
    lines += ["## Zhou et al. 1999: dam break against a wall", "",
              f"Experimental clock offset t0 = {V.ZHOU_T0} s for all three records (data/README.md).",
              "H1, H2: RMS of (h_model - h_exp)/H over the points up to t sqrt(g/H) = 6. Wall pressure:",
              "first rise (p > 0.25 rho g H) and first peak (largest value within 1 of the rise), in",
              "t sqrt(g/H) and p/(rho g H); noise: RMS of p/(rho g H) minus its moving average over 0.2.", "",
              "| dx | scheme | fluid particles | steps | iterations/step | wall-clock | status | H1 RMS | H2 RMS | rise (model / exp) | first peak T (model / exp) | peak p (model / exp) | P noise |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for dx, scheme, s, h1, h2, rm, re, pm, pe, noise in zhou_rows(base, figdir):
        lines.append(f"| {dx} | {scheme} | {s['fluid_particles']} | {s['steps']} | {s['iterations_mean']:.1f} | "
                     f"{s['wall_clock_s']:.0f} s | {s['status']} | {h1['rms']:.3f} | {h2['rms']:.3f} | "
                     f"{rm:.2f} / {re:.2f} | {pm[0]:.2f} / {pe[0]:.2f} | {pm[1]:.2f} / {pe[1]:.2f} | {noise:.3f} |")
    lines += ["", "![zhou](validation/figures/zhou_1999.png)", ""]
    snaps = zhou_snapshots(base, figdir)
    if snaps:
        lines += ["Pressure field at the impact (implicit, default resolution; pyvista, off-screen):", ""]
        lines += [f"![zhou pressure](validation/figures/{name})" for name in snaps] + [""]
    wb = wet_bed(base, figdir)
    lines += ["## Janosi et al. 2004: wet bed", "",
              "No digitised data exists (data/README.md); the free surface (top of the fluid",
              "per dx-wide column) at the paper's four times, for comparison with its published figures.", ""]
    lines += ["| dx | scheme | fluid particles | steps | iterations/step | wall-clock | status | reached t |",
              "|---|---|---|---|---|---|---|---|"]
    for c, label, scheme, sets in runs():
        folder = base / f"{c}_{label}_{scheme}"
        if c != "janosi_wet_bed" or not (folder / "summary.json").exists():
            continue
        s, _ = load_run(folder)
        lines.append(f"| {s['scene']['numerics']['dx']} | {scheme} | {s['fluid_particles']} | {s['steps']} | "
                     f"{s['iterations_mean']:.1f} | {s['wall_clock_s']:.0f} s | {s['status']} | {s['final_time']:.3f} s |")
    lines.append("")
    if wb:
        lines += [f"![wet bed](validation/figures/{wb})", ""]
    (docs / "validation.md").write_text("\n".join(lines) + "\n")
    return docs / "validation.md"
