"""physics.compression_shift (sph.shifting.compression_shift): fluid denser than the
still lattice is shifted apart, down the gradient of its excess density; nothing
moves in still water, and nothing is pushed into a wall."""
from pathlib import Path

import numpy as np
import pytest

from sph.particles import FLUID, scene_particles
from sph.scene import load_scene
from sph.shifting import compression_shift, fluid_kernel_sum
from sph.stepping import Stepper

CASES = Path(__file__).resolve().parents[1] / "cases"
DX = 0.05


def stepper():
    """The Zhou tank at dx = 0.05 (12 x 12 fluid particles), compression shift on."""
    scene = load_scene(CASES / "zhou_1999.toml", overrides=[f"numerics.dx={DX}", "physics.compression_shift=0.5"])
    ps = scene_particles(scene)
    return scene, ps, Stepper(scene, ps)


def shift_at(st, positions, S=0.5):
    geom = st.geometry(positions)
    return compression_shift(geom, st.fluid, st.fluid_volumes, st.still_kernel_sum, S, DX, "quadratic"), geom


def test_still_water_is_not_shifted():
    scene, ps, st = stepper()
    geom = st.geometry(ps.positions)
    k = fluid_kernel_sum(geom, st.fluid_volumes, "quadratic")
    deep = st.fluid & ~geom.free_surface & (ps.positions[:, 1] > 3 * DX) & (ps.positions[:, 0] > 3 * DX)
    # the reference is the interior of the lattice, whatever the tank
    assert st.still_kernel_sum == pytest.approx(np.median(k[deep]), rel=1e-9)
    dr, _ = shift_at(st, ps.positions)
    assert not dr.any()


@pytest.mark.parametrize("case, dx", [("martin_moyce_square.toml", 0.01425), ("zhou_1999.toml", 0.15)])
def test_a_coarse_still_column_is_not_shifted(case, dx):
    """Most of a coarse column lies within h of a wall: the reference must still be the
    lattice interior's, or the still column is shifted at t = 0."""
    scene = load_scene(CASES / case, overrides=[f"numerics.dx={dx}", "physics.compression_shift=0.5"])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    geom = st.geometry(ps.positions)
    dr = compression_shift(geom, st.fluid, st.fluid_volumes, st.still_kernel_sum, 0.5, dx, "quadratic")
    assert not dr.any()


def test_walls_take_the_fluid_excess_so_uniform_compression_pushes_nothing_into_them(monkeypatch):
    """A uniform excess density everywhere (the kernel sum replaced): with the wall
    particles at their fluid neighbours' excess there is no gradient next to the bed;
    with excess 0 at the walls it would push the bottom rows into the bed."""
    import sph.shifting as shifting

    scene, ps, st = stepper()
    monkeypatch.setattr(shifting, "fluid_kernel_sum", lambda geom, v, kernel, rows=None: np.full(ps.n, 1.3 * st.still_kernel_sum))
    dr, geom = shift_at(st, ps.positions)
    x, y = ps.positions[:, 0], ps.positions[:, 1]
    bottom = st.fluid & (y < 2 * DX) & (x > 3 * DX) & (x < 9 * DX)  # away from the side wall and the surface
    assert bottom.sum() >= 8
    assert np.abs(dr[bottom]).max() < 1e-3 * DX


def test_a_compressed_patch_is_shifted_apart():
    scene, ps, st = stepper()
    fluid = np.nonzero(ps.kind == FLUID)[0]
    pos = ps.positions.copy()
    centre = pos[fluid].mean(axis=0)
    patch = fluid[np.linalg.norm(pos[fluid] - centre, axis=1) < 3 * DX]
    pos[patch] = centre + 0.7 * (pos[patch] - centre)  # twice the density
    dr, geom = shift_at(st, pos)
    moved = np.nonzero(np.linalg.norm(dr, axis=1) > 0)[0]
    assert len(moved) >= 8
    outward = np.einsum("ij,ij->i", dr[moved], pos[moved] - centre)
    assert (outward > 0).mean() > 0.9  # down the density gradient: away from the centre
    far = fluid[np.linalg.norm(pos[fluid] - centre, axis=1) > 3 * 2.5 * DX]
    assert not dr[far].any()
    assert not dr[ps.kind != FLUID].any() and not dr[geom.free_surface].any()


def test_a_compressed_layer_at_the_bed_stays_off_the_bed():
    """Fluid squeezed towards the bed. Its fluid kernel sum is truncated next to the bed,
    so the excess peaks inside the layer and the first rows are shifted towards the
    bed (a known limit of the option); the wall margin of the
    shift (dx/2) stops them: no fluid particle ends closer to the bed than dx/2 or
    than it was."""
    from sph.stepping import State

    scene, ps, st = stepper()
    fluid = ps.kind == FLUID
    pos = ps.positions.copy()
    low = fluid & (pos[:, 1] < 4 * DX)
    pos[low, 1] = 0.5 * DX + 0.75 * (pos[low, 1] - 0.5 * DX)  # rows nearer the bed, first row stays
    geom = st.geometry(pos)
    state = State(pos, np.zeros_like(pos), np.zeros(ps.n))
    shifted = st.shift(state, geom, 1e-3)
    dr = shifted.positions - pos
    assert np.abs(dr[fluid & (pos[:, 1] < 2 * DX)]).max() > 0  # compressed enough to be shifted
    assert (shifted.positions[fluid, 1] >= np.minimum(pos[fluid, 1], 0.5 * DX) - 1e-12).all()


def test_the_option_runs_and_without_it_nothing_changes(tmp_path):
    from sph.simulation import run

    base = [f"numerics.dx={DX}", "numerics.end_time=0.1", "numerics.scheme=explicit"]
    off = load_scene(CASES / "zhou_1999.toml", overrides=base)
    on = load_scene(CASES / "zhou_1999.toml", overrides=[*base, "physics.compression_shift=0.1"])
    zero = load_scene(CASES / "zhou_1999.toml", overrides=[*base, "physics.compression_shift=0"])
    for name, scene in (("off", off), ("on", on), ("zero", zero)):
        assert run(scene, tmp_path / name, quiet=True)["status"] == "completed"
    text = {name: (tmp_path / name / "probes.csv").read_text() for name in ("off", "on", "zero")}
    assert text["zero"] == text["off"]
    assert text["on"] != text["off"]  # the shift acts within the first 0.1 s


def test_the_compression_shift_acts_without_the_particle_shift(tmp_path):
    from sph.simulation import run

    base = [f"numerics.dx={DX}", "numerics.end_time=0.4", "numerics.scheme=explicit", "physics.shifting=0"]
    for name, extra in (("off", []), ("on", ["physics.compression_shift=0.1"])):
        scene = load_scene(CASES / "zhou_1999.toml", overrides=[*base, *extra])
        assert run(scene, tmp_path / name, quiet=True)["status"] == "completed"
    assert (tmp_path / "on" / "probes.csv").read_text() != (tmp_path / "off" / "probes.csv").read_text()
