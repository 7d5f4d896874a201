"""Synolakis's solitary wave on a 1:19.85 beach (H/d = 0.3, breaking): prints the profiles'
errors, where the wave breaks and how far it runs up, and draws
docs/validation/figures/solitary_wave_runup.png.

    python docs/validation/solitary.py [--dx 0.05] [--end 18.2] [--runs runs/solitary_wave_runup]
    python docs/validation/solitary.py --write-table   (cases/solitary_wave_runup_paddle.csv)

cases/solitary_wave_runup.toml: still depth d = 1 m, the beach's toe 10 d from the paddle,
the wave made by a piston moved by Goring's law (``paddle_stroke``), at --dx to t = --end,
kept under --runs and reused. Time T = t sqrt(g/d) from the benchmark's origin: the wave
eta = H sech^2(gamma (x - X1)/d) centred X1 = 19.85 + arccosh(sqrt(20))/gamma seaward of
the shoreline, reached by the generated crest (moving at c = sqrt(g (d + H))) at
``origin()``. Columns:
- the profiles at T = 15 and 20 (before breaking) and 25, 30 (after) against the
  measured ones: RMS of eta/d at the measured points (x/d from the shoreline, seaward);
- where the wave breaks: the first frame whose front face is vertical (it falls from the
  crest to half the crest's height within 2 dx), and x/d where it does, against the
  record's 3.1 d, where its T = 20 front is vertical (eta 0.11 -> 0.19 d over 0.04 d);
- the run-up: the highest the water's shoreward tip (the front probe) reaches above the
  still water, R/d, against the lab's at H/d = 0.3 (runup_lab.csv, its points within
  0.01 of H/d = 0.3).
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from study import ROOT, arguments, runs_by_dx, save  # noqa: E402

from sph.output import read_pvd  # noqa: E402
from sph.probes import surface_height  # noqa: E402

CASE = "solitary_wave_runup"
TABLE = ROOT / "cases" / "solitary_wave_runup_paddle.csv"
DATA = ROOT / "data" / "synolakis_1987"
G = 9.81
D = 1.0  # still depth (m)
WAVE = 0.3  # H/d
SLOPE = 19.85  # the beach's cot(beta)
SHORE = 29.85  # the still shoreline's x in the scene (m): the toe at 10 m
PROFILE_TIMES = (15.0, 20.0, 25.0, 30.0)
BEFORE_BREAKING = (15.0, 20.0)
RECORD_BREAKING = 3.1  # x/d where the record's T = 20 front is vertical
TAU = 2.5  # s: the paddle's stroke is centred at t = TAU


def celerity(H=WAVE * D, d=D, g=G):
    """The solitary wave's speed c = sqrt(g (d + H))."""
    return np.sqrt(g * (d + H))


def paddle_stroke(t, H=WAVE * D, d=D, g=G, tau=TAU):
    """Goring's piston: X(t) = (H / (k d)) tanh(k (c (t - tau) - X)), k = sqrt(3 H / (4 d^3)),
    its displacement from the stroke's middle, solved by Newton's method; the stroke
    2 H / (k d) = sqrt(16 H d / 3)."""
    k, c = np.sqrt(3.0 * H / (4.0 * d**3)), celerity(H, d, g)
    a = H / (k * d)
    s = c * (np.asarray(t, dtype=float) - tau)
    X = np.zeros_like(s)
    for _ in range(50):
        th = np.tanh(k * (s - X))
        f = X - a * th
        X = X - f / (1.0 + a * k * (1.0 - th**2))
    return X


def write_table(step=0.02):
    """The paddle's displacement from its scene position, every ``step`` s over the stroke."""
    t = np.arange(0.0, 2.0 * TAU + 0.5 * step, step)
    x = paddle_stroke(t) - paddle_stroke(0.0)
    lines = ["# Goring's piston for a solitary wave H/d = 0.3 in d = 1 m (docs/validation/solitary.py "
             "--write-table): X = (H/(k d)) tanh(k (c (t - 2.5) - X)), k = sqrt(3H/(4d^3)), c = sqrt(g (d + H)), "
             "from its position at t = 0; held after the last row",
             "t_s,x_m,y_m,angle_deg"]
    lines += [f"{a:.3f},{b:.7f},0,0" for a, b in zip(t, x)]
    TABLE.write_text("\n".join(lines) + "\n")
    print(f"wrote {TABLE.relative_to(ROOT)}")


def origin():
    """The scene time (s) of the benchmark's T = 0: the generated crest, which leaves the
    stroke's middle at t = TAU, reaches X1 at c."""
    gamma = np.sqrt(0.75 * WAVE)
    x1 = SHORE - D * (SLOPE + np.arccosh(np.sqrt(20.0)) / gamma)
    middle = -paddle_stroke(0.0)
    return TAU + (x1 - middle) / celerity()


def scene_time(T):
    return origin() + T * np.sqrt(D / G)


def profile(points, dx, x_over_d):
    """eta/d at x/d from the shoreline (seaward) in a frame's fluid positions; NaN where dry."""
    h = 2.0 * dx
    out = []
    for xd in x_over_d:
        y = surface_height(points, SHORE - xd * D, dx, h)
        out.append((y - D) / D if y > 0 else np.nan)
    return np.array(out)


def measured(T):
    """(x/d, eta/d) of the record's profile at T."""
    a = np.loadtxt(DATA / f"profile_Hd0.3_T{T:g}.csv", delimiter=",", skiprows=2)
    return a[np.argsort(a[:, 0])].T


def frames(folder):
    """[(T, fluid positions)] of a run's frames."""
    import pyvista as pv
    out = []
    for t, name in read_pvd(folder / "particles.pvd"):
        frame = pv.read(folder / name)
        out.append(((t - origin()) * np.sqrt(G / D), frame.points[frame.point_data["kind"] == 0, :2]))
    return out


def enclosed_surface(points, fluid, free, dx):
    """The free-surface fluid particles with particles (fluid or wall) beyond 1.5 dx on
    all four sides, along their row and their column (within dx/2 of each): the edges
    of voids enclosed in the water, not of its top, its fronts or its ends."""
    out = np.zeros(len(points), dtype=bool)
    x, y = points[:, 0], points[:, 1]
    for i in np.flatnonzero(fluid & free):
        column, row = np.abs(x - x[i]) < 0.5 * dx, np.abs(y - y[i]) < 0.5 * dx
        out[i] = ((column & (y > y[i] + 1.5 * dx)).any() and (column & (y < y[i] - 1.5 * dx)).any()
                  and (row & (x > x[i] + 1.5 * dx)).any() and (row & (x < x[i] - 1.5 * dx)).any())
    return out


def voids(folder, dx):
    """[(T, enclosed free-surface particles, of which within 2.5 dx of a wall particle)]
    of a run's frames (:func:`enclosed_surface`)."""
    import pyvista as pv
    from scipy.spatial import cKDTree
    out = []
    for t, name in read_pvd(folder / "particles.pvd"):
        frame = pv.read(folder / name)
        points, kind = np.asarray(frame.points[:, :2]), frame.point_data["kind"]
        edge = enclosed_surface(points, kind == 0, frame.point_data["free_surface"].astype(bool), dx)
        near = cKDTree(points[kind == 1]).query(points[edge])[0] < 2.5 * dx if edge.any() else []
        out.append(((t - origin()) * np.sqrt(G / D), int(edge.sum()), int(np.count_nonzero(near))))
    return out


def profile_errors(series, dx):
    """{T: RMS of eta/d at the record's points} for the PROFILE_TIMES frames of ``series``."""
    errors = {}
    for T in PROFILE_TIMES:
        Tk, pos = min(series, key=lambda f: abs(f[0] - T))
        if abs(Tk - T) > 1e-3:
            continue
        x, eta = measured(T)
        model = profile(pos, dx, x)
        model = np.where(np.isnan(model), 0.0, model)  # dry where the record reads water: eta = 0 error
        errors[T] = float(np.sqrt(np.mean((model - eta) ** 2)))
    return errors


def breaking(series, dx):
    """(T, x/d) of the first frame (T >= 10) whose front face is vertical: the surface
    shoreward of the crest falls to half the crest's height within 2 dx, at the
    resolution of the profile; x/d where it does."""
    xs = np.arange(-SLOPE * 0.5, SLOPE, 0.5 * dx / D)
    for T, pos in series:
        if T < 10.0:
            continue
        eta = np.nan_to_num(profile(pos, dx, xs), nan=-1.0)  # (dry: below any crest's half)
        crest = int(np.argmax(eta))
        k = crest
        while k > 0 and eta[k] >= 0.5 * eta[crest]:
            k -= 1
        if (xs[crest] - xs[k]) * D <= 2.0 * dx * (1.0 + 1e-9):
            return T, float(xs[k])
    return np.nan, np.nan


def lab_runup():
    """(mean, min, max) R/d of the lab's points within 0.01 of H/d = 0.3."""
    a = np.loadtxt(DATA / "runup_lab.csv", delimiter=",", skiprows=2)
    near = a[np.abs(a[:, 0] - WAVE) <= 0.01, 1]
    return float(near.mean()), float(near.min()), float(near.max())


def runup(probes):
    """The largest R/d the shoreward tip reaches: (front - shoreline) / (19.85 d)."""
    return float(np.max(probes["front"]) - SHORE) / (SLOPE * D)


def figure(results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(PROFILE_TIMES), 1, figsize=(7, 8), sharex=True)
    for ax, T in zip(axes, PROFILE_TIMES):
        x, eta = measured(T)
        ax.plot(x, eta, "k.", ms=3, label="Synolakis 1987")
        for dx, series in results:
            Tk, pos = min(series, key=lambda f: abs(f[0] - T))
            xs = np.arange(-12.0, 20.0, dx / D)
            ax.plot(xs, profile(pos, dx, xs), lw=1, label=f"dx = d/{D / dx:g}")
        ax.set(ylabel="eta / d", ylim=(-0.1, 0.6))
        ax.text(0.01, 0.8, f"T = {T:g}", transform=ax.transAxes)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set(xlabel="x / d from the shoreline (seaward)", xlim=(-12, 20))
    save(fig, ROOT / "docs" / "validation" / "figures" / "solitary_wave_runup.png", dpi=100)


def main():
    if "--write-table" in sys.argv:
        write_table()
        return
    args = arguments(__doc__, CASE, "0.05", 18.2)
    lab = lab_runup()
    print(f"T = 0 at t = {origin():.4f} s; profiles at t = "
          + ", ".join(f"{scene_time(T):.4f}" for T in PROFILE_TIMES) + " s")
    print("| dx | d/dx | fluid particles | " + " | ".join(f"profile RMS T = {T:g} (d)" for T in PROFILE_TIMES)
          + " | breaks at T | at x/d | run-up R/d | wall-clock (s) |")
    print("|---" * (7 + len(PROFILE_TIMES)) + "|")
    results = []
    for dx, summary, probes, _ in runs_by_dx(CASE, args):
        series = frames(Path(args.runs) / f"dx{dx:g}")
        results.append((dx, series))
        errors = profile_errors(series, dx)
        Tb, xb = breaking(series, dx)
        print(f"| {dx:g} | {D / dx:g} | {summary['fluid_particles']} | "
              + " | ".join(f"{errors.get(T, np.nan):.4f}" for T in PROFILE_TIMES)
              + f" | {Tb:.1f} | {xb:.2f} | {runup(probes):.3f} | {summary['wall_clock_s']:.0f} |")
    print(f"| the record | | | 0 | 0 | 0 | 0 | | {RECORD_BREAKING} | {lab[0]:.3f} ({lab[1]:.3f}-{lab[2]:.3f}) | |")
    figure(results)
    print()
    print("Voids: the free-surface particles enclosed by particles on all four sides (enclosed_surface), "
          "in the frames before the front turns vertical and after it")
    print("| dx | most before breaking | after breaking: least | most | in the last frame | of which within "
          "2.5 dx of the bed |")
    print("|---|---|---|---|---|---|")
    for dx, series in results:
        Tb, _ = breaking(series, dx)
        counts = voids(Path(args.runs) / f"dx{dx:g}", dx)
        before = [c for T, c, _ in counts if T < Tb]
        after = [c for T, c, _ in counts if T >= Tb]
        print(f"| {dx:g} | {max(before, default=0)} | {min(after, default=0)} | {max(after, default=0)} | "
              f"{counts[-1][1]} | {counts[-1][2]} |")


if __name__ == "__main__":
    main()
