"""The first sloshing mode of the still-water tank against linear theory: prints a table.

    python docs/validation/standing_wave.py [--dx 0.025,0.0125] [--periods 1.0]
                                            [--amplitude 0.02]

cases/hydrostatic_tank.toml (a tank 1 m long filled to H = 0.5 m), started from the
first mode's velocity at a flat surface (sph.validation.sloshing_velocity, |u| =
--amplitude m/s at the surface at mid-tank), both schemes at the default numerics
on one thread. The depth-mean horizontal velocity over 0.4 < x < 0.6 m changes sign
at T/4, 3T/4, ... (T = 2 pi / omega, omega^2 = g k tanh(k H), k = pi / L). Columns:
the steps, the implicit loop's passes per step, the first two zero crossings in
units of T/4 (linear theory: 1 and 3), and the largest reversed velocity between
them over the initial one (no damping: 1).
"""
import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from sph import validation as V  # noqa: E402
from sph.particles import FLUID, scene_particles  # noqa: E402
from sph.scene import load_scene  # noqa: E402
from sph.stepping import State, Stepper  # noqa: E402

SCENE = ROOT / "cases" / "hydrostatic_tank.toml"


def sloshing(dx, scheme, periods, amplitude):
    """(times, the mid-tank depth-mean u, passes of each step, the mode's period)."""
    scene = load_scene(SCENE, overrides=[f"numerics.dx={dx}", f'numerics.scheme="{scheme}"', "numerics.threads=1"])
    return free_oscillation(scene, periods, amplitude)


def filled_depth(fluid_positions, dx):
    """The depth of water that fluid particles on a dx lattice from the bed fill: the
    highest row's centre plus half a spacing."""
    return float(fluid_positions[:, 1].max()) + 0.5 * dx


def free_oscillation(scene, periods, amplitude, band=0.1):
    """A tank's water started from its first mode's velocity at a flat surface (|u| =
    ``amplitude`` at the surface at mid-tank) and run for ``periods`` of the mode: (times,
    the depth-mean u over |x - L/2| < ``band`` L, passes of each step, the mode's period
    in the depth the particles fill, whole spacings above the bed)."""
    length, g = scene.tank.length, scene.gravity_magnitude
    ps = scene_particles(scene)
    fluid = ps.kind == FLUID
    depth = filled_depth(ps.positions[fluid], scene.numerics.dx)
    _, _, period = V.sloshing_mode(length, depth, g)
    st = Stepper(scene, ps)
    u = np.where(fluid[:, None], V.sloshing_velocity(ps.positions, length, depth, amplitude), 0.0)
    p = np.where(fluid, scene.fluid.density * g * (depth - ps.positions[:, 1]), 0.0)
    state = State(ps.positions.copy(), u, p)
    mid = fluid & (np.abs(ps.positions[:, 0] - 0.5 * length) < band * length)
    times, mean_u, passes = [0.0], [u[mid, 0].mean()], []
    geom = None
    while state.time < periods * period:
        dt = st.time_step(state)
        state, report = st.step(state, dt, geom)
        state, geom = st.after_step(state, report, dt)
        times.append(state.time)
        mean_u.append(state.velocity[mid, 0].mean())
        passes.append(report.iterations)
    return np.array(times), np.array(mean_u), np.array(passes), period


def measures(t, u, period):
    """(the first two zero crossings in units of T/4, the largest reversed velocity
    between them over the initial one)."""
    crossings = V.zero_crossings(t, u) / (0.25 * period)
    between = (t > 0.25 * period) & (t < 0.75 * period)
    return crossings[:2], float(u[between].max() / -u[0]) if between.any() else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", default="0.025,0.0125", help="particle spacings [m], comma-separated")
    ap.add_argument("--periods", type=float, default=1.0, help="run length in periods of the mode")
    ap.add_argument("--amplitude", type=float, default=0.02, help="surface velocity at mid-tank [m/s]")
    args = ap.parse_args()
    print("| dx [m] | scheme | steps | passes/step | first zero crossing [T/4] | second [T/4] | reversed peak / initial |")
    print("|---|---|---|---|---|---|---|")
    for dx in (float(v) for v in args.dx.split(",")):
        for scheme in ("implicit", "explicit"):
            t, u, passes, period = sloshing(dx, scheme, args.periods, args.amplitude)
            crossings, peak = measures(t, u, period)
            cells = [f"{c:.3f}" for c in crossings] + [""] * (2 - len(crossings))
            print(f"| {dx:g} | {scheme} | {passes.size} | {passes.mean():.2f} | {cells[0]} | {cells[1]} | {peak:.3f} |",
                  flush=True)
    print("| linear theory | | | | 1 | 3 | 1 |")


if __name__ == "__main__":
    main()
