"""docs/validation.md and its figures from the runs of docs/validation/run.py."""
import json
import shutil
import sys
from collections import defaultdict
from functools import lru_cache
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cases import CASES, folder_name, runs  # noqa: E402
from sph import validation as V  # noqa: E402
from sph.output import read_pvd  # noqa: E402
from sph.scene import load_scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
COLOR = {"implicit": "C0", "explicit": "C3"}
LINE = {"case": "-", "paper": ":"}
MM = {"martin_moyce_square": ("square", 1.0, 0.057), "martin_moyce_2to1": ("2to1", 2.0, 0.05715)}


def load_run(folder):
    summary = json.loads((folder / "summary.json").read_text())
    probes = V.read_probes(folder / "probes.csv")
    return summary, probes


def ensembles(base, case):
    """{(resolution, scheme): [(seed, summary, probes), ...]} of the runs that exist."""
    out = defaultdict(list)
    for c, label, scheme, seed, _ in runs():
        folder = base / folder_name(c, label, scheme, seed)
        if c == case and (folder / "summary.json").exists():
            out[(label, scheme)].append((seed, *load_run(folder)))
    return out


def ordered(groups):
    """(resolution, scheme) groups: the case file's resolution first, implicit first."""
    rank = {"case": 0, "paper": 1, "implicit": 0, "explicit": 1}
    return sorted(groups.items(), key=lambda item: (rank[item[0][0]], rank[item[0][1]]))


def median_worst(values, worst=max):
    v = [x for x in values if np.isfinite(x)]
    return (float(np.median(v)), float(worst(v))) if v else (float("nan"), float("nan"))


def fmt(pair, digits=2, pct=False):
    m, w = pair
    if not np.isfinite(m):
        return "-"
    if pct:
        return f"{100 * m:.1f}% / {100 * w:.1f}%"
    return f"{m:.{digits}f} / {w:.{digits}f}"


def cells(errors, columns, at=""):
    """Table cells "median / worst" of each column over the runs' ``errors`` (as from
    sph.validation.scene_errors): (the measure's key, the worse of two values, digits,
    as a percentage); ``at`` a suffix of every key ("@3.37": at one end of the clock)."""
    return " | ".join(fmt(median_worst([e[key + at] for e in errors], worst), digits, pct)
                      for key, worst, digits, pct in columns)


# the case files' [[validation]] measures in the tables
MM_COLUMNS = (  # front lead, start delay, error after it, front and height errors
    ("front_lead", min, 2, True), ("front_delay", max, 2, False), ("front_delayed_max_relative", max, 2, True),
    ("front_max_relative", max, 2, True), ("height_max_relative", max, 2, True))
ZHOU_COLUMNS = (  # at P1: rise, mean over the impact, first peak, plateau, second-peak time, noise
    ("P1_rise", max, 2, False), ("P1_impact", min, 2, False), ("P1_peak", max, 2, False),
    ("P1_plateau", min, 2, False), ("P1_second_peak_time", max, 2, False), ("P1_noise", max, 3, False))
GAUGE_COLUMNS = (  # at each end of the clock: the RMS up to T = 6 and over T in [3, 5]
    ("H1_rms", max, 3, False), ("H2_rms", max, 3, False), ("H1_between_rms", max, 3, False),
    ("H2_between_rms", max, 3, False))
GAUGE_TIMES = ("H1_arrival", "H2_arrival", "H1_bore")  # the model's, in t sqrt(g/H)
RECORD_PROBE = "P1"  # the case file's probe at 0.2 H, compared with the pressure record


@lru_cache(maxsize=None)
def case_scene(case, dx):
    """The case file at the run's dx: its [[validation]] comparisons."""
    return load_scene(case, [f"numerics.dx={dx}"])


def run_errors(case, summary, probes):
    """A run's measures against the case file's [[validation]] comparisons."""
    return V.scene_errors(case_scene(case, summary["scene"]["numerics"]["dx"]), probes)


def comparisons(scene):
    """{probe: comparison} of a scene's [[validation]]."""
    return {c.probe: c for c in scene.validation}


def run_facts(members):
    done = [s for _, s, _ in members if s["status"] == "completed"]
    clock = np.median([s["wall_clock_s"] for _, s, _ in members])
    its = np.median([s["iterations_mean"] for _, s, _ in members])
    failed = [f"seed {seed}: {s['status'].removeprefix('diverged: ')} at t = {s['final_time']:.3f} s"
              for seed, s, _ in members if s["status"] != "completed"]
    return f"{len(done)} of {len(members)}", members[0][1]["fluid_particles"], its, clock, failed


def martin_moyce_section(base, figdir, case):
    column, n2, a = MM[case]
    scene = load_scene(case)
    series = ("front", "residual_height")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for i, name in enumerate(series):
        c = comparisons(scene)[name]
        ax[i].plot(*V.data_series(scene, c, c.data[0], 0.0), "ko", label="Martin & Moyce 1952")
    rows, notes = [], []
    for (label, scheme), members in ordered(ensembles(base, case)):
        errors = []
        for seed, s, p in members:
            if s["status"] != "completed":
                continue
            dx = s["scene"]["numerics"]["dx"]
            errors.append(run_errors(case, s, p))
            if seed == 0:
                run_scene = case_scene(case, dx)
                for i, name in enumerate(series):
                    ax[i].plot(*V.model_series(run_scene, comparisons(run_scene)[name], p), color=COLOR[scheme],
                               ls=LINE[label], label=f"{scheme}, a/{a / dx:.0f}")
        done, particles, its, clock, failed = run_facts(members)
        dx = members[0][1]["scene"]["numerics"]["dx"]
        rows.append(f"| a/{a / dx:.0f} | {scheme} | {particles} | {done} | {its:.1f} | {clock:.0f} s | "
                    f"{cells(errors, MM_COLUMNS)} |")
        notes += [f"- a/{a / dx:.0f}, {scheme}: {f}" for f in failed]
    ax[0].set(xlabel="T = n t sqrt(g/a)", ylabel="Z = x_front / a", xlim=(0, 3.5), title=f"{case}: surge front")
    ax[1].set(xlabel="tau = t sqrt(g/a)", ylabel="h(x=0) / (n^2 a)", xlim=(0, 3.5), title=f"{case}: residual height")
    for x in ax:
        x.legend(fontsize=8)
        x.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(figdir / f"{case}.png", dpi=90)
    plt.close(fig)
    head = ["| dx | scheme | fluid particles | completed | iterations/step | wall-clock (median) | "
            "front lead, smallest | start delay dT | error after dT | front error, no delay | height error |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    return head + rows, notes


POINT_MEASURES = ("onset", "rise", "impact", "plateau")  # at the wall point z = 0.16 m


def median_range(values):
    """ "median (smallest-largest)" of the finite values, "-" if none."""
    v = [x for x in values if np.isfinite(x)]
    return f"{np.median(v):.2f} ({min(v):.2f}-{max(v):.2f})" if v else "-"


def point_series(p):
    """A run's P_point probe (the pressure at the wall point z = 0.16 m) as
    (T, p/(rho g H)); None for a run without it."""
    if "P_point" not in p.dtype.names:
        return None
    return V.zhou_model(p["time"], p["H1"], p["H2"], p["P_point"])["P"]


def record_model(p):
    """A run's H1, H2 and P1 (the wall pressure at 0.2 H) in the record's variables."""
    return V.zhou_model(p["time"], p["H1"], p["H2"], p[RECORD_PROBE])


def record_span(values, digits=2):
    """ "a-b": the record's value over the ends of the clock (one number where they agree)."""
    lo, hi = min(values), max(values)
    return f"{lo:.{digits}f}" if f"{lo:.{digits}f}" == f"{hi:.{digits}f}" else f"{lo:.{digits}f}-{hi:.{digits}f}"


def zhou_section(base, figdir):
    """(the pressure table's lines, the gauges' table, notes on the runs that stopped,
    the table at the wall point z = 0.16 m against the frictionless references); saves
    the figure zhou_1999.png. The record at both ends of its clock (ZHOU_T0_RANGE)."""
    scene = load_scene("zhou_1999")
    compared = comparisons(scene)
    ends, _ = V.clock_offsets(compared[RECORD_PROBE].clock)
    refs = V.zhou_references()
    fig, ax = plt.subplots(4, 1, figsize=(9, 13))
    for t0, (marker, color) in zip(ends, ((".", "k"), ("x", "0.5"))):
        for i, name in enumerate(("H1", "H2", RECORD_PROBE)):
            ax[i].plot(*V.data_series(scene, compared[name], compared[name].data[0], t0), marker, color=color,
                       ms=4, label=f"Zhou et al. 1999 (t0 = {t0} s)")
    for (label, ref), color in zip(refs.items(), ("0.55", "0.35", "0.75")):
        ax[3].plot(*V.moving_average(*ref["P"], V.ZHOU_SENSOR_WINDOW), color=color, lw=2, label=label)
    ax[2].plot(*V.moving_average(*V.zhou_marrone_2011(), V.ZHOU_SENSOR_WINDOW), color="0.45", ls="--", lw=1.5,
               label="delta-SPH, H/dx = 320 (Marrone et al. 2011), its probe P1")
    rows, gauge_rows, notes, point_rows, record = [], [], [], [], None
    for (label, scheme), members in ordered(ensembles(base, "zhou_1999")):
        errors, points, tips = [], [], []
        for seed, s, p in members:
            if s["status"] != "completed" or RECORD_PROBE not in p.dtype.names:
                continue
            errors.append(run_errors("zhou_1999", s, p))
            record = record or errors[-1]  # the record's own measures are in every run's
            point = point_series(p)
            points.append(None if point is None else V.sensor_measures(*point))
            tips.append(V.front_arrivals(p["time"] * np.sqrt(9.81 / V.ZHOU_H), p["front"],
                                         s["scene"]["tank"]["length"], s["scene"]["numerics"]["dx"]))
            if seed == 0:
                dx = s["scene"]["numerics"]["dx"]
                run_scene = case_scene("zhou_1999", dx)
                model = {name: V.model_series(run_scene, c, p) for name, c in comparisons(run_scene).items()}
                sensor = V.moving_average(*model[RECORD_PROBE], compared[RECORD_PROBE].sensor)
                for i, series in enumerate((model["H1"], model["H2"], sensor)):
                    ax[i].plot(*series, color=COLOR[scheme], ls=LINE[label], lw=1, label=f"{scheme}, dx = {dx} m")
                if point is not None:
                    ax[3].plot(*V.moving_average(*point, V.ZHOU_SENSOR_WINDOW), color=COLOR[scheme], ls=LINE[label],
                               lw=1, label=f"{scheme}, dx = {dx} m")
        done, particles, its, clock, failed = run_facts(members)
        dx = members[0][1]["scene"]["numerics"]["dx"]
        rows.append(f"| {dx} | {scheme} | {particles} | {done} | {its:.1f} | {clock:.0f} s | "
                    f"{cells(errors, ZHOU_COLUMNS)} |")
        times = " | ".join(median_range([e[k] for e in errors]) for k in GAUGE_TIMES)
        gauge_rows.append(f"| {dx} | {scheme} | {times} | "
                          + " | ".join(cells(errors, GAUGE_COLUMNS, at=f"@{t0:g}") for t0 in ends) + " |")
        notes += [f"- dx = {dx}, {scheme}: {f}" for f in failed]
        points = [m for m in points if m is not None]
        if points:
            point_rows.append(f"| {dx} | {scheme} | {len(points)} | "
                              + " | ".join(median_range([t[i] for t in tips]) for i in range(2)) + " | "
                              + " | ".join(median_range([m[k] for m in points]) for k in POINT_MEASURES) + " |")
    for i, (name, yl) in enumerate((("H1", "h/H at x = 2.725 m"), ("H2", "h/H at x = 2.228 m"),
                                    ("P1", "p/(rho g H), right wall at 0.12 m (P1)"),
                                    ("P_point", "p/(rho g H), right wall at 0.16 m"))):
        ax[i].set(xlabel="t sqrt(g/H)", ylabel=yl, xlim=(0, 8), ylim=(-0.2, 1.5) if name[0] == "P" else (0, 0.8))
        if name == "P_point":  # (before the impact, out of the curves' way)
            ax[i].legend(fontsize=6, loc="upper left")
        else:
            ax[i].legend(fontsize=7)
        ax[i].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(figdir / "zhou_1999.png", dpi=90)
    plt.close(fig)
    def span(key, digits=2):
        """The record's value of a measure over the ends of the clock."""
        return record_span([record[f"{key}_record@{t0:g}"] for t0 in ends], digits) if record else "-"

    head = [f"| dx | scheme | fluid particles | completed | iterations/step | wall-clock (median) | "
            f"rise ({span('P1_rise')}) | mean over {V.ZHOU_IMPACT[0]}-{V.ZHOU_IMPACT[1]} "
            f"({span('P1_impact')}) | first peak ({span('P1_peak')}) | "
            f"plateau ({span('P1_plateau')}) | "
            f"second-peak time ({span('P1_second_peak_time')}) | pressure noise |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    between = next(m.window for m in compared["H1"].measures if m.key == "between_rms")
    rms = [f"{name} t0 = {t0}" for t0 in ends
           for name in ("H1 RMS", "H2 RMS", f"H1 RMS {between[0]:g}-{between[1]:g},",
                        f"H2 RMS {between[0]:g}-{between[1]:g},")]
    gauge_head = [f"| dx | scheme | H1 wets ({span('H1_arrival')}) | "
                  f"H2 wets ({span('H2_arrival')}) | "
                  f"bore at H1 ({span('H1_bore')}) | " + " | ".join(rms) + " |",
                  "|" + "---|" * (5 + len(rms))]
    ref = [V.sensor_measures(*r["P"]) for r in refs.values()]
    refspan = {key: f"{min(m[key] for m in ref):.2f}-{max(m[key] for m in ref):.2f}" for key in POINT_MEASURES}
    fronts = [V.front_arrivals(*r["front"], r["tank"], r["dx"]) for r in refs.values() if "front" in r]
    tipspan = [record_span([f[i] for f in fronts]) for i in range(2)]
    point_head = [f"| dx | scheme | runs | tip passes H2 ({tipspan[0]}) | tip at the wall ({tipspan[1]}) | "
                  f"onset ({refspan['onset']}) | rise ({refspan['rise']}) | mean over "
                  f"{V.ZHOU_IMPACT[0]}-{V.ZHOU_IMPACT[1]} ({refspan['impact']}) | plateau ({refspan['plateau']}) |",
                  "|---|---|---|---|---|---|---|---|---|"]
    return (head + rows, gauge_head + gauge_rows, notes, (point_head + point_rows if point_rows else []))


def particle_frame(folder, t):
    import pyvista as pv

    frames = read_pvd(folder / "particles.pvd")
    time, name = min(frames, key=lambda f: abs(f[0] - t))
    return time, pv.read(folder / name)


def zhou_snapshots(base, figdir):
    """The pressure field of the impact, rendered off-screen with pyvista."""
    import pyvista as pv

    folder = base / folder_name("zhou_1999", "case", "implicit", 0)
    if not (folder / "summary.json").exists():
        return []
    _, p = load_run(folder)
    model = record_model(p)
    rise = V.first_rise(*V.moving_average(*model["P"], V.ZHOU_SENSOR_WINDOW)) / np.sqrt(9.81 / V.ZHOU_H)
    names = []
    for t in ((rise + 0.05, rise + 0.3) if np.isfinite(rise) else (0.7, 1.0)):
        time, m = particle_frame(folder, t)
        m.point_data["p/(rho g H)"] = m.point_data["pressure"] / (1000 * 9.81 * V.ZHOU_H)
        plotter = pv.Plotter(off_screen=True, window_size=(1200, 420))
        plotter.add_mesh(m, scalars="p/(rho g H)", clim=(0, 1.2), cmap="viridis", point_size=9,
                         render_points_as_spheres=True, scalar_bar_args={"title": "p / (rho g H)"})
        plotter.add_text(f"Zhou, implicit, dx = 0.02 m, t = {time:.2f} s", font_size=10)
        plotter.view_xy()
        plotter.camera.focal_point = (2.6, 0.35, 0.0)
        plotter.camera.position = (2.6, 0.35, 3.0)
        plotter.camera.parallel_projection = True
        plotter.camera.parallel_scale = 0.42
        name = f"zhou_pressure_t{time:.2f}.png"
        plotter.screenshot(str(figdir / name))
        plotter.close()
        names.append(name)
    if names:  # the README's picture
        shutil.copyfile(figdir / names[-1], figdir / "zhou_pressure.png")
    return names


def wet_bed(base, figdir):
    scene = load_scene(ROOT / "cases" / "janosi_wet_bed.toml")
    times = scene.output.frames
    fig, ax = plt.subplots(len(times), 1, figsize=(10, 2.2 * len(times)), sharex=True)
    rows = []
    for (label, scheme), members in ordered(ensembles(base, "janosi_wet_bed")):
        seed, s, _ = members[0]
        folder = base / folder_name("janosi_wet_bed", label, scheme, seed)
        dx = s["scene"]["numerics"]["dx"]
        rows.append(f"| {dx} | {scheme} | {s['fluid_particles']} | {s['steps']} | {s['iterations_mean']:.1f} | "
                    f"{s['wall_clock_s']:.0f} s | {s['status']} | {s['final_time']:.3f} s |")
        for a, t in zip(ax, times):
            time, m = particle_frame(folder, t)
            a.set(ylabel="y [m]", title=f"t = {t:.2f} s", xlim=(0, 2.5), ylim=(0, 0.2))
            if abs(time - t) > 0.01:  # the run stopped before this time
                continue
            fluid = m.point_data["kind"] == 0
            x, y = m.points[fluid, 0], m.points[fluid, 1]
            bins = np.arange(0, scene.tank.length + dx, dx)
            top = np.full(len(bins), np.nan)
            np.fmax.at(top, np.digitize(x, bins) - 1, y + 0.5 * dx)
            a.plot(bins + 0.5 * dx, top, color=COLOR[scheme], lw=1, label=scheme)
    for a in ax:
        if a.lines:
            a.legend(fontsize=8)
    ax[-1].set_xlabel("x [m]")
    fig.tight_layout()
    fig.savefig(figdir / "janosi_wet_bed.png", dpi=90)
    plt.close(fig)
    head = ["| dx | scheme | fluid particles | steps | iterations/step | wall-clock | status | reached t |",
            "|---|---|---|---|---|---|---|---|"]
    return head + rows


def martin_moyce_residuals(base, case):
    """For the implicit regular lattice at the case file's resolution: a / dx, its
    start delay dT and, after it, the front's relative errors at the experimental
    points up to T = 3 that lie furthest below and above the measurements, each with
    its T; None without the run."""
    column, n2, a = MM[case]
    for seed, s, p in ensembles(base, case).get(("case", "implicit"), []):
        if seed != 0 or s["status"] != "completed":
            continue
        dx = s["scene"]["numerics"]["dx"]
        scene = case_scene(case, dx)
        c = comparisons(scene)["front"]
        m = next(m for m in c.measures if m.type == "best_delay")
        te, ze = V.data_series(scene, c, c.data[0], 0.0)
        delay = run_errors(case, s, p)[f"{c.name}_{m.key}"]
        keep = te <= m.upto + 1e-12
        rel = np.interp(te[keep] - delay, *V.model_series(scene, c, p)) / ze[keep] - 1.0
        lo, hi = int(np.argmin(rel)), int(np.argmax(rel))
        return a / dx, delay, (rel[lo], te[keep][lo]), (rel[hi], te[keep][hi])
    return None


def _off(rel):
    return f"{abs(100 * rel):.1f}% {'behind' if rel < 0 else 'ahead'}"


def martin_moyce_residual_lines(base):
    found = {case: martin_moyce_residuals(base, case) for case in MM}
    if any(v is None for v in found.values()):
        return []
    (n, dq, (lq, tlq), (hq, thq)), (_, dr, (lr, tlr), (hr, thr)) = (found["martin_moyce_square"],
                                                                   found["martin_moyce_2to1"])
    return ["  What one delay leaves is the shape of the front's history, not a constant lag",
            f"  (implicit, regular lattice, a/{n:.0f}). The square column's front, delayed by {dq:.2f}, lies",
            f"  {_off(lq)} at T = {tlq:.2f} and {_off(hq)} at T = {thq:.2f}: the model's front runs faster",
            "  late in the collapse than the measured one (the friction it leaves out). The 2:1",
            f"  column's, delayed by {dr:.2f}, is furthest off at T = {tlr:.2f} ({_off(lr)}) and {thr:.2f}",
            f"  ({_off(hr)}): the record's first point does not fit the ones after it, as its front",
            "  advances 0.11 a from T = 0 to 0.41 and again from 0.41 to 0.84, where a release",
            "  from rest advances about as T^2."]


def zhou_gauge_timing(base):
    """Medians over the implicit runs at the case resolution of: H1's depth just behind
    the tip (sph.validation.tip_depth, T in [2.2, 2.7]), the reflected bore's arrival at
    H1 (sph.validation.bore_arrival) and H1's largest depth over T in [5.4, 6]; and the
    record's, at each end of its clock. None without runs."""

    def measures(T, h):
        late = (T > 5.4) & (T < 6.0)
        return V.tip_depth(T, h), V.bore_arrival(T, h), float(h[late].max()) if late.any() else float("nan")

    model = []
    for seed, summary, probes in ensembles(base, "zhou_1999").get(("case", "implicit"), []):
        if summary["status"] == "completed":
            model.append(measures(*V.zhou_model(probes["time"], probes["H1"], probes["H2"], probes["P"])["H1"]))
    if not model:
        return None
    return (tuple(float(np.median(col)) for col in zip(*model)),
            [measures(*V.zhou(t0)["H1"]) for t0 in V.ZHOU_T0_RANGE])


def zhou_p1_lines(base):
    """The P1 measures' medians over the implicit runs at the case resolution, against
    the record's at the ends of its clock; [] without runs."""
    errors = [run_errors("zhou_1999", summary, probes)
              for seed, summary, probes in ensembles(base, "zhou_1999").get(("case", "implicit"), [])
              if summary["status"] == "completed" and RECORD_PROBE in probes.dtype.names]
    if not errors:
        return []
    keys = ("rise", "impact", "plateau")
    m = {k: float(np.median([e[f"P1_{k}"] for e in errors])) for k in keys}
    ends = [k.split("@")[1] for k in errors[0] if k.startswith("P1_rise_record@")]
    r = {k: record_span([errors[0][f"P1_{k}_record@{t0}"] for t0 in ends]) for k in keys}
    return [f"  At P1 (median of the implicit runs at dx = 0.02 m) the pressure rises at T = {m['rise']:.2f}",
            f"  against the record's {r['rise']}, averages {m['impact']:.2f} rho g H over 2.9-3.4 against",
            f"  {r['impact']} and {m['plateau']:.2f} over the plateau against {r['plateau']}."]


def zhou_timing_lines(base):
    measured = zhou_gauge_timing(base)
    if measured is None:
        return []
    (early, bore, late), record = measured
    early_x, bore_x, late_x = (record_span(col, digits) for col, digits in zip(zip(*record), (3, 2, 2)))
    ends = " and ".join(f"{t0}" for t0 in V.ZHOU_T0_RANGE)
    return [f"  Just behind the tip (T = 2.2-2.7) H1 reads {early:.3f} H against the record's {early_x} H",
            f"  (median of the implicit runs at dx = 0.02 m; the record at t0 = {ends} s). The reflected",
            f"  bore reaches H1 at T = {bore:.2f} against {bore_x} and lifts it to {late:.2f} H against {late_x} H",
            "  (the gauges read the water on the vertical through them, as a wave gauge does: an",
            "  overturning jet adds its own thickness, not the air under it)."]


def write_report(base, docs):
    figdir = docs / "validation" / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    paper = {case: r["paper"] for case, r in CASES.items() if "paper" in r}
    lines = [
        "# Validation against the experiments", "",
        "Every case runs at the defaults (the case files set only geometry, resolution, end time,",
        "output and probes): frictionless walls, c_a = 0.2 between fluid particles, the implicit",
        "scheme at C = 0.25 with Anderson mixing, the explicit one at C = 0.1. Each row is an",
        "ensemble: the regular lattice and six lattices moved by a seeded 1%-of-dx disorder at the",
        "case file's resolution, the regular lattice and two of the disordered ones at the source paper's "
        f"({', '.join(f'{c} dx = {dx}' for c, dx in paper.items())}).",
        "Cells give the median / the worst member over the completed runs. Wall-clock: one thread",
        "each, two runs at a time on a 2-core machine.", "",
        "Regenerate: `python docs/validation/run.py` (runs in `runs/validation/`, resumable; 20-40",
        "minutes on 2 cores), or `--report-only` to rebuild this page from existing runs.", ""]
    lines += ["## What the tables show", "",
              "- **Martin & Moyce.** The fronts lead the measurements, as an instant release on a",
              "  frictionless bed should: the experiment's gate took time to lift, and its bed had",
              "  friction. (The 2:1 column's front is behind at the first point only, T = 0.41:",
              "  see below.) One start",
              "  delay of 0.1-0.25 in T removes most of the lead; what remains, 4-8%, does not fall",
              "  with resolution.",
              *martin_moyce_residual_lines(base),
              "- **Zhou.** The record's pressure is compared with the literature's probe P1, 0.2 H",
              "  above the bed at the far wall (the lower edge of Zhou's 90 mm sensor, where",
              "  Colagrossi & Landrini 2003 and Marrone et al. 2011 read it), and the record's clock",
              "  at both ends of the range it is known to, t0 = 3.37 and 3.43 s (data/README.md).",
              *zhou_p1_lines(base),
              "  At the sensor's centre, z = 0.16 m, three frictionless SPH solutions at H/dx = 400",
              "  agree with each other (data/README.md; the table at the wall point below): their",
              "  tips reach the wall at 2.37, and their pressure there rises at 3.50-3.54 and averages",
              "  0.19-0.20 rho g H over 2.9-3.4. The model's P_point is held to them.",
              *zhou_timing_lines(base),
              "  PySPH's SISPH on the same scene and particles (docs/performance.md, \"Against",
              "  PySPH\") reaches the wall at T = 2.33-2.39.",
              "- **Zhou at finer lattices** (`python docs/validation/zhou_resolution.py`: the regular",
              "  lattice to t = 1.0 s, implicit scheme). From dx = 0.02 m to 0.0118 and 0.0059 m (1,800",
              "  to 20,706 fluid particles) the tip passes H2 at T = 1.56, 1.53 and 1.50 and reaches the",
              "  wall at 2.56, 2.46 and 2.40: onto frictionless SPH at H/dx = 400 (1.48 and 2.37). H1",
              "  just behind the tip reads 0.113, 0.114 and 0.111 H (the record 0.141-0.164 H; Ritter's",
              "  shallow-water solution of a frictionless dam break 0.103 H). At the wall point",
              "  z = 0.16 m the pressure rises at 3.14, 3.37 and 3.59 and averages 0.23, 0.20 and",
              "  0.18 rho g H over T = 2.9-3.4, where the three frictionless solutions rise at",
              "  3.50-3.54 and average 0.19-0.20: from the paper's resolution, 51 particles across the",
              "  column, the mean is theirs at 400. The record's impact at z = 0.16 m is not one of",
              "  resolution: no frictionless solver has it there. At P1 the pressure rises at 2.76,",
              "  2.76 and 2.75 (the record 2.52-2.77) and averages 0.49, 0.47 and 0.44 rho g H over",
              "  2.9-3.4, a fifth to a quarter under the record's 0.59-0.61; Marrone et al. (2011)'s",
              "  delta-SPH at its probe P1 reads the record's (rise 2.58, mean 0.64).",
              "- **Completion.** The completed column counts the ensemble members that reached the",
              "  end time; a member that stopped is listed under its table with its cause.", ""]
    lines += ["## Martin & Moyce 1952: collapse of a column on a dry bed", "",
              "The front over the experimental points up to T = 3: its smallest lead over the",
              "measurements (positive: ahead at every point), the start delay dT in [0, 0.35] that brings",
              "it closest (instant-release models lead the experiment's lifted gate by 0.2-0.3) and the",
              "largest relative error left after it; the largest relative errors of the front and of",
              "the residual height without a delay.", ""]
    for case in MM:
        rows, notes = martin_moyce_section(base, figdir, case)
        lines += [f"### {case}", ""] + rows + [""] + notes + ([""] if notes else [])
        lines += [f"![{case}](validation/figures/{case}.png)", ""]
    rows, gauge_table, notes, point_table = zhou_section(base, figdir)
    zhou = comparisons(load_scene("zhou_1999"))
    p1, h1 = ({m.key: m for m in zhou[name].measures} for name in (RECORD_PROBE, "H1"))
    (lo, hi), _ = V.clock_offsets(zhou[RECORD_PROBE].clock)
    lines += ["## Zhou et al. 1999: dam break against a wall", "",
              f"The gate opens at t0 in [{lo}, {hi}] s on the record's clock (data/README.md): the record",
              f"is read at both ends, t0 = {lo} and {hi} s, and its values in the headings are the range",
              "over them. The measures are the case file's `[[validation]]` comparisons (docs/outputs.md).",
              "The model's wall pressure at the case file's probe P1 (0.2 H, the literature's probe) is",
              f"read through a sensor of {zhou[RECORD_PROBE].sensor:g} in t sqrt(g/H) (25 ms), the digitised "
              "record's resolution:",
              f"rise (p > {p1['rise'].level:g} rho g H), mean over the impact's {list(p1['impact'].window)}, first "
              f"peak (largest within {p1['peak'].window[1]:g}",
              f"after the rise), plateau (mean over {list(p1['plateau'].window)}) and second-peak time (largest in "
              f"{list(p1['second_peak'].window)}).",
              f"Noise: RMS of the raw pressure minus its moving average over {p1['noise'].width:g}. Times in "
              "t sqrt(g/H), pressures in rho g H.", ""]
    lines += rows + [""] + notes + ([""] if notes else [])
    lines += ["The gauges H1, H2 (the case file's `depth` probes: the wetted length of the vertical",
              f"through the gauge, docs/outputs.md): when each first wets (h > {h1['arrival'].level:g} H, held for",
              f"{h1['arrival'].hold:g}), when the reflected bore reaches H1 (h {h1['bore'].level:g} H above its "
              f"mean over {list(h1['bore'].baseline)},",
              f"after T = {h1['bore'].after:g}), each the median and range of the ensemble; the RMS of (h_model - "
              f"h_exp)/H up to T = {h1['rms'].upto:g}",
              f"and over {list(h1['between_rms'].window)} (between the surge and the reflected bore) at each end "
              "of the clock, median / worst:", ""]
    lines += gauge_table + [""]
    if point_table:
        lines += ["At the wall point z = 0.16 m (the case file's `pressure` probe P_point, the",
                  "sensor's centre), the same runs against three frictionless SPH solutions at",
                  "H/dx = 400 (data/README.md: TrixiParticles.jl's WCSPH and EDAC, and De Courcy et",
                  "al. 2024's incompressible delta-SPH; simulations, not measurements), read through",
                  f"the same 0.1 sensor (onset: first p > {V.ZHOU_ONSET} rho g H), with the surge tip (the largest",
                  "fluid x: when it passes gauge H2 and comes within dx of the wall); the references' range",
                  "in the headings, the median and range of each ensemble in the cells:", ""] + point_table + [""]
    lines += ["![zhou](validation/figures/zhou_1999.png)", ""]
    snaps = zhou_snapshots(base, figdir)
    if snaps:
        lines += ["The pressure field after the impact (implicit, dx = 0.02 m, regular lattice):", ""]
        lines += [f"![zhou pressure](validation/figures/{name})" for name in snaps] + [""]
    lines += ["## Janosi et al. 2004: dam break over a wet bed", "",
              "No digitised measurements exist (data/README.md): the free surface (the top of the",
              "fluid in each dx-wide column) at the paper's four times, to hold against its figures.", ""]
    lines += wet_bed(base, figdir) + ["", "![wet bed](validation/figures/janosi_wet_bed.png)", ""]
    # the scenes with wall bodies: their own scripts measure them (each section names its command)
    lines += (docs / "validation" / "bodies.md").read_text().rstrip("\n").split("\n")
    lines += [""] + (docs / "validation" / "moving.md").read_text().rstrip("\n").split("\n")  # walls that move
    (docs / "validation.md").write_text("\n".join(lines) + "\n")
    return docs / "validation.md"
