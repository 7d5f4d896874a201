"""Piston and flap wave-makers against Biesel's transfer function: prints a table and draws
docs/validation/figures/wavemaker.png.

    python docs/validation/wavemaker.py [--dx 0.015] [--kh 0.5,1,2] [--height 0.2]
                                        [--paddles piston,flap] [--runs runs/wavemaker]

cases/wavemaker_piston.toml and cases/wavemaker_flap.toml (a flume 0.3 m deep) at each kh
(``--kh``): the paddle moved harmonically at the period of omega^2 = g k tanh(k h), with
the stroke S that makes Biesel's far-field height ``--height`` x h, grown over two
periods; the flume just long enough that the waves reflected from its end do not reach
the gauges before three steady waves have passed them (``flume_length``). Gauges at 2, 3
and 4 depths from the paddle read the surface (the height probe) over the steady
window (``window``). Biesel's theory is linear: its H is the height of the wave at the
paddle's frequency, 2 a_1, a_1 the first harmonic's amplitude in a least-squares fit of
the mean and three harmonics to the window's surface (``harmonics``). The columns: that
height against Biesel's (Biesel & Suquet 1951: piston H/S = 4 sinh^2 kh / (sinh 2kh +
2kh); flap, hinged at the bed, H/S = 4 (sinh kh / kh)(kh sinh kh - cosh kh + 1) /
(sinh 2kh + 2kh)); the crest-to-trough height of each wave between two up-crossings of
the still level (the highest minus the lowest surface there), which the second
harmonic a_2 raises; and the period between up-crossings against the paddle's, the
means over the three gauges. An up-crossing counts once the surface has fallen half
the first harmonic's amplitude below the still level since the last one (the gauges
read the highest particle, in steps of up to dx).
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from study import ROOT, save  # noqa: E402

from sph import validation as V  # noqa: E402
from sph.scene import load_scene, parse_scene  # noqa: E402

G = 9.81
DEPTH = 0.3
PADDLES = ("piston", "flap")
GAUGES = (2.0, 3.0, 4.0)  # depths from the paddle
RAMP = 2.0  # periods
WAVES = 3  # steady waves read at each gauge


def wavenumber(omega, h=DEPTH, g=G):
    """k of omega^2 = g k tanh(k h) (Newton's method)."""
    k = omega * omega / (g * np.sqrt(np.tanh(omega * omega * h / g)))
    for _ in range(50):
        f = g * k * np.tanh(k * h) - omega * omega
        k -= f / (g * np.tanh(k * h) + g * k * h / np.cosh(k * h) ** 2)
    return k


def biesel(kh, paddle):
    """Far-field wave height over the paddle's full stroke at the still level, H/S."""
    s2 = np.sinh(2 * kh) + 2 * kh
    if paddle == "piston":
        return 4.0 * np.sinh(kh) ** 2 / s2
    return 4.0 * (np.sinh(kh) / kh) * (kh * np.sinh(kh) - np.cosh(kh) + 1.0) / s2


def wave(kh, h=DEPTH, g=G):
    """(period, group velocity) of kh in depth h."""
    k = kh / h
    omega = np.sqrt(g * k * np.tanh(kh))
    cg = 0.5 * (1.0 + 2.0 * kh / np.sinh(2.0 * kh)) * omega / k
    return 2.0 * np.pi / omega, cg


def window(kh, x, h=DEPTH):
    """(start, end) in s of the steady waves at x: from one period after the ramp's end
    has reached x at the group velocity, WAVES periods."""
    T, cg = wave(kh, h)
    start = (RAMP + 1.0) * T + x / cg
    return start, start + WAVES * T


def flume_length(kh, h=DEPTH):
    """The flume's length from the paddle: the reflection of the first waves (leaving the
    paddle at t = 0 at the group velocity) reaches the last gauge one period after its
    window ends."""
    T, cg = wave(kh, h)
    x = GAUGES[-1] * h
    return 0.5 * (cg * (window(kh, x, h)[1] + T) + x)


def scene(paddle, kh, height, dx, h=DEPTH):
    """The case of ``paddle`` at kh for a wave of ``height`` x h: its motion, flume and gauges."""
    raw = load_scene(f"wavemaker_{paddle}", [f"numerics.dx={dx}", "numerics.threads=1"]).to_dict()
    T, _ = wave(kh, h)
    stroke = height * h / biesel(kh, paddle)
    length = flume_length(kh, h)
    flume, body = raw["walls"]
    top = flume["points"][-1][1]
    flume["points"] = [flume["points"][0], [length, 0.0], [length, top]]
    motion = body["motion"]
    motion.update(period=float(T), ramp=RAMP)
    if paddle == "piston":
        motion["amplitude"] = [0.5 * stroke, 0.0]
    else:  # the stroke at the still level, about the hinge at the bed
        motion["angle_amplitude"] = float(np.degrees(np.arctan(0.5 * stroke / h)))
    raw["water"] = [{"x": [0.0, length], "y": [0.0, h]}]
    raw["probes"] = [{"type": "height", "name": f"eta_{g:g}h", "x": g * h} for g in GAUGES]
    raw["numerics"]["end_time"] = float(window(kh, GAUGES[-1] * h, h)[1])
    return parse_scene(raw), stroke


def run(paddle, kh, height, dx, runs):
    folder = Path(runs) / f"{paddle}_kh{kh:g}_H{height:g}_dx{dx:g}"
    summary = folder / "summary.json"
    sc, stroke = scene(paddle, kh, height, dx)
    if not summary.exists() or json.loads(summary.read_text())["status"] != "completed":
        from sph.simulation import run as simulate
        simulate(sc, folder, quiet=True, resume=(folder / "checkpoint.npz").exists())  # an interrupted run goes on
    return sc, stroke, json.loads(summary.read_text()), V.read_probes(folder / "probes.csv")


def finished(runs, height, dx):
    """[(paddle, kh)] of the completed runs under ``runs`` at this height and dx."""
    out = []
    for folder in sorted(Path(runs).glob(f"*_kh*_H{height:g}_dx{dx:g}")):
        paddle, kh = folder.name.split("_kh")[0], float(folder.name.split("_kh")[1].split("_H")[0])
        summary = folder / "summary.json"
        if paddle in PADDLES and summary.exists() and json.loads(summary.read_text())["status"] == "completed":
            out.append((paddle, kh))
    return out


def waves(t, eta, start, end, hysteresis=0.0):
    """(heights, periods) of the waves between up-crossings of 0 within [start, end]; an
    up-crossing counts once the surface has been below -``hysteresis`` since the last
    one, so that a gauge's one-particle dip as it crosses 0 is not a wave."""
    inside = (t >= start) & (t <= end)
    t, eta = np.asarray(t[inside]), np.asarray(eta[inside])
    up, armed = [], False
    for k in range(len(eta) - 1):
        armed = armed or eta[k] < -hysteresis
        if armed and eta[k] < 0.0 <= eta[k + 1]:
            up.append(k)
            armed = False
    up = np.array(up, dtype=np.int64)
    cross = t[up] - eta[up] * (t[up + 1] - t[up]) / (eta[up + 1] - eta[up])
    heights = [eta[a:b + 1].max() - eta[a:b + 1].min() for a, b in zip(up[:-1], up[1:])]
    return np.array(heights), np.diff(cross)


def harmonics(t, eta, period, n=3):
    """(mean, [a_1, ..., a_n]) of the least-squares fit of a mean and n harmonics of
    the period to eta(t): a_k the amplitude of the k-th."""
    w = 2.0 * np.pi / period
    columns = [np.ones_like(t)] + [f(k * w * t) for k in range(1, n + 1) for f in (np.cos, np.sin)]
    c, *_ = np.linalg.lstsq(np.column_stack(columns), eta, rcond=None)
    return c[0], np.hypot(c[1::2], c[2::2])


def measure(probes, kh, h=DEPTH):
    """(first-harmonic height 2 a_1, crest-to-trough height, second over first
    harmonic, period): the means over the gauges' steady windows."""
    first, crest, ratio, T = [], [], [], []
    period, _ = wave(kh, h)
    for g in GAUGES:
        eta = probes[f"eta_{g:g}h"] - h
        a, b = window(kh, g * h, h)
        inside = (probes["time"] >= a) & (probes["time"] <= b)
        _, amp = harmonics(probes["time"][inside], eta[inside], period)
        first.append(2.0 * amp[0])
        ratio.append(amp[1] / amp[0])
        heights, periods = waves(probes["time"], eta, a, b, hysteresis=0.5 * amp[0])
        crest += list(heights)
        T += list(periods)
    return float(np.mean(first)), float(np.mean(crest)), float(np.mean(ratio)), float(np.mean(T))


def figure(rows, height):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    kh = np.linspace(0.3, 3.0, 200)
    for paddle, colour in zip(PADDLES, ("C0", "C1")):
        ax.plot(kh, biesel(kh, paddle), color=colour, label=f"Biesel, {paddle}")
        pts = [(r[1], r[4] / r[3]) for r in rows if r[0] == paddle]
        if pts:
            ax.plot(*zip(*pts), "o", color=colour, label=f"SPH, {paddle}")
    ax.set(xlabel="kh", ylabel="H / S", title=f"Wave-makers, H = {height:g} h")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, ROOT / "docs" / "validation" / "figures" / "wavemaker.png", dpi=100)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.015)
    ap.add_argument("--kh", default="0.5,1,2")
    ap.add_argument("--paddles", default=",".join(PADDLES), help="comma-separated: piston, flap")
    ap.add_argument("--height", type=float, default=0.2, help="Biesel's wave height over the depth")
    ap.add_argument("--runs", default=str(ROOT / "runs" / "wavemaker"))
    args = ap.parse_args()
    print(f"h = {DEPTH} m, dx = {args.dx:g} m ({DEPTH / args.dx:.0f} per depth, "
          f"{args.height * DEPTH / args.dx:.1f} per wave height)")
    print("| paddle | kh | stroke S (m) | flume (m) | fluid particles | Biesel H (m) | first harmonic 2 a1 (m) "
          "| 2 a1 / Biesel - 1 | crest to trough (m) | a2 / a1 | period (s) | T / paddle's - 1 | wall-clock (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    paddles = [v.strip() for v in args.paddles.split(",") if v.strip()]
    bad = [v for v in paddles if v not in PADDLES]
    if bad:
        ap.error(f"--paddles: {', '.join(bad)} not one of {', '.join(PADDLES)}")
    for paddle in paddles:
        for kh in [float(v) for v in args.kh.split(",")]:
            sc, stroke, summary, probes = run(paddle, kh, args.height, args.dx, args.runs)
            H, crest, ratio, T = measure(probes, kh)
            T0, _ = wave(kh)
            target = biesel(kh, paddle) * stroke
            rows.append((paddle, kh, target, stroke, H))
            print(f"| {paddle} | {kh:g} | {stroke:.4f} | {flume_length(kh):.2f} | {summary['fluid_particles']} | "
                  f"{target:.4f} | {H:.4f} | {H / target - 1:+.1%} | {crest:.4f} | {ratio:.2f} | {T:.4f} | "
                  f"{T / T0 - 1:+.2%} | {summary['wall_clock_s']:.0f} |", flush=True)
    shown = {(r[0], r[1]) for r in rows}
    for paddle, kh in finished(args.runs, args.height, args.dx):  # the figure: every completed run of this H and dx
        if (paddle, kh) not in shown:
            sc, stroke, summary, probes = run(paddle, kh, args.height, args.dx, args.runs)
            rows.append((paddle, kh, biesel(kh, paddle) * stroke, stroke, measure(probes, kh)[0]))
    figure(sorted(rows), args.height)


if __name__ == "__main__":
    main()
