"""Prescribed motions (sph.motion) and a tank that moves: its kinematics, its scene keys,
and the flow in its frame."""
import json

import numpy as np
import pytest
import pyvista as pv

from sph.cli import main
from sph.motion import frame_acceleration, kinematics, rotation
from sph.particles import FIRST_BODY
from sph.output import read_pvd
from sph.scene import Motion, SceneError, load_scene, parse_scene
from sph.simulation import run
from sph import validation as V
from sph.validation import read_probes

RHO, G = 1000.0, 9.81


def write_table(path, t, x, y=None, angle=None):
    y = np.zeros_like(t) if y is None else y
    angle = np.zeros_like(t) if angle is None else angle
    path.write_text("t_s,x_m,y_m,angle_deg\n" + "".join(f"{a:.17g},{b:.17g},{c:.17g},{d:.17g}\n" for a, b, c, d in
                                                        zip(t, x, y, angle)))
    return path


def motions(tmp_path):
    t = np.linspace(0.0, 2.0, 201)
    table = write_table(tmp_path / "table.csv", t, 0.05 * np.sin(3.0 * t) ** 2, 0.02 * t**3,
                        10.0 * np.sin(2.0 * t) ** 2)
    return [Motion(type="harmonic", amplitude=(0.03, -0.01), angle_amplitude=4.0, period=0.8, phase=30.0, ramp=1.5,
                   pivot=(0.2, 0.1)),
            Motion(type="velocity", velocity=(0.4, -0.1), start=0.2, stop=1.6, ramp=0.3, pivot=(0.0, 0.0)),
            Motion(type="table", file=str(table), pivot=(0.5, 0.0))]


def test_velocities_and_accelerations_are_the_displacements_derivatives(tmp_path):
    """Central differences of d, theta and of their rates against the rates and the
    accelerations kinematics() gives, for each motion type, and of a body point's
    position against its velocity and acceleration."""
    e = 1e-5
    x = np.array([[0.7, 0.3], [-0.2, 0.5]])
    for m in motions(tmp_path):
        for t in (0.35, 0.9, 1.37):
            k, before, after = kinematics(m, t), kinematics(m, t - e), kinematics(m, t + e)
            np.testing.assert_allclose(k.v, (after.d - before.d) / (2 * e), atol=1e-8)
            np.testing.assert_allclose(k.a, (after.v - before.v) / (2 * e), atol=1e-6)
            assert k.omega == pytest.approx((after.theta - before.theta) / (2 * e), abs=1e-8)
            assert k.alpha == pytest.approx((after.omega - before.omega) / (2 * e), abs=1e-6)
            np.testing.assert_allclose(k.velocity(x), (after.position(x) - before.position(x)) / (2 * e), atol=1e-8)
            np.testing.assert_allclose(k.acceleration(x), (after.velocity(x) - before.velocity(x)) / (2 * e),
                                       atol=1e-6)


def test_a_harmonic_motion_starts_from_rest_and_a_pushed_body_stops():
    h = Motion(type="harmonic", amplitude=(0.1, 0.0), angle_amplitude=5.0, period=1.0, phase=90.0, ramp=2.0,
               pivot=(0.0, 0.0))
    k = kinematics(h, 0.0)
    assert np.all(k.d == 0) and np.all(k.v == 0) and np.all(k.a == 0) and k.theta == k.omega == k.alpha == 0.0
    late = kinematics(h, 2.25)  # past the ramp: the full amplitude, a quarter period on from the phase's peak
    assert late.d[0] == pytest.approx(0.1 * np.sin(2 * np.pi * 2.25 + np.pi / 2), abs=1e-12)
    v = Motion(type="velocity", velocity=(0.5, 0.0), start=1.0, stop=4.0, ramp=0.5, pivot=(0.0, 0.0))
    assert kinematics(v, 0.5).d[0] == 0.0 and kinematics(v, 2.0).v[0] == 0.5 and kinematics(v, 2.0).a[0] == 0.0
    end = kinematics(v, 5.0)
    assert end.v[0] == 0.0 and end.d[0] == pytest.approx(0.5 * (4.0 - 1.0 - 0.5), rel=1e-12)


def test_a_table_holds_its_ends_and_interpolates_a_cubic_exactly(tmp_path):
    t = np.linspace(0.0, 1.0, 6)
    m = Motion(type="table", file=str(write_table(tmp_path / "m.csv", t, 0.3 * t**3 - t, angle=20.0 * t)),
               pivot=(0.0, 0.0))
    k = kinematics(m, 0.37)
    assert k.d[0] == pytest.approx(0.3 * 0.37**3 - 0.37, abs=1e-12) and k.a[0] == pytest.approx(1.8 * 0.37, abs=1e-9)
    assert k.theta == pytest.approx(np.radians(20.0 * 0.37), abs=1e-12)
    after = kinematics(m, 1.5)
    assert after.d[0] == pytest.approx(-0.7, abs=1e-12) and np.all(after.v == 0.0) and after.omega == 0.0


def test_the_frame_acceleration_of_a_rotating_tank():
    """Gravity turned into the tank's frame, the frame's own acceleration taken off, the
    centrifugal term outward, Euler's and Coriolis' across."""
    m = Motion(type="harmonic", amplitude=(0.0, 0.0), angle_amplitude=30.0, period=4.0, phase=0.0, ramp=0.0,
               pivot=(1.0, 0.0))
    k = kinematics(m, 0.5)
    x, u = np.array([[2.0, 0.0]]), np.array([[0.0, 1.0]])
    a = frame_acceleration(k, (0.0, -G), x, u)
    expected = rotation(-k.theta) @ np.array([0.0, -G]) - k.alpha * np.array([0.0, 1.0]) \
        + k.omega**2 * np.array([1.0, 0.0]) - 2.0 * k.omega * np.array([-1.0, 0.0])
    np.testing.assert_allclose(a[0], expected, rtol=1e-14)
    assert k.omega > 0 and k.alpha < 0  # (30 deg sin(pi t / 2) at t = 0.5)


def accelerated_box(tmp_path, a=2.0):
    t = np.arange(0.0, 2.0001, 0.05)
    write_table(tmp_path / "accel.csv", t, 0.5 * a * t * t)
    return {"name": "accelerated_box", "fluid": {"density": RHO},
            "tank": {"length": 0.5, "height": 0.5, "lid": True, "motion": {"type": "table", "file": "accel.csv"}},
            "water": [{"x": [0.0, 0.5], "y": [0.0, 0.5]}], "surface": {"free_surface": False},
            "numerics": {"dx": 0.025, "end_time": 1.0}, "output": {"interval": 0.25},
            "probes": [{"type": "pressure", "name": n, "x": x, "y": y}
                       for n, x, y in (("left", 0.1, 0.25), ("right", 0.4, 0.25), ("low", 0.25, 0.1),
                                       ("high", 0.25, 0.4))]}


def test_a_closed_tank_accelerated_uniformly_holds_the_hydrostatic_pressure_of_g_minus_a(tmp_path):
    """A closed tank full of water, pushed along x at a = 2 m/s^2 from rest (a motion
    table, its file beside the scene): the pressure's differences across it are
    rho (g - a) . dr to 0.1%, the water stays at rest in the tank (max speed relative to
    it <= 1e-3 sqrt(g H) after 1 s), and the frames show the tank moved by a t^2 / 2 with
    the water moving with it."""
    a = 2.0
    raw = accelerated_box(tmp_path, a)
    scene = parse_scene(raw, base=tmp_path)
    assert scene.tank.motion.file == str((tmp_path / "accel.csv").resolve())
    assert run(scene, tmp_path / "run", quiet=True)["status"] == "completed"
    p = read_probes(tmp_path / "run" / "probes.csv")
    assert p["left"][-1] - p["right"][-1] == pytest.approx(RHO * a * 0.3, rel=1e-3)
    assert p["low"][-1] - p["high"][-1] == pytest.approx(RHO * G * 0.3, rel=1e-3)
    time, name = read_pvd(tmp_path / "run" / "particles.pvd")[-1]
    frame = pv.read(tmp_path / "run" / name)
    assert time == pytest.approx(1.0)
    assert np.max(np.linalg.norm(frame.point_data["velocity_tank"], axis=1)) <= 1e-3 * np.sqrt(G * 0.5)
    first = pv.read(tmp_path / "run" / read_pvd(tmp_path / "run" / "particles.pvd")[0][1])
    np.testing.assert_allclose(frame.points[:, 0] - first.points[:, 0], 0.5 * a * time**2, atol=1e-6)
    np.testing.assert_allclose(frame.point_data["velocity"][:, 0], a * time, atol=1e-3 * np.sqrt(G * 0.5))


def test_a_dam_break_in_a_tank_moving_at_constant_velocity_flows_as_at_rest(tmp_path):
    """The same dam break in a tank at rest and in one moving at 0.7 m/s (a table of
    x = 0.7 t): the flow relative to the tank agrees within 1e-6 of its largest speed;
    the frames' velocities differ by the tank's."""
    still = load_scene("martin_moyce_square", ["numerics.dx=0.0057", "numerics.end_time=0.05",
                                               "output.interval=0.05"])
    t = np.linspace(0.0, 1.0, 11)
    write_table(tmp_path / "glide.csv", t, 0.7 * t)
    raw = still.to_dict()
    raw["tank"]["motion"] = {"type": "table", "file": "glide.csv"}
    moving = parse_scene(raw, base=tmp_path)
    for scene, out in ((still, "still"), (moving, "moving")):
        assert run(scene, tmp_path / out, quiet=True)["status"] == "completed"
    a, b = (pv.read(tmp_path / out / read_pvd(tmp_path / out / "particles.pvd")[-1][1]) for out in ("still", "moving"))
    top = np.max(np.linalg.norm(a.point_data["velocity"], axis=1))
    assert top > 0.1
    assert np.max(np.abs(b.point_data["velocity_tank"] - a.point_data["velocity"])) <= 1e-6 * top
    assert np.max(np.abs(b.point_data["velocity"] - a.point_data["velocity"] - [0.7, 0.0, 0.0])) <= 1e-6 * top
    pa, pb = read_probes(tmp_path / "still" / "probes.csv"), read_probes(tmp_path / "moving" / "probes.csv")
    assert np.max(np.abs(pa["front"] - pb["front"])) <= 1e-9


BOX_TOML = """
name = "box"
[fluid]
density = 1000.0
[tank]
length = 0.5
height = 0.5
lid = true
[tank.motion]
type = "harmonic"
amplitude = [0.02, 0.0]
angle_amplitude = 3.0
period = 0.5
ramp = 1.0
pivot = [0.25, 0.0]
[[water]]
x = [0.0, 0.5]
y = [0.0, 0.3]
[numerics]
dx = 0.025
end_time = 0.1
[output]
interval = 0.05
[[probes]]
type = "pressure"
name = "p"
x = 0.45
y = 0.05
"""


def test_a_rolling_tank_resumes_bit_identically_and_names_its_motion(tmp_path, capsys):
    """A tank rolled and swayed (a harmonic motion): sph run names the motion with its
    largest speed and acceleration; a run stopped and resumed writes the frames and
    probes of the run done in one go."""
    (tmp_path / "box.toml").write_text(BOX_TOML)
    scene = str(tmp_path / "box.toml")
    whole, split = tmp_path / "whole", tmp_path / "split"
    assert main(["run", scene, "--out", str(whole)]) == 0
    out = capsys.readouterr().out
    assert "tank frame" in out and "harmonic motion" in out and "largest speed" in out
    assert main(["run", scene, "--out", str(split), "--steps", "7", "--quiet"]) == 0
    assert main(["run", scene, "--out", str(split), "--resume", "--quiet"]) == 0
    assert (whole / "probes.csv").read_text() == (split / "probes.csv").read_text()
    for (_, name), (_, other) in zip(read_pvd(whole / "particles.pvd"), read_pvd(split / "particles.pvd")):
        a, b = pv.read(whole / name), pv.read(split / other)
        assert np.array_equal(a.points, b.points) and np.array_equal(a.point_data["velocity"], b.point_data["velocity"])
    summary = json.loads((whole / "summary.json").read_text())
    assert any(u["name"] == "tank frame" for u in summary["model"])


@pytest.mark.parametrize("motion, key, words", [
    ({"type": "table", "file": "missing.csv"}, "tank.motion.file", "cannot read"),
    ({"type": "table", "file": "one.csv"}, "tank.motion.file", "1 row"),
    ({"type": "table", "file": "back.csv"}, "tank.motion.file", "the times must increase; row 3"),
    ({"type": "table", "file": "nan.csv"}, "tank.motion.file", "row 2 is not finite"),
    ({"type": "table", "file": "wide.csv"}, "tank.motion.file", "5 columns"),
    ({"type": "harmonic", "period": 0.0}, "tank.motion.period", "> 0"),
    ({"type": "harmonic", "period": 1.0, "ramp": -1.0}, "tank.motion.ramp", ">= 0"),
    ({"type": "harmonic"}, "tank.motion.period", "required"),
    ({"type": "velocity", "velocity": [1.0, 0.0], "stop": 2.0, "ramp": 0.0}, "tank.motion.ramp", "> 0"),
    ({"type": "velocity", "velocity": [1.0, 0.0], "stop": 0.5, "ramp": 0.3}, "tank.motion.stop", r"start \+ 2 ramp"),
    ({"type": "velocity", "velocity": [1.0, float("nan")], "stop": 2.0, "ramp": 0.3}, "tank.motion.velocity[1]",
     "finite"),
    ({"type": "velocity", "velocity": [1.0, 0.0], "stop": 2.0, "ramp": 0.3, "period": 1.0}, "tank.motion.period",
     "not a key of a 'velocity' motion"),
    ({"type": "spline"}, "tank.motion.type", "'table', 'harmonic', 'velocity'"),
])
def test_bad_motion_input_is_refused_before_any_work(tmp_path, motion, key, words):
    write_table(tmp_path / "one.csv", np.array([0.0]), np.array([0.0]))
    write_table(tmp_path / "back.csv", np.array([0.0, 1.0, 0.5]), np.zeros(3))
    (tmp_path / "nan.csv").write_text("t,x,y,angle\n0,0,0,0\n1,nan,0,0\n")
    (tmp_path / "wide.csv").write_text("t,x,y,angle\n0,0,0,0,0\n")
    raw = accelerated_box(tmp_path)
    raw["tank"]["motion"] = motion
    with pytest.raises(SceneError, match=words) as err:
        parse_scene(raw, base=tmp_path)
    assert err.value.key == key


def gate_scene(dx=0.02, end=0.4, speed=1.5):
    """A column 0.2 m wide and 0.3 m high held by a gate 0.03 m thick, lifted at ``speed``."""
    return {"name": "gate", "fluid": {"density": RHO},
            "tank": {"length": 1.0, "height": 0.6},
            "walls": [{"name": "gate", "points": [[0.2, 0.0], [0.23, 0.0], [0.23, 0.5], [0.2, 0.5]], "closed": True,
                       "motion": {"type": "velocity", "velocity": [0.0, speed], "stop": 1.0, "ramp": 0.05}}],
            "water": [{"x": [0.0, 0.2], "y": [0.0, 0.3]}],
            "numerics": {"dx": dx, "end_time": end}, "output": {"interval": 0.05},
            "probes": [{"type": "front", "name": "front"}, {"type": "force", "wall": "gate"}]}


def test_a_lifted_gate_releases_the_column_and_leaves_no_particle_behind(tmp_path):
    """The gate holds the column with its hydrostatic load (rho g H^2 / 2 per metre, to
    1%) until it moves; lifted at 1.5 m/s it lets the column go, the front passes it,
    and once its foot is above the water no fluid particle is inside it, above the
    column's height or under its foot's path; the front trails the instant release's."""
    scene = parse_scene(gate_scene())
    assert run(scene, tmp_path, quiet=True)["status"] == "completed"
    p = read_probes(tmp_path / "probes.csv")
    assert p["gate_fx"][0] == pytest.approx(RHO * G * 0.3**2 / 2, rel=0.01) and abs(p["gate_fy"][0]) < 1e-9
    assert p["front"][-1] > 0.6
    instant = gate_scene()
    del instant["walls"]
    instant["probes"] = instant["probes"][:1]
    assert run(parse_scene(instant), tmp_path / "instant", quiet=True)["status"] == "completed"
    q = read_probes(tmp_path / "instant" / "probes.csv")
    for t in (0.1, 0.2, 0.3):  # the gate holds the front back
        assert np.interp(t, p["time"], p["front"]) < np.interp(t, q["time"], q["front"]) - 0.01, t
    time, name = read_pvd(tmp_path / "particles.pvd")[-1]
    frame = pv.read(tmp_path / name)
    fluid = frame.points[frame.point_data["kind"] == 0, :2]
    foot = 1.5 * (time - 0.025)  # (the ramp's half: the gate's rise after 0.05 s)
    assert foot > 0.4
    inside = (fluid[:, 0] > 0.2) & (fluid[:, 0] < 0.23) & (fluid[:, 1] > foot) & (fluid[:, 1] < foot + 0.5)
    assert inside.sum() == 0 and fluid[:, 1].max() < 0.3
    walls = frame.points[frame.point_data["kind"] == 1, :2]
    gate = walls[(walls[:, 0] > 0.19) & (walls[:, 0] < 0.24) & (walls[:, 1] > 0.05)]
    assert gate[:, 1].min() == pytest.approx(kinematics(scene.walls[0].motion, time).d[1], abs=1e-9)


def test_a_piston_pushes_the_water_ahead_of_it(tmp_path):
    """A piston pushed 0.08 m into a layer of water at 0.2 m/s (a velocity motion): no
    fluid particle is ever behind its face, its speed bounds the time step, and the
    model list names it with its largest speed."""
    raw = {"name": "piston", "fluid": {"density": RHO},
           "tank": {"length": 1.0, "height": 0.5},
           "walls": [{"name": "piston", "points": [[0.05, 0.0], [0.08, 0.0], [0.08, 0.4], [0.05, 0.4]], "closed": True,
                      "motion": {"type": "velocity", "velocity": [0.2, 0.0], "stop": 0.5, "ramp": 0.1}}],
           "water": [{"x": [0.08, 1.0], "y": [0.0, 0.2]}],
           "numerics": {"dx": 0.02, "end_time": 0.6}, "output": {"interval": 0.1},
           "probes": [{"type": "force", "wall": "piston"}]}
    scene = parse_scene(raw)
    assert run(scene, tmp_path, quiet=True)["status"] == "completed"
    start = None
    for time, name in read_pvd(tmp_path / "particles.pvd"):
        frame = pv.read(tmp_path / name)
        fluid = frame.points[frame.point_data["kind"] == 0, :2]
        face = 0.08 + kinematics(scene.walls[0].motion, time).d[0]
        assert fluid[:, 0].min() > face, time
        walls = frame.points[:, :2][frame.point_data["kind"] == 1]
        if start is None:  # the tank's wall particles: those outside the piston at t = 0
            start = walls
            tank = ~((walls[:, 0] >= 0.05 - 1e-9) & (walls[:, 0] <= 0.08 + 1e-9) & (walls[:, 1] <= 0.4 + 1e-9))
            assert tank.sum() > 90
        # the bed the piston slides on stays where it is, even next to the piston's face
        assert np.array_equal(walls[tank], start[tank]), time
    assert face == pytest.approx(0.08 + 0.2 * (0.5 - 0.1), abs=1e-12)
    summary = json.loads((tmp_path / "summary.json").read_text())
    body = next(u for u in summary["model"] if u["name"] == "moving body piston")
    assert "largest speed 0.2 m/s" in body["detail"]


def test_a_run_with_a_moving_gate_resumes_bit_identically(tmp_path):
    scene = parse_scene(gate_scene(end=0.1))
    assert run(scene, tmp_path / "whole", quiet=True)["status"] == "completed"
    assert run(scene, tmp_path / "split", max_steps=9, quiet=True)["status"] == "stopped"
    assert run(scene, tmp_path / "split", quiet=True, resume=True)["status"] == "completed"
    assert (tmp_path / "whole" / "probes.csv").read_text() == (tmp_path / "split" / "probes.csv").read_text()


def test_the_rolled_tank_piles_the_water_against_sensor_one_as_the_record_does(tmp_path):
    """SPHERIC benchmark 10 at a coarse dx to t = 1.0 s: the roll (left wall down for a
    positive angle) piles the water against sensor 1, which reads the record's 1-3.4 mbar
    over 0.5-1.0 s to within 0.5 mbar on average (read as a 10 ms sensor)."""
    scene = load_scene("sloshing_spheric_tc10", ["numerics.dx=0.009", "numerics.end_time=1.0", "output.interval=0.5"])
    assert scene.tank.motion.type == "table" and scene.tank.motion.pivot == (0.45, 0.0)
    assert run(scene, tmp_path, quiet=True)["status"] == "completed"
    p = read_probes(tmp_path / "probes.csv")
    t, model = V.moving_average(p["time"], p["sensor1"] / 100.0, 0.01)
    record = V.load("spheric_tc10_lateral_water/sensor1_roll_10ms.csv")
    keep = (record[0] >= 0.5) & (record[0] <= 1.0)
    assert 1.0 < record[1][keep].mean() < 3.4
    assert abs(np.interp(record[0][keep], t, model).mean() - record[1][keep].mean()) < 0.5


def test_the_gate_case_is_zhous_column_behind_a_gate_lifted_at_three_and_a_half_metres_a_second():
    gate, zhou = load_scene("dam_break_gate"), load_scene("zhou_1999")
    (body,) = gate.walls
    assert body.motion.type == "velocity" and body.motion.velocity == (0.0, 3.5)
    assert min(x for x, _ in body.points) == zhou.water[0].x[1] and gate.water == zhou.water
    assert [p.name for p in gate.probes] == [p.name for p in zhou.probes]


@pytest.mark.parametrize("motion, through", [
    ({"type": "velocity", "velocity": [4.0, 0.0], "stop": 1.0, "ramp": 0.05}, "the tank"),
    ({"type": "velocity", "velocity": [0.0, -0.5], "stop": 1.0, "ramp": 0.05}, "the tank"),
    ({"type": "harmonic", "amplitude": [0.0, 0.0], "angle_amplitude": 60.0, "period": 0.4, "pivot": [0.215, 0.25]},
     "the tank"),
])
def test_a_motion_that_moves_a_body_through_a_wall_is_refused(motion, through):
    raw = gate_scene()
    raw["walls"][0]["motion"] = motion
    with pytest.raises(SceneError, match=f"moves 'gate' through {through}") as err:
        parse_scene(raw)
    assert err.value.key == "walls[0].motion"


def test_a_motion_through_another_body_is_refused_and_touching_is_not():
    raw = gate_scene()
    raw["walls"].append({"name": "block", "points": [[0.5, 0.3], [0.6, 0.3], [0.6, 0.4], [0.5, 0.4]], "closed": True})
    raw["walls"][0]["motion"] = {"type": "velocity", "velocity": [1.0, 0.0], "stop": 0.4, "ramp": 0.05}
    with pytest.raises(SceneError, match="moves 'gate' through 'block'"):
        parse_scene(raw)
    assert parse_scene(gate_scene()).walls[0].motion is not None  # standing on the bed, lifted off it


def test_a_motion_that_starts_a_body_outside_the_tank_is_refused():
    raw = gate_scene()
    raw["walls"][0]["motion"] = {"type": "harmonic", "amplitude": [-0.5, 0.0], "period": 1.0, "phase": 90.0}
    with pytest.raises(SceneError, match="puts 'gate' outside the tank at t = 0") as err:
        parse_scene(raw)
    assert err.value.key == "walls[0].motion"


def test_a_free_slip_gate_sliding_up_its_own_face_does_not_pull_on_the_water(tmp_path):
    """While the gate slides up along the column's face (the first 50 ms), the column's
    pressure stays positive (to 5% of rho g H): a frictionless wall's motion along itself
    does not pull on the water. Read as the wall's full velocity, the same motion sucked
    the column to -4 rho g H in Zhou's case."""
    raw = gate_scene(end=0.05)
    raw["output"]["interval"] = 0.01
    assert run(parse_scene(raw), tmp_path, quiet=True)["status"] == "completed"
    scale = RHO * G * 0.3
    for time, name in read_pvd(tmp_path / "particles.pvd")[1:]:
        frame = pv.read(tmp_path / name)
        p = frame.point_data["pressure"][frame.point_data["kind"] == 0]
        assert -0.05 * scale < p.min(), time


def test_a_flap_hinged_at_the_bed_rocks_and_makes_waves(tmp_path):
    """A flap 0.03 m thick on a pointed hinge at the bed, rocked 5 degrees about it (a
    harmonic motion with a one-period ramp): it starts with the water's hydrostatic load
    on its wet face, turns without passing through the bed, and sends a wave past a
    gauge 0.5 m away; a square foot, whose corners would dip into the bed, is refused."""
    flap = {"name": "flap", "points": [[0.115, 0.0], [0.13, 0.015], [0.13, 0.45], [0.1, 0.45], [0.1, 0.015]],
            "closed": True, "motion": {"type": "harmonic", "angle_amplitude": -5.0, "period": 1.0, "ramp": 1.0,
                                       "pivot": [0.115, 0.0]}}
    raw = {"name": "flap", "fluid": {"density": RHO}, "tank": {"length": 2.0, "height": 0.6}, "walls": [flap],
           "water": [{"x": [0.13, 2.0], "y": [0.0, 0.3]}], "numerics": {"dx": 0.02, "end_time": 1.5},
           "output": {"interval": 0.5},
           "probes": [{"type": "height", "name": "eta", "x": 0.6}, {"type": "force", "wall": "flap"}]}
    assert run(parse_scene(raw), tmp_path, quiet=True)["status"] == "completed"
    p = read_probes(tmp_path / "probes.csv")
    wet = 0.3 - 0.015  # the vertical face; the foot's slope below it carries the rest
    assert -RHO * G * 0.3**2 / 2 < p["flap_fx"][0] < -RHO * G * wet**2 / 2 * 0.95
    assert p["eta"].max() - p["eta"].min() > 0.02
    square = dict(flap, points=[[0.1, 0.0], [0.13, 0.0], [0.13, 0.45], [0.1, 0.45]])
    with pytest.raises(SceneError, match="moves 'flap' through the tank"):
        parse_scene(dict(raw, walls=[square]))


def test_a_piston_standing_on_the_bed_keeps_the_water_at_its_foot_still(tmp_path):
    """The wave-maker's piston at 50 particles per depth, its motion barely begun (t <
    0.1 s of a 2-period ramp): where its face meets the bed the water stays still (below
    0.005 m/s; the paddle itself moves at under 0.001 m/s). The corner is the piston's
    own particle (its shape), and the bed's particle under it counts as dry while the
    piston lies on it."""
    raw = load_scene("wavemaker_piston").to_dict()
    flume, paddle = raw["walls"]
    flume["points"] = [flume["points"][0], [0.3, 0.0], [0.3, 0.6]]
    raw["water"] = [{"x": [0.0, 0.3], "y": [0.0, 0.3]}]
    raw["probes"] = []
    raw.pop("validation", None)
    raw["numerics"].update(dx=0.006, end_time=0.1, threads=1)
    raw["output"] = {"interval": 0.1}
    scene = parse_scene(raw)
    assert run(scene, tmp_path, quiet=True)["status"] == "completed"
    frame = pv.read(tmp_path / read_pvd(tmp_path / "particles.pvd")[-1][1])
    fluid = frame.point_data["kind"] == 0
    foot = fluid & (frame.points[:, 0] < 0.03) & (frame.points[:, 1] < 0.03)
    speed = np.hypot(*frame.point_data["velocity"][:, :2].T)
    assert foot.sum() > 10 and speed[foot].max() < 0.005, speed[foot].max()
    corner = (frame.point_data["kind"] == 1) & (np.hypot(*frame.points[:, :2].T) < 1e-3)
    assert set(frame.point_data["wall_id"][corner]) >= {FIRST_BODY + 1}  # the piston's own corner


def test_a_fixed_walls_particle_under_a_moving_body_is_dry_until_the_body_leaves_it():
    """The gate of cases/dam_break_gate.toml stands on the tank's floor: the floor keeps
    its particle under the gate's corner and the gate its own corner particle; while the
    gate lies on it the floor's is dry (not a neighbour of any particle), and once the gate
    has risen it is a wall particle like its neighbours again."""
    from sph.particles import WALL_IDS, scene_particles
    from sph.stepping import Stepper

    scene = load_scene("dam_break_gate")
    ps = scene_particles(scene)
    at_corner = np.hypot(*(ps.positions - (1.2, 0.0)).T) < 1e-9
    floor = np.flatnonzero(at_corner & (ps.wall_id == WALL_IDS["bottom"]))
    gate = np.flatnonzero(at_corner & (ps.wall_id == FIRST_BODY))
    assert floor.size == 1 and gate.size == 1
    st = Stepper(scene, ps)
    assert np.flatnonzero(st.hidden).tolist() == floor.tolist()
    geom = st.geometry(st.start_positions)
    assert geom.dry[floor[0]] and floor[0] not in geom.nb.indices
    moved = st.start_positions.copy()
    st.place_walls(0.05, moved)  # the gate 0.175 m up
    assert not st.hidden.any()
    assert not st.geometry(moved).dry[floor[0]]
