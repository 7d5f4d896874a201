"""Walls of any shape ([[walls]]): the scene keys, the particles, visibility, the wall
guard, the probes on bodies, and still water around obstacles."""
import copy
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sph.particles import FIRST_BODY, FLUID, WALL, scene_particles
from sph.probes import BodyLayout, ProbeState, probe_values
from sph.scene import Probe, SceneError, load_scene, parse_scene, probe_columns
from sph.stepping import Stepper
from sph.walls import (hold_off_segments, segments_of, self_intersection, signed_distance,
                       visible_pairs)

CASES = Path(__file__).resolve().parents[1] / "cases"
RHO, G = 1000.0, 9.81


def scene_dict(dx=0.05, walls=None, water=None, probes=()):
    """A 2 m x 1 m tank with a bed body and a block, water 0.5 m deep."""
    return {
        "name": "bodies",
        "fluid": {"density": RHO},
        "tank": {"length": 2.0, "height": 1.0},
        "walls": walls if walls is not None else [
            {"name": "bed", "points": [[0.0, 0.0], [0.4, 0.0], [0.9, 0.1], [1.2, 0.1], [1.2, 0.0], [2.0, 0.0]]},
            {"name": "block", "points": [[1.4, 0.15], [1.7, 0.15], [1.7, 0.35], [1.4, 0.35]], "closed": True},
        ],
        "water": water if water is not None else [{"x": [0.0, 2.0], "y": [0.0, 0.5]}],
        "numerics": {"dx": dx, "end_time": 0.1},
        "probes": list(probes),
    }


def hydrostatic_state(particles, scene, depth):
    n = particles.n
    p = np.maximum(RHO * G * (depth - particles.positions[:, 1]), 0.0)
    return ProbeState(particles.positions, np.zeros((n, 2)), p, particles.kind, particles.wall_id,
                      np.zeros(n, dtype=bool), scene.numerics.dx, scene.numerics.h,
                      bodies=BodyLayout.of(scene, particles))


# --------------------------------------------------------------------------- #
# Scene keys and bad geometry
# --------------------------------------------------------------------------- #


def test_walls_and_water_polygons_round_trip():
    raw = scene_dict(water=[{"points": [[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.5]]},
                            {"x": [1.0, 2.0], "y": [0.0, 0.3]}])
    scene = parse_scene(raw)
    assert [w.name for w in scene.walls] == ["bed", "block"] and scene.walls[1].closed
    assert scene.water[0].points is not None and scene.water[1].points is None
    assert scene.water_height == 0.5
    assert parse_scene(scene.to_dict()) == scene


def test_a_scene_of_walls_alone_needs_no_tank():
    raw = scene_dict(walls=[{"name": "channel", "points": [[0.0, 1.0], [0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]}])
    del raw["tank"]
    scene = parse_scene(raw)
    assert scene.tank is None and scene.bounds == (0.0, 2.0, 0.0, 1.0)
    particles = scene_particles(scene)
    assert (particles.kind == FLUID).sum() == 40 * 10


@pytest.mark.parametrize("walls, key, words", [
    ([{"name": "a", "points": [[0.0, 0.1], [1.0, 0.1], [0.0, 0.3], [1.0, 0.3]], "closed": True}],
     "walls[0].points[3]", "crosses itself"),
    ([{"name": "a", "points": [[0.5, 0.1]]}], "walls[0].points", "at least 2 points"),
    ([{"name": "a", "points": [[0.5, 0.1], [0.6, 0.1]], "closed": True}], "walls[0].points", "at least 3"),
    ([{"name": "a", "points": [[0.5, 0.1], [0.51, 0.1], [0.9, 0.1]]}], "walls[0].points[0]", "shorter than"),
    ([{"name": "a", "points": [[0.5, 0.1], [math.nan, 0.2]]}], "walls[0].points[1][0]", "finite"),
    ([{"name": "a", "points": [[0.5, 0.1], [1.5, 0.1], [1.5, 0.13], [0.5, 0.13]], "closed": True}],
     "walls[0].points[0]", "thinner than"),
    ([{"name": "left", "points": [[0.5, 0.1], [0.9, 0.1]]}], "walls[0].name", "[tank]"),
    ([{"name": "a", "points": [[0.5, 0.1], [0.9, 0.1]]}, {"name": "a", "points": [[0.5, 0.3], [0.9, 0.3]]}],
     "walls[1].name", "unique"),
])
def test_bad_geometry_names_the_key_and_the_vertex(walls, key, words):
    with pytest.raises(SceneError) as err:
        parse_scene(scene_dict(walls=walls))
    assert err.value.key == key and words in str(err.value)


def test_water_inside_a_solid_or_outside_the_walls_is_refused():
    inside = [{"points": [[1.45, 0.2], [1.65, 0.2], [1.65, 0.3], [1.45, 0.3]]}]
    with pytest.raises(SceneError, match="inside a solid") as err:
        parse_scene(scene_dict(water=[{"x": [0.0, 1.0], "y": [0.2, 0.5]}] + inside))
    assert err.value.key == "water[1]"
    under_the_bed = [{"points": [[0.7, 0.0], [1.1, 0.0], [1.1, 0.05], [0.7, 0.05]]}]
    with pytest.raises(SceneError, match="water\\[0\\]"):
        parse_scene(scene_dict(water=under_the_bed))


def test_bodies_that_do_not_meet_are_refused_without_a_tank():
    channel = [{"name": "upstream", "points": [[0.0, 1.0], [0.0, 0.0], [0.9, 0.0]]},
               {"name": "downstream", "points": [[1.0, 0.0], [2.0, 0.0], [2.0, 1.0]]}]
    raw = scene_dict(walls=channel)
    del raw["tank"]
    with pytest.raises(SceneError, match="leak out between the bodies") as err:
        parse_scene(raw)
    assert err.value.key == "walls"
    channel[0]["points"][-1] = [1.0, 0.0]  # closed: the two bodies meet
    assert parse_scene(raw).tank is None
    # water that could only spill over a lower rim, or run up a beach, is held
    for bed, water in (([[0.0, 2.0], [0.0, 0.0], [2.0, 0.0], [2.0, 1.0]], {"x": [0.0, 2.0], "y": [0.0, 0.5]}),
                       ([[0.0, 1.0], [0.0, 0.0], [5.0, 0.0], [10.0, 0.5]], {"x": [0.0, 3.0], "y": [0.0, 0.3]})):
        raw = scene_dict(walls=[{"name": "basin", "points": bed}], water=[water])
        del raw["tank"]
        assert parse_scene(raw).tank is None


def test_force_probes_read_a_body_and_take_three_columns():
    scene = parse_scene(scene_dict(probes=[{"type": "force", "wall": "block"}, {"type": "force", "wall": "bed"}]))
    assert probe_columns(scene.probes[0]) == ("block_fx", "block_fy", "block_mz")
    assert [p.name for p in scene.probes] == ["block_force", "bed_force"]
    with pytest.raises(SceneError, match="'lid'") as err:
        parse_scene(scene_dict(probes=[{"type": "force", "wall": "lid"}]))
    assert err.value.key == "probes[0].wall"
    with pytest.raises(SceneError) as err:
        parse_scene(scene_dict(probes=[{"type": "wall_pressure", "wall": "block", "range": [0.0, 2.0]}]))
    assert err.value.key == "probes[0].range" and "length of body 'block'" in str(err.value)


def test_bad_geometry_exits_with_status_2_from_the_command_line(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("""name = "bad"
[fluid]
density = 1000.0
[tank]
length = 1.0
height = 1.0
[[walls]]
name = "bow"
points = [[0.2, 0.2], [0.8, 0.2], [0.2, 0.6], [0.8, 0.6]]
closed = true
[[water]]
x = [0.0, 1.0]
y = [0.0, 0.5]
[numerics]
dx = 0.05
end_time = 0.1
""")
    res = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(scene), "--out", str(tmp_path / "out")],
                         capture_output=True, text=True)
    assert res.returncode == 2
    assert "walls[0].points[3]" in res.stderr and "crosses itself" in res.stderr
    assert not (tmp_path / "out" / "probes.csv").exists()


def _mutated(rng, base):
    raw = copy.deepcopy(base)
    walls = raw["walls"]
    for _ in range(rng.integers(1, 4)):
        body = walls[rng.integers(len(walls))]
        pts = body["points"]
        what = rng.integers(8)
        k = int(rng.integers(len(pts)))
        if what in (0, 3) and not all(isinstance(v, float) for v in pts[k]):
            continue
        if what == 0:
            pts[k] = [float(v + rng.normal(0.0, 0.3)) for v in pts[k]]
        elif what == 1 and len(pts) > 1:
            del pts[k]
        elif what == 2:
            pts.insert(k, [float(v) for v in rng.uniform(-0.5, 2.5, 2)])
        elif what == 3:
            pts[k] = [float(pts[k][0] + 1e-4), pts[k][1]]
        elif what == 4:
            body["closed"] = not body.get("closed", False)
        elif what == 5:
            pts[k] = [math.nan, pts[k][1]] if rng.random() < 0.5 else [pts[k][0], "x"]
        elif what == 7 and rng.random() < 0.3:
            raw.pop("tank", None)  # the bodies alone: the leak check
        elif what == 6:
            raw["water"] = [{"points": [[float(a), float(b)] for a, b in rng.uniform(-0.5, 2.5, (rng.integers(2, 6), 2))]}]
        else:
            pts.reverse()
    return raw


def test_ten_thousand_mutated_geometries_raise_nothing_but_scene_errors():
    """Vertices moved, removed, added, doubled, NaN or not numbers; bodies opened or
    closed and reversed; random water polygons: the parser and the particle builder
    either build particles or raise SceneError."""
    rng = np.random.default_rng(41)
    base = scene_dict(dx=0.1)
    built = refused = 0
    for _ in range(10_000):
        raw = _mutated(rng, base)
        try:
            scene = parse_scene(raw)
        except SceneError:
            refused += 1
            continue
        particles = scene_particles(scene)
        assert np.isfinite(particles.positions).all() and np.isfinite(particles.normals).all()
        built += 1
    assert built > 1000 and refused > 1000


# --------------------------------------------------------------------------- #
# Particles on the fluid side, normals, visibility
# --------------------------------------------------------------------------- #


def test_fluid_fills_the_fluid_side_at_least_dx_over_2_from_every_wall():
    scene = parse_scene(scene_dict(dx=0.025))
    particles = scene_particles(scene)
    fluid = particles.kind == FLUID
    segments = segments_of([(w.points, w.closed) for w in scene.walls])
    d = signed_distance(particles.positions[fluid, 0], particles.positions[fluid, 1], segments)
    assert d.min() >= 0.5 * scene.numerics.dx * (1 - 1e-9)
    # no fluid inside the block or under the shelf
    x, y = particles.positions[fluid].T
    assert not ((x > 1.4) & (x < 1.7) & (y > 0.15) & (y < 0.35)).any()
    assert not ((x > 0.9) & (x < 1.2) & (y < 0.1)).any()
    wall = particles.kind == WALL
    assert np.allclose(np.hypot(*particles.normals[wall].T), 1.0)


def test_overlapping_water_polygons_fill_once():
    a = {"points": [[0.0, 0.2], [1.0, 0.2], [1.0, 0.5], [0.0, 0.5]]}
    b = {"points": [[0.5, 0.2], [1.5, 0.2], [1.5, 0.5], [0.5, 0.5]]}
    one = scene_particles(parse_scene(scene_dict(water=[a, b])))
    union = scene_particles(parse_scene(scene_dict(water=[{"points": [[0.0, 0.2], [1.5, 0.2], [1.5, 0.5],
                                                                       [0.0, 0.5]]}])))
    assert (one.kind == FLUID).sum() == (union.kind == FLUID).sum()


def wedge_scene(angle_deg, dx=0.02):
    """A solid wedge of the given tip angle on the bed, tip up, in still water."""
    half = math.radians(angle_deg) / 2
    height = 0.3
    base = height * math.tan(half)
    return scene_dict(dx=dx, walls=[{"name": "wedge", "points": [[1.0 - base, 0.0], [1.0 + base, 0.0],
                                                                  [1.0, height]], "closed": True}])


@pytest.mark.parametrize("angle", [30.0, 90.0])
def test_no_fluid_particle_sees_a_wall_particle_whose_normal_points_away(angle):
    """Convex and concave corners of any angle, and the wedge's junctions with the bed:
    every fluid-wall pair of the wall rows' and the fluid's neighbour lists has the
    wall's normal facing the fluid particle."""
    scene = parse_scene(wedge_scene(angle))
    particles = scene_particles(scene)
    stepper = Stepper(scene, particles)
    geom = stepper.geometry(particles.positions)
    nb = geom.nb
    i = nb.rows()
    j = nb.indices
    pos, nrm, kind = particles.positions, particles.normals, particles.kind
    pairs = (kind[i] == FLUID) & (kind[j] == WALL)
    facing = np.einsum("ij,ij->i", nrm[j[pairs]], pos[i[pairs]] - pos[j[pairs]])
    assert pairs.any() and facing.min() >= -1e-6 * scene.numerics.dx
    assert not (geom.weak & (kind == WALL) & ~geom.contact).any()


def test_fluid_on_one_side_of_a_thin_solid_does_not_see_the_other_side():
    """A plate 1.5 dx thick (thinner than the kernel's support) between two pools:
    no neighbour pair reaches across it."""
    dx = 0.02
    plate = [[0.99, 0.0], [1.02, 0.0], [1.02, 0.8], [0.99, 0.8]]
    raw = scene_dict(dx=dx, walls=[{"name": "plate", "points": plate, "closed": True}],
                     water=[{"x": [0.0, 1.0], "y": [0.0, 0.5]}, {"x": [1.0, 2.0], "y": [0.0, 0.3]}])
    scene = parse_scene(raw)
    particles = scene_particles(scene)
    stepper = Stepper(scene, particles)
    nb = stepper.geometry(particles.positions).nb
    x = particles.positions[:, 0]
    i, j = nb.rows(), nb.indices
    across = ((x[i] < 0.99) & (x[j] > 1.02)) | ((x[i] > 1.02) & (x[j] < 0.99))
    assert nb.h > 0.03 and not across.any()


def test_the_wall_guard_keeps_particles_off_every_segment():
    segments = segments_of([(((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)), True)])  # a unit solid
    rng = np.random.default_rng(3)
    old = rng.uniform(-0.5, 1.5, (4000, 2))
    d_old = signed_distance(old[:, 0], old[:, 1], segments)
    old = old[d_old > 0.0]
    step = rng.normal(0.0, 0.02, old.shape)  # moves of up to the margin, as in a time step
    step *= np.minimum(1.0, 0.05 / np.hypot(*step.T))[:, None]
    new = old + step
    held = hold_off_segments(old, new, segments, 0.05)
    d_old = signed_distance(old[:, 0], old[:, 1], segments)
    d_held = signed_distance(held[:, 0], held[:, 1], segments)
    # on the fluid side, the margin kept along each face; around a corner, where the
    # nearest wall changes from the vertex to a face, to within a tenth of it
    assert (d_held > 0.0).all()
    assert (d_held >= 0.9 * np.minimum(d_old, 0.05)).all()
    face = (held[:, 0] > 0.0) & (held[:, 0] < 1.0) | (held[:, 1] > 0.0) & (held[:, 1] < 1.0)
    assert (d_held[face & (d_old >= 0.05)] >= 0.05 - 1e-12).all()


def test_visible_pairs_is_symmetric():
    scene = parse_scene(wedge_scene(30.0))
    particles = scene_particles(scene)
    stepper = Stepper(scene, particles)
    nb = stepper.geometry(particles.positions).nb
    pairs = set(zip(nb.rows().tolist(), nb.indices.tolist()))
    assert all((j, i) in pairs for i, j in pairs)


# --------------------------------------------------------------------------- #
# Probes on bodies
# --------------------------------------------------------------------------- #


def test_force_on_a_submerged_block_is_its_buoyancy_in_hydrostatic_pressure():
    """The trapezoidal quadrature of the area vectors is exact for a linear pressure:
    F = rho g A upwards, no horizontal force, no moment about the centroid."""
    scene = parse_scene(scene_dict(dx=0.025, probes=[{"type": "force", "wall": "block"}]))
    particles = scene_particles(scene)
    fx, fy, mz = probe_values(scene.probes, hydrostatic_state(particles, scene, 0.5))
    area = 0.3 * 0.2
    assert fy == pytest.approx(RHO * G * area, rel=1e-12)
    assert abs(fx) < 1e-9 * RHO * G * area and abs(mz) < 1e-9 * RHO * G * area


def test_the_force_on_a_no_slip_wall_adds_the_shear_of_a_shear_flow_exactly():
    """A plate along y = 0 under a shear flow u = (gamma y, 0) and a uniform pressure p0:
    the fluid drags it by mu gamma per metre (its wetted length 1 m) and presses it by
    -p0; about its middle no moment; with free-slip walls (mu = 0) no drag."""
    dx, h, mu, gamma, p0 = 0.02, 0.05, 1.0e-3, 3.0, 250.0
    xw = np.arange(0.0, 1.0 + 1e-9, dx)
    xf, yf = np.meshgrid(np.arange(-0.2, 1.2 + 1e-9, dx), np.arange(0.5 * dx, 0.2, dx))
    positions = np.vstack([np.column_stack([xw, np.zeros_like(xw)]), np.column_stack([xf.ravel(), yf.ravel()])])
    n, m = len(positions), len(xw)
    kind = np.where(np.arange(n) < m, WALL, 0)
    wall_id = np.where(np.arange(n) < m, 4, -1)
    velocity = np.column_stack([gamma * positions[:, 1], np.zeros(n)])
    velocity[:m] = 0.0
    weight = np.full(m, dx)
    weight[[0, -1]] = 0.5 * dx
    area = weight[:, None] * np.array([[0.0, 1.0]])
    for viscosity, drag in ((mu, mu * gamma), (0.0, 0.0)):
        layout = BodyLayout({"plate": 4}, np.full(n, np.nan), {"plate": (np.arange(m), area)},
                            {"plate": (0.5, 0.0)}, viscosity=viscosity)
        state = ProbeState(positions, velocity, np.full(n, p0), kind, wall_id, np.zeros(n, dtype=bool), dx, h,
                           bodies=layout)
        fx, fy, mz = probe_values([Probe("force", "plate_force", wall="plate")], state)
        assert fx == pytest.approx(drag, rel=1e-12, abs=1e-15)
        assert fy == pytest.approx(-p0, rel=1e-12) and mz == pytest.approx(0.0, abs=1e-12)


def test_a_bodys_shear_is_read_where_the_walls_are_no_slip():
    free = parse_scene(scene_dict(probes=[{"type": "force", "wall": "block"}]))
    sticky = parse_scene({**scene_dict(probes=[{"type": "force", "wall": "block"}]),
                          "physics": {"walls": "no-slip"}, "fluid": {"density": RHO, "viscosity": 1.0e-3}})
    assert BodyLayout.of(free, scene_particles(free)).viscosity == 0.0
    assert BodyLayout.of(sticky, scene_particles(sticky)).viscosity == pytest.approx(RHO * 1.0e-3)


def test_force_on_a_block_standing_on_the_bed_leaves_out_its_base():
    """The block of cases/dam_break_obstacle.toml under still water 0.4 m deep, at its
    place and moved off the lattice by a quarter spacing (its foot then lies within
    0.3 dx of a bed particle, which stands for it): its base is not wetted, and the
    quadrature over its faces gives the hydrostatic load, no net horizontal force and
    the top pushed down by rho g (H - 0.24) over 0.12 m."""
    for x0 in (2.5, 2.505):
        block = f"walls[0].points=[[{x0}, 0.0], [{x0 + 0.12}, 0.0], [{x0 + 0.12}, 0.24], [{x0}, 0.24]]"
        scene = load_scene("dam_break_obstacle", ["numerics.dx=0.02", block])
        particles = scene_particles(scene)
        fx, fy, mz = probe_values([p for p in scene.probes if p.type == "force"],
                                  hydrostatic_state(particles, scene, 0.4))
        assert fx == pytest.approx(0.0, abs=1e-9), x0
        assert fy == pytest.approx(-RHO * G * (0.4 - 0.24) * 0.12, rel=1e-9), x0
        assert mz == pytest.approx(0.0, abs=1e-9), x0


def test_a_partly_covered_segment_is_integrated_where_it_is_wet():
    """A block standing on the shelf of the bed body covers 0.15 m of the shelf's
    0.3 m: the bed's vertical force is the hydrostatic load on its wetted length only."""
    raw = scene_dict(dx=0.025, probes=[{"type": "force", "wall": "bed"}], walls=[
        {"name": "bed", "points": [[0.0, 0.0], [0.4, 0.0], [0.9, 0.1], [1.2, 0.1], [1.2, 0.0], [2.0, 0.0]]},
        {"name": "post", "points": [[0.95, 0.1], [1.1, 0.1], [1.1, 0.3], [0.95, 0.3]], "closed": True}])
    bare = scene_dict(dx=0.025, probes=[{"type": "force", "wall": "bed"}])
    bare["walls"] = bare["walls"][:1]
    fy = [probe_values(parse_scene(r).probes, hydrostatic_state(scene_particles(parse_scene(r)), parse_scene(r), 0.5))[1]
          for r in (raw, bare)]
    assert fy[1] - fy[0] == pytest.approx(-RHO * G * (0.5 - 0.1) * 0.15, rel=1e-9)


def test_wall_pressure_round_a_polygon_includes_its_first_point():
    scene = load_scene("dam_break_obstacle", ["numerics.dx=0.02"])
    particles = scene_particles(scene)
    foot = [p for p in scene.probes if p.name == "p_face_low"]
    (mean,) = probe_values(foot, hydrostatic_state(particles, scene, 0.4))
    heights = np.arange(0.0, 0.12 + 1e-9, 0.02)  # the face's lower half, its foot included
    assert mean == pytest.approx(RHO * G * (0.4 - heights).mean(), rel=1e-12)


def test_wall_pressure_on_a_body_reads_by_arc_length():
    scene = parse_scene(scene_dict(dx=0.025, probes=[
        {"type": "wall_pressure", "name": "bottom_face", "wall": "block", "range": [0.0, 0.3]},
        {"type": "wall_pressure", "name": "shelf", "wall": "bed", "range": [0.4 + math.hypot(0.5, 0.1) + 0.1,
                                                                           0.4 + math.hypot(0.5, 0.1) + 0.2]}]))
    particles = scene_particles(scene)
    bottom, shelf = probe_values(scene.probes, hydrostatic_state(particles, scene, 0.5))
    assert bottom == pytest.approx(RHO * G * (0.5 - 0.15), rel=1e-12)
    assert shelf == pytest.approx(RHO * G * (0.5 - 0.1), rel=1e-12)
    assert particles.wall_id.max() == FIRST_BODY + 1


def test_depth_reads_the_water_above_the_local_bed():
    scene = parse_scene(scene_dict(dx=0.025, probes=[{"type": "depth", "name": "d", "x": 1.05}]))
    particles = scene_particles(scene)
    (depth,) = probe_values(scene.probes, hydrostatic_state(particles, scene, 0.5))
    assert depth == pytest.approx(0.4, abs=0.01 * 0.4)


# --------------------------------------------------------------------------- #
# Still water around obstacles
# --------------------------------------------------------------------------- #


def test_still_water_with_obstacles_stays_at_rest(tmp_path):
    """The bundled case as it is (H/40, 1 s, default keys): at rest to 1e-3 sqrt(g H),
    the pressure within 0.75 dx/H of hydrostatic at every fluid and wet wall particle,
    the block's force its buoyancy to 1%."""
    from sph.simulation import run
    import pyvista as pv

    scene = load_scene(CASES / "still_water_obstacles.toml")
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    last = pv.read(sorted(tmp_path.glob("particles_*.vtu"))[-1])
    H = scene.water_height
    kind = last.point_data["kind"]
    speed = np.linalg.norm(last.point_data["velocity"], axis=1)
    assert speed[kind == FLUID].max() <= 1e-3 * math.sqrt(G * H)
    y = last.points[:, 1]
    wet = (kind == FLUID) | ((kind == WALL) & (y < H - scene.numerics.dx))
    error = np.abs(last.point_data["pressure"] - RHO * G * (H - y))[wet] / (RHO * G * H)
    assert error.max() <= 0.75 * scene.numerics.dx / H
    probes = np.genfromtxt(tmp_path / "probes.csv", delimiter=",", names=True)
    buoyancy = RHO * G * 0.2 * 0.1
    assert probes["block_fy"][-1] == pytest.approx(buoyancy, rel=0.01)
    assert abs(probes["block_fx"][-1]) <= 0.01 * buoyancy


def test_a_body_on_a_bed_body_takes_the_junction_normal_a_tank_floor_gives():
    """A block standing on the bed: its corners on the bed take the bed's normal too
    (sph.particles._junction_normals), whether the bed is the [tank]'s floor or a wall
    body of a scene without a tank; the corner particles of the two scenes coincide and
    their normals agree to round-off."""
    block = {"name": "block", "points": [[0.8, 0.0], [1.2, 0.0], [1.2, 0.2], [0.8, 0.2]], "closed": True}
    water = [{"x": [0.0, 0.8], "y": [0.0, 0.4]}]
    in_tank = scene_dict(dx=0.05, walls=[copy.deepcopy(block)], water=water)
    in_tank["tank"] = {"length": 2.0, "height": 0.6}
    basin = {"name": "basin", "points": [[0.0, 0.6], [0.0, 0.0], [2.0, 0.0], [2.0, 0.6]]}
    no_tank = scene_dict(dx=0.05, walls=[basin, copy.deepcopy(block)], water=water)
    del no_tank["tank"]
    normals = []
    for raw in (in_tank, no_tank):
        ps = scene_particles(parse_scene(raw))
        at = [np.flatnonzero(np.hypot(*(ps.positions - c).T) < 1e-9) for c in ((0.8, 0.0), (1.2, 0.0))]
        assert all(k.size == 1 for k in at), at
        normals.append(ps.normals[np.concatenate(at)])
    np.testing.assert_allclose(normals[1], normals[0], atol=1e-12)
    assert (normals[0][:, 1] > 0.0).all()  # the bed's normal added: they lean up, into the water
