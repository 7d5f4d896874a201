"""The solver on cases whose behaviour is known (docs/method.md section 6)."""
import json
from pathlib import Path

import numpy as np
import pytest

from sph.particles import scene_particles
from sph.scene import load_scene
from sph.simulation import run
from sph.stepping import Stepper

CASES = Path(__file__).resolve().parents[1] / "cases"
A = 0.057  # square column width


def read(out, name):
    return np.genfromtxt(out / name, delimiter=",", names=True)


def test_bundled_free_surface_scenes_use_the_default_numerics():
    """The dam breaks, the wet bed and the still tank differ only in geometry,
    resolution, end time, output and probes: one set of numerics for all."""
    import tomllib

    for name in ("hydrostatic_tank", "martin_moyce_square", "martin_moyce_2to1", "zhou_1999", "janosi_wet_bed",
                 "koshizuka_oka_1996"):
        raw = tomllib.loads((CASES / f"{name}.toml").read_text())
        assert "physics" not in raw and "surface" not in raw, name
        assert set(raw["numerics"]) <= {"dx", "end_time"}, name


def test_hydrostatic_tank_stays_at_rest_for_one_second(tmp_path):
    """Still water with the default keys: at rest to 1e-3 sqrt(g H) after 1 s, the
    pressure within 0.75 dx/H (RMS) of rho g (H - y)."""
    scene = load_scene(CASES / "hydrostatic_tank.toml", overrides=["numerics.dx=0.025"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed" and result["final_time"] == pytest.approx(1.0)
    import pyvista as pv

    last = pv.read(tmp_path / f"particles_{10:05d}.vtu")
    H, g = 0.5, 9.81
    speed = np.linalg.norm(last.point_data["velocity"], axis=1)
    assert speed.max() < 1e-3 * np.sqrt(g * H)
    fluid = last.point_data["kind"] == 0
    exact = 1000 * g * (H - last.points[:, 1])
    err = np.sqrt(np.mean((last.point_data["pressure"] - exact)[fluid] ** 2)) / (1000 * g * H)
    assert err <= 0.75 * scene.numerics.dx / H


@pytest.fixture(scope="module")
def square_dam_break(tmp_path_factory):
    """Both schemes on the square dam break at dx = a/20 to t sqrt(g/a) = 3."""
    out = {}
    for scheme in ("implicit", "explicit"):
        folder = tmp_path_factory.mktemp(scheme)
        scene = load_scene(CASES / "martin_moyce_square.toml",
                           overrides=[f"numerics.dx={A / 20}", f"numerics.scheme={scheme}"])
        out[scheme] = (run(scene, folder, quiet=True), folder)
    return out


def test_both_schemes_reach_t3_with_a_monotone_front(square_dam_break):
    for scheme, (result, folder) in square_dam_break.items():
        assert result["status"] == "completed", (scheme, result["message"])
        assert result["final_time"] * np.sqrt(9.81 / A) >= 3.0 - 1e-9
        probes = read(folder, "probes.csv")
        front = probes["front"]
        assert np.all(np.diff(front) >= -0.05 * A / 20), scheme  # advancing (to a tenth of a particle)
        assert front[-1] > 2.5 * A  # the surge has run out
        assert probes["residual_height"][-1] < 0.6 * A
        import pyvista as pv

        last = pv.read(folder / "particles_{:05d}.vtu".format(len(list(folder.glob("particles_*.vtu"))) - 1))
        x, y = last.points[:, 0], last.points[:, 1]
        assert x.min() >= 0 and x.max() <= 0.306 and y.min() >= 0  # nobody left the tank


def test_implicit_loop_reduces_the_divergence_at_the_new_positions(square_dam_break, tmp_path):
    """The paper's claim: at the same Courant number, the mean |div u| at the new
    positions over the first 0.1 s is lower with the implicit loop than with the
    explicit projection."""
    implicit = read(square_dam_break["implicit"][1], "diagnostics.csv")
    courant = load_scene(CASES / "martin_moyce_square.toml").numerics.courant
    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[
        f"numerics.dx={A / 20}", "numerics.scheme=explicit", f"numerics.courant={courant}", "numerics.end_time=0.1"])
    assert run(scene, tmp_path, quiet=True)["status"] == "completed"
    explicit = read(tmp_path, "diagnostics.csv")
    early = implicit["time"] <= 0.1 + 1e-12
    assert np.nanmean(explicit["div_all"]) > np.nanmean(implicit["div_all"][early])
    assert implicit["iterations"].mean() > 2  # it did iterate


def test_terms_a_scene_turns_off_are_not_computed(monkeypatch, tmp_path):
    import sph.model as model
    import sph.stepping as stepping

    def forbidden(*args, **kwargs):
        raise AssertionError("computed a term the scene turned off")

    for name in ("viscous_acceleration", "viscous_laplacian_coefficients", "sps_acceleration"):
        monkeypatch.setattr(model, name, forbidden)
    monkeypatch.setattr(stepping, "viscous_acceleration", forbidden)
    monkeypatch.setattr(stepping, "shift_vectors", forbidden)
    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[
        f"numerics.dx={A / 10}", "fluid.viscosity=0", "physics.artificial_viscosity=0",
        "physics.turbulence=none", "physics.shifting=0"])
    result = run(scene, tmp_path, max_steps=3, quiet=True)
    assert result["steps"] == 3
    st = Stepper(scene, scene_particles(scene))
    assert [t.unit.name for t in st.terms] == ["gravity"] and st.viscosity is None
    assert [u["name"] for u in result["model"]] == [u.name for u in st.units]
    assert not any(u.role == "stabiliser" for u in st.units)


def test_the_model_lists_the_units_a_scene_runs():
    """Each unit names the kinds it couples: a free-surface scene's viscous term
    sees the fluid only (no bed friction), the cavity's the walls too."""
    zhou = Stepper(*(lambda s: (s, scene_particles(s)))(load_scene(CASES / "zhou_1999.toml",
                                                                    overrides=["numerics.dx=0.05"])))
    viscous = [u for u in zhou.units if u.name.startswith("viscosity")]
    assert len(viscous) == 1 and viscous[0].couples == "fluid, wall <- fluid"
    assert "turbulence" not in " ".join(u.name for u in zhou.units)
    cavity = load_scene(CASES / "lid_driven_cavity.toml", overrides=["numerics.dx=0.1"])
    st = Stepper(cavity, scene_particles(cavity))
    assert [u.couples for u in st.units if u.name.startswith("viscosity")] == ["fluid, wall <- fluid, wall"]
    assert not any(u.name == "gravity" for u in st.units)  # the cavity has no gravity


def test_sps_and_viscosity_run_when_asked(tmp_path):
    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[
        f"numerics.dx={A / 10}", "physics.turbulence=sps", "numerics.end_time=0.02"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["scene"]["physics"]["turbulence"] == "sps"


def test_free_slip_walls_are_no_bed_friction():
    """With physics.walls = "free-slip" (the default of a free-surface scene) the
    viscous terms see the fluid only: a uniform flow along the bed or into it feels
    no viscous force next to the bed, where the no-slip coefficients brake it. Inside
    the fluid the two are the same."""
    from sph.physics import effective_viscosity, viscous_acceleration, viscous_laplacian_coefficients

    scene = load_scene(CASES / "hydrostatic_tank.toml", overrides=["numerics.dx=0.05"])
    assert scene.physics.walls == "free-slip"
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    geom = st.geometry(ps.positions)
    fluid = ps.kind == 0
    free_slip = viscous_laplacian_coefficients(geom, ps.volumes, fluid)
    no_slip = viscous_laplacian_coefficients(geom, ps.volumes)
    bed = fluid & (ps.positions[:, 1] < 0.06) & (ps.positions[:, 0] > 0.2) & (ps.positions[:, 0] < 0.8)
    interior = fluid & (abs(ps.positions[:, 1] - 0.25) < 0.05) & (abs(ps.positions[:, 0] - 0.5) < 0.3)
    for direction in ((1.0, 0.0), (0.0, -1.0)):
        u = np.zeros((ps.n, 2))
        u[fluid] = direction
        nu = effective_viscosity(u, 0.0, 0.2, scene.numerics.dx)
        braked = viscous_acceleration(geom, no_slip, u, nu)
        slid = viscous_acceleration(geom, free_slip, u, nu)
        assert np.abs(braked[interior]).max() < 1e-9 and np.abs(slid[interior]).max() < 1e-9
        assert np.linalg.norm(braked[bed], axis=1).min() > 1e-2  # the no-slip bed rows brake the flow
        assert np.abs(slid[bed]).max() < 1e-12
    # a closed tank keeps no-slip walls (the lid-driven cavity)
    cavity = load_scene(CASES / "lid_driven_cavity.toml")
    assert cavity.physics.walls == "no-slip"
    assert Stepper(cavity, scene_particles(cavity)).viscosity.sources is None


def uniform_flow_along_the_bed(overrides):
    """The still tank at dx = 0.05 m with its fluid moving at 1 m/s along the bed:
    (scene, particles, stepper, geometry, fluid mask, velocity)."""
    scene = load_scene(CASES / "hydrostatic_tank.toml", overrides=["numerics.dx=0.05"] + overrides)
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    geom = st.geometry(ps.positions)
    fluid = ps.kind == 0
    u = np.zeros((ps.n, 2))
    u[fluid] = (1.0, 0.0)
    return scene, ps, st, geom, fluid, u


def test_sps_sees_no_shear_at_a_free_slip_wall():
    """A uniform flow along the bed has no velocity gradient in a free-slip scene, so
    the SPS stress and its divergence vanish next to the bed too; with no-slip walls
    the bed's zero velocity shears it there."""
    out = {}
    for walls in ("free-slip", "no-slip"):
        scene, ps, st, geom, fluid, u = uniform_flow_along_the_bed(
            [f"physics.walls=\"{walls}\"", "physics.turbulence=\"sps\""])
        sps = [t for t in st.terms if t.unit.name == "sps turbulence"][0]
        from sph.model import Pass
        a = sps.acceleration(Pass(geom, u, None, 1e-3))
        bed = fluid & (ps.positions[:, 1] < 0.15) & (ps.positions[:, 0] > 0.2) & (ps.positions[:, 0] < 0.8)
        out[walls] = np.abs(a[bed]).max()
    assert out["free-slip"] < 1e-9 and out["no-slip"] > 1e-3, out


def test_artificial_viscosity_acts_between_fluid_particles_only():
    """In a no-slip scene the walls drag with the physical viscosity alone: a uniform
    flow along the bed feels nu0 L(u) next to the bed however large c_a is, and a
    wall particle's own row takes nu0. Between fluid particles nu_eff = nu0 + c_a dx |u|."""
    from sph.physics import viscous_acceleration, viscous_laplacian_coefficients

    base = ["physics.walls=\"no-slip\"", "fluid.viscosity=1e-3"]
    accelerations = {}
    for c_a in (0.0, 0.5):
        scene, ps, st, geom, fluid, u = uniform_flow_along_the_bed(base + [f"physics.artificial_viscosity={c_a}"])
        coefficients, nu = st.viscosity.terms(geom, u)
        accelerations[c_a] = viscous_acceleration(geom, coefficients, u, nu)
        psi = viscous_laplacian_coefficients(geom, ps.volumes, None, ~fluid)
        rows = np.repeat(np.arange(ps.n), geom.nb.counts())
        product = coefficients * nu[rows]
        both = fluid[rows] & fluid[geom.nb.indices]
        expected = np.where(both, (1e-3 + c_a * scene.numerics.dx * 1.0) * psi, 1e-3 * psi)
        np.testing.assert_allclose(product, expected, rtol=1e-12, atol=1e-300)
    # a uniform flow: no fluid-fluid differences, so only the wall pairs act, with nu0 both times
    np.testing.assert_allclose(accelerations[0.5], accelerations[0.0], rtol=1e-12, atol=1e-12)
    assert np.abs(accelerations[0.0]).max() > 1e-3


def test_the_neighbour_skin_changes_nothing_but_the_searches():
    """numerics.neighbour_skin only decides how often the candidates are searched:
    the states of the implicit loop, pass for pass, are bit for bit those of a search
    every time (skin 0)."""
    from sph.stepping import State

    states, searches = [], []
    for skin in (0.0, 1.0):
        scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[
            f"numerics.dx={A / 10}", f"numerics.neighbour_skin={skin}"])
        ps = scene_particles(scene)
        st = Stepper(scene, ps)
        s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
        passes = 0
        for _ in range(25):
            dt = st.time_step(s)
            s, rep = st.step(s, dt)
            s, _ = st.after_step(s, rep, dt)
            passes += rep.iterations
        states.append(s)
        searches.append(st.neighbours.searches)
    for name in ("positions", "velocity", "pressure"):
        assert np.array_equal(getattr(states[0], name), getattr(states[1], name)), name
    assert searches[0] == 0 and 0 < searches[1] < 25 < passes  # fewer searches than steps, let alone passes


def test_divergence_breakdown_classes_each_fluid_particle_by_its_neighbours():
    """The run's divergence diagnostics: interior fluid (no wall and no free-surface
    neighbour), near a wall, near the free surface only, and all; checked against a
    particle-by-particle loop over the neighbour lists of a dam break's first step."""
    from sph.simulation import divergence_breakdown

    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[f"numerics.dx={A / 10}"])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    geom = st.geometry(ps.positions)
    div = np.random.default_rng(1).normal(size=ps.n)
    nb, free = geom.nb, geom.free_surface
    classes = {"interior": [], "wall": [], "surface": [], "all": []}
    for i in np.nonzero((ps.kind == 0) & ~free)[0]:
        js = nb.indices[nb.offsets[i]:nb.offsets[i + 1]]
        wall = np.any((ps.kind[js] == 1) & ~free[js])
        surface = np.any((ps.kind[js] == 0) & free[js])
        key = "wall" if wall else "surface" if surface else "interior"
        classes[key].append(abs(div[i]))
        classes["all"].append(abs(div[i]))
    assert all(len(v) > 10 for v in classes.values())  # the case has every class
    _, got = divergence_breakdown(geom, ps.kind, div)
    np.testing.assert_allclose(got, [np.mean(classes[k]) for k in ("interior", "wall", "surface", "all")], rtol=1e-12)


def test_every_stepper_keeps_freed_memory_and_a_freed_large_array_comes_from_the_heap(monkeypatch):
    """sph.memory.keep_freed_memory: every Stepper calls it; where glibc takes the
    settings, a 128 MB array (above glibc's largest own mmap threshold, 32 MB) is
    served from the heap, not by a fresh mapping (mallinfo's hblkhd: bytes mapped);
    where the environment sets glibc's malloc itself, nothing is changed."""
    import ctypes
    import platform

    import sph.stepping
    from sph.memory import keep_freed_memory

    calls = []
    monkeypatch.setattr(sph.stepping, "keep_freed_memory", lambda: calls.append(1) or {})
    scene = load_scene(CASES / "hydrostatic_tank.toml", overrides=["numerics.dx=0.05"])
    Stepper(scene, scene_particles(scene))
    assert calls == [1]

    done = keep_freed_memory()
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        assert done == {}
        return
    assert done["trim_threshold"] > 0 and done["top_pad"] > 0
    assert done["mmap_threshold"] >= 2**30  # this machine's glibc takes it (older ones stop at 32 MB)

    libc = ctypes.CDLL(None)
    kind = ctypes.c_size_t if hasattr(libc, "mallinfo2") else ctypes.c_int
    fields = ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks",
              "keepcost")
    info = getattr(libc, "mallinfo2", None) or libc.mallinfo
    info.restype = type("MallInfo", (ctypes.Structure,), {"_fields_": [(f, kind) for f in fields]})
    before = info().hblkhd
    big = np.ones(2**24)  # 128 MB
    mapped = info().hblkhd - before
    del big
    assert mapped < 2**26, f"a 128 MB array was mapped ({mapped} bytes): freed memory is not kept"

    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "131072")  # the user's own glibc setting wins
    assert keep_freed_memory() == {}


@pytest.mark.parametrize("settings", [["numerics.preconditioner=ilu"], ["numerics.scheme=explicit"]])
def test_the_changed_row_correction_is_wired_and_stays_within_the_solver_tolerance(settings, monkeypatch):
    """The kept factor corrected on the rows that changed (the solver's) gives another
    run than the plain one (so the correction reaches the solve), within ten times the
    solver tolerance of it over 50 steps of the square dam break (a step of four passes
    ends on Anderson's extrapolation, which amplifies a solve's residual up to tenfold):
    implicit with the ILU, and explicit with the default complete factor."""
    import functools

    from sph import stepping
    from sph.stepping import State

    solve = stepping.solve_pressure
    states = []
    for on in (False, True):
        monkeypatch.setattr(stepping, "solve_pressure", functools.partial(solve, correct_changed_rows=on))
        scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[f"numerics.dx={A / 10}", *settings])
        ps = scene_particles(scene)
        st = Stepper(scene, ps)
        s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
        for _ in range(50):
            dt = st.time_step(s)
            s, rep = st.step(s, dt)
            s, _ = st.after_step(s, rep, dt)
        states.append(s)
    dp = np.max(np.abs(states[1].pressure - states[0].pressure)) / scene.pressure_scale
    dr = np.max(np.abs(states[1].positions - states[0].positions)) / scene.numerics.dx
    assert 0.0 < dp < 1e-5 and dr < 1e-6, (dp, dr)


def test_the_start_up_speed_bounds_the_time_step():
    """dt = C dx / max(U_max, sqrt(2 g L)) at every step (the paper's eqs. 40-41)."""
    from sph.stepping import State

    def dt_at(time, extra=()):
        scene = load_scene(CASES / "zhou_1999.toml", overrides=["numerics.dx=0.05", "numerics.courant=0.2", *extra])
        ps = scene_particles(scene)
        st = Stepper(scene, ps)
        u = np.where(st.fluid[:, None], [1.0, 0.0], 0.0)  # 1 m/s, below sqrt(2 g 0.6) = 3.43 m/s
        return st.time_step(State(ps.positions, u, np.zeros(ps.n), time=time)), st.startup_speed

    startup = dt_at(0.0)[1]
    assert startup == pytest.approx(np.sqrt(2 * 9.81 * 0.6))
    for time in (0.0, 5.0):
        assert dt_at(time)[0] == pytest.approx(0.2 * 0.05 / startup)
