"""Write docs/stability.md, its tables and its figure from the sweeps.

    python docs/sweeps/report.py [--runs runs/sweeps]

Reads every ``<runs>/<sweep>/sweep.csv`` written by ``bash docs/sweeps/run.sh`` and
writes docs/stability.md, with its figure in ``docs/sweeps/figures/``.
"""
import argparse
import csv
import re
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sph.sweep import pareto_front

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
A = 0.057
T_SCALE = np.sqrt(9.81 / A)  # t sqrt(g/a) of the square column
SEED_KEYS = ("numerics.seed", "numerics.disorder")
# the front's largest relative error after its best start delay in [0, 0.35] (the
# measure of docs/validation.md: instant-release models lead the lifted gate)
FRONT_ERROR = "exp_front_delayed_max_relative"
SWEEP_COLORS = (("resolution", "C0"), ("courant", "C1"), ("tolerance", "C2"), ("ensemble", "C3"),
                ("acceleration", "C4"))


def read(base, name):
    f = base / name / "sweep.csv"
    return list(csv.DictReader(f.open())) if f.exists() else []


def grid_keys(rows):
    return [k for k in rows[0] if re.match(r"^(numerics|physics|fluid|surface|tank)\.", k)] if rows else []


def failure_mode(row):
    s = row["status"]
    if s == "completed":
        return "completed"
    m = re.sub(r"^diverged: ", "", s)
    return m


def number(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def groups(rows, by):
    g = defaultdict(list)
    for r in rows:
        g[tuple(r[k] for k in by)].append(r)
    return dict(sorted(g.items(), key=lambda kv: [number(v) if np.isfinite(number(v)) else v for v in kv[0]]))


def stability_table(rows, by, label):
    """One line per setting: completed/total, how the failures happened (with the
    earliest failure time in t sqrt(g/a)), the median front error of the completed."""
    out = [(f"| {' | '.join(k.split('.')[-1] for k in by)} | completed | failures (earliest T) | front error "
           f"(median of completed) | wall-clock [s] (median) | iterations/step |"),
           "|" + "---|" * (len(by) + 5)]
    for key, rs in groups(rows, by).items():
        ok = [r for r in rs if r["status"] == "completed"]
        fails = [r for r in rs if r["status"] != "completed"]
        modes = defaultdict(int)
        for r in fails:
            modes[failure_mode(r)] += 1
        first = min((number(r["final_time"]) for r in fails), default=float("nan")) * T_SCALE
        fm = ", ".join(f"{m} x{n}" for m, n in modes.items())
        fm = f"{fm} ({first:.2f})" if fails else "-"
        err = np.median([number(r.get(FRONT_ERROR)) for r in ok]) if ok else float("nan")
        wall = np.median([number(r["wall_clock_s"]) for r in rs])
        its = np.median([number(r["iterations_per_step"]) for r in rs])
        err_s = f"{100 * err:.1f}%" if np.isfinite(err) else "-"
        out.append(f"| {' | '.join(key)} | {len(ok)}/{len(rs)} | {fm} | {err_s} | {wall:.0f} | {its:.1f} |")
    return f"### {label}\n\n" + "\n".join(out) + "\n"


def largest_stable(rows, key="numerics.courant"):
    """Per scheme: the largest value of ``key`` below which every run completed."""
    out = {}
    for scheme, rs in groups(rows, ["numerics.scheme"]).items():
        values = sorted({number(r[key]) for r in rs})
        best = float("nan")
        for v in values:
            if all(r["status"] == "completed" for r in rs if number(r[key]) == v):
                best = v
            else:
                break
        out[scheme[0]] = best
    return out


def tradeoff_figure(base, figdir):
    """Front error against wall-clock: resolution x scheme x operators, Courant,
    tolerance; the Pareto front over all completed runs."""
    fig, ax = plt.subplots(figsize=(8, 5.5))
    pts = []  # one per setting (seeds pooled): median cost and error, only if every seed completed
    styles = {"implicit": "o", "explicit": "s"}
    for name, color in SWEEP_COLORS:
        rows = read(base, name)
        by = [k for k in grid_keys(rows) if k not in SEED_KEYS]
        for key, rs in (groups(rows, by).items() if rows else ()):
            errs = [number(r.get(FRONT_ERROR)) for r in rs]
            if any(r["status"] != "completed" for r in rs) or not np.all(np.isfinite(errs)):
                continue
            setting = dict(zip(by, key))
            scheme = setting.get("numerics.scheme", "implicit")
            e, w = float(np.median(errs)), float(np.median([number(r["wall_clock_s"]) for r in rs]))
            ax.plot(w, 100 * e, styles.get(scheme, "^"), color=color, mfc="none" if scheme == "explicit" else color,
                    ms=6, alpha=0.8)
            pts.append((w, e, name, setting, len(rs)))
    if pts:
        cost = np.array([p[0] for p in pts])
        err = np.array([p[1] for p in pts])
        front = pareto_front(cost, err)
        order = sorted(front, key=lambda i: cost[i])
        ax.plot(cost[order], 100 * err[order], "k--", lw=1, label="Pareto front")
        for i in order:
            lab = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in pts[i][3].items())
            ax.annotate(lab, (cost[i], 100 * err[i]), fontsize=6, xytext=(3, 3), textcoords="offset points")
    for name, color in SWEEP_COLORS:
        ax.plot([], [], "o", color=color, label=f"sweep: {name}")
    ax.plot([], [], "ko", label="implicit (filled)")
    ax.plot([], [], "ks", mfc="none", label="explicit (open)")
    ax.set(xscale="log", xlabel="wall-clock [s] (one core, shared machine)",
           ylabel="front error after the start delay, up to T = 3 [%]",
           title="Square dam break: front error against cost (completed runs)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(figdir / "tradeoff_square.png", dpi=90)
    plt.close(fig)
    return pts


def recommendations(pts, targets=(0.03, 0.05, 0.075, 0.10)):
    lines = [("| front error at most | cheapest setting whose every run completed | its error (median) | "
             "wall-clock [s] (median) |"), "|---|---|---|---|"]
    for t in targets:
        ok = [p for p in pts if p[1] <= t]
        if not ok:
            lines.append(f"| {100 * t:.1f}% | none of the sweeps | - | - |")
            continue
        w, e, name, keys, n = min(ok, key=lambda p: p[0])
        lab = ", ".join(f"{k}={v}" for k, v in keys.items())
        lines.append(f"| {100 * t:.1f}% | {lab} (sweep {name}, {n} of {n} runs completed) | {100 * e:.1f}% | {w:.1f} |")
    return "\n".join(lines) + "\n"


def resolution_table(rows):
    by = ["numerics.dx", "numerics.scheme", "numerics.operators"]
    out = [("| dx | scheme | operators | status | wall-clock [s] | steps | iterations/step | front error after "
            "the delay | start delay dT | front error, no delay | height error |"), "|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, rs in groups(rows, by).items():
        r = rs[0]
        fd, delay = number(r.get(FRONT_ERROR)), number(r.get("exp_front_delay"))
        fe, he = number(r.get("exp_front_max_relative")), number(r.get("exp_height_max_relative"))
        dx = f"a/{A / number(key[0]):.0f}"
        out.append(f"| {dx} | {key[1]} | {key[2]} | {r['status']} | {number(r['wall_clock_s']):.0f} | {r['steps']} | "
                   f"{number(r['iterations_per_step']):.1f} | "
                   f"{'-' if not np.isfinite(fd) else f'{100 * fd:.1f}%'} | {delay:.2f} | "
                   f"{'-' if not np.isfinite(fe) else f'{100 * fe:.1f}%'} | "
                   f"{'-' if not np.isfinite(he) else f'{100 * he:.1f}%'} |")
    return "\n".join(out) + "\n"


def zhou_table(rows):
    out = [("| dx [m] | scheme | status | reached t [s] | wall-clock [s] | iterations/step | H1 RMS | H2 RMS | "
           "P1 rise error | P1 peak error |"), "|---|---|---|---|---|---|---|---|---|---|"]
    for key, rs in groups(rows, ["numerics.dx", "numerics.scheme"]).items():
        r = rs[0]

        def f(k, fmt="{:.3f}", r=r):
            v = number(r.get(k))
            return fmt.format(v) if np.isfinite(v) else "-"
        out.append(f"| {key[0]} | {key[1]} | {r['status']} | {number(r['final_time']):.2f} | "
                   f"{number(r['wall_clock_s']):.0f} | {number(r['iterations_per_step']):.1f} | {f('exp_H1_rms')} | "
                   f"{f('exp_H2_rms')} | {f('exp_P1_rise_error', '{:.2f}')} | {f('exp_P1_peak_error', '{:.2f}')} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(ROOT / "runs" / "sweeps"))
    args = ap.parse_args()
    base = Path(args.runs)
    figdir = HERE / "figures"
    figdir.mkdir(exist_ok=True)

    page = ["# Stability and cost: the sweeps", "",
            "Where the solver runs and where it stops, and what each setting costs and buys, on",
            "ensembles of the square dam break (cases/martin_moyce_square.toml at dx = a/20 unless",
            "a table changes it, seeded 1%-of-dx disorder) and of Zhou's dam break at coarse",
            "resolutions, at the defaults but for the key each table varies. Every run either",
            "completes or stops with its cause; a table counts the completed runs and names the",
            "causes of the others, with the earliest stop in T = t sqrt(g/a). Front error: the",
            "largest relative error of the front against Martin & Moyce's points up to T = 3 after",
            "the start delay dT in [0, 0.35] that brings it closest, as in docs/validation.md",
            "(without the delay, a setting that slows the front looks better: it eats into the",
            "lead an instant release has over the lifted gate). Wall-clock: one thread a run,",
            "two runs at a time.", "",
            "The square column at a/20 is the mildest of the cases: both schemes complete there",
            "at Courant numbers up to 1, where Zhou's impact stops explicit runs above 0.1. The",
            "defaults are set on the validation matrix (docs/validation.md, docs/performance.md),",
            "and the cheapest settings below hold for this column only.", "",
            "Regenerate: `bash docs/sweeps/run.sh` (runs in `runs/sweeps/`, resumable; 10-20",
            "minutes on 2 cores), then `python docs/sweeps/report.py`.", "",
            "## Stability", ""]
    for name, by, label in (
            ("ensemble", ["physics.artificial_viscosity", "numerics.scheme"],
             "Artificial viscosity c_a (a/20, 4 seeds)"),
            ("courant", ["numerics.scheme", "numerics.courant"], "Courant number (a/20, 3 seeds)"),
            ("h_over_dx", ["numerics.scheme", "numerics.h_over_dx"], "Support radius h/dx (a/20, 3 seeds)"),
            ("disorder", ["numerics.scheme", "numerics.disorder"], "Initial lattice disorder, fraction of dx (a/20, 2 seeds)"),
            ("inviscid", ["numerics.scheme"], "Inviscid: nu = 0, c_a = 0 (a/20, 3 seeds)"),
            ("coarse", ["numerics.scheme"], "Very coarse column: 10 particles per height (a/10, 3 seeds)"),
            ("small_dt", ["numerics.scheme", "numerics.courant"], "Very small time steps (a/10)")):
        rows = read(base, name)
        if rows:
            page.append(stability_table(rows, by, label))
    courant = read(base, "courant")
    if courant:
        ls = largest_stable(courant)
        page.append("Largest Courant number up to which every run completed: "
                    + ", ".join(f"{k} {v:g}" for k, v in ls.items()) + ".\n")

    pts = tradeoff_figure(base, figdir)
    page += ["## Cost against accuracy", "",
             "Each point is one setting of the sweeps below (its seeds pooled: the median error and",
             "wall-clock, only where every seed completed); the dashed line joins the settings no",
             "other beats in both.", "", "![front error against cost](sweeps/figures/tradeoff_square.png)", ""]
    res = read(base, "resolution")
    if res:
        page.append("### Resolution x scheme x operators (square dam break, T = 3)\n\n" + resolution_table(res))
    acc = read(base, "acceleration")
    if acc:
        page.append(stability_table(acc, ["numerics.acceleration", "numerics.tolerance"],
                                    "Implicit loop: the paper's relaxation against Anderson mixing (a/20)"))
    tol = read(base, "tolerance")
    if tol:
        page.append(stability_table(tol, ["numerics.tolerance"], "Implicit loop tolerance (a/20)"))
    z = read(base, "zhou")
    if z:
        page.append("### Zhou et al. (coarse resolutions, to t = 2 s)\n\nErrors against the record (P1: the wall "
                    "pressure at 0.2 H), each the best over the record's clock range (cases/zhou_1999.toml).\n\n"
                    + zhou_table(z))
    page.append("### The cheapest setting for a front error (square dam break, from the runs above)\n\n"
                + recommendations(pts))
    (ROOT / "docs" / "stability.md").write_text("\n".join(page))
    print("wrote docs/stability.md, docs/sweeps/figures/tradeoff_square.png")


if __name__ == "__main__":
    main()
