"""The wave-maker and solitary-wave studies (docs/validation/wavemaker.py, solitary.py):
their theory and their measures on series whose answers are known, and their cases."""
import numpy as np
import pytest

from benchmark_modules import load
from sph.scene import load_scene
from sph.validation import as_probes

G = 9.81


def test_biesels_transfer_functions_have_their_shallow_and_deep_water_limits():
    """Piston H/S -> kh (shallow) and 2 (deep); flap -> kh / 2 and 2 (1 - 1/kh); the
    wavenumber solves the dispersion relation."""
    wm = load("wavemaker.py", folder="docs/validation")
    assert wm.biesel(1e-3, "piston") == pytest.approx(1e-3, rel=1e-3)
    assert wm.biesel(1e-3, "flap") == pytest.approx(0.5e-3, rel=1e-3)
    assert wm.biesel(12.0, "piston") == pytest.approx(2.0, rel=1e-6)
    assert wm.biesel(12.0, "flap") == pytest.approx(2.0 * (1.0 - 1.0 / 12.0), rel=1e-5)
    for omega in (2.0, 5.0, 12.0):
        k = wm.wavenumber(omega, 0.3)
        assert G * k * np.tanh(0.3 * k) == pytest.approx(omega**2, rel=1e-12)


def test_the_wave_measure_reads_a_sine_exactly_and_the_window_misses_the_reflection():
    """Heights and periods of a sampled 0.06 sin(2 pi t / 1.3) between up-crossings; the
    flume is long enough that a disturbance leaving the paddle at t = 0 at the group
    velocity returns to the last gauge after its window."""
    wm = load("wavemaker.py", folder="docs/validation")
    t = np.arange(0.0, 20.0, 1e-3)
    heights, periods = wm.waves(t, 0.03 * np.sin(2 * np.pi * t / 1.3 + 0.4), 2.0, 15.0)
    assert len(heights) >= 8
    assert heights == pytest.approx(0.06, rel=1e-4) and periods == pytest.approx(1.3, rel=1e-6)
    # a gauge that dips by one particle spacing (0.015 m) just after each up-crossing:
    # with a hysteresis of half the amplitude the dips are not waves
    eta = 0.03 * np.sin(2 * np.pi * t / 1.3 + 0.4)
    phase = (t / 1.3 + 0.4 / (2 * np.pi)) % 1.0
    eta = np.where((phase > 0.01) & (phase < 0.02), eta - 0.015, eta)
    assert len(wm.waves(t, eta, 2.0, 15.0)[1]) > len(periods)
    heights, dipped = wm.waves(t, eta, 2.0, 15.0, hysteresis=0.015)
    assert dipped == pytest.approx(1.3, rel=1e-3) and len(dipped) == len(periods)
    for kh in (0.7, 1.0, 2.0):
        T, cg = wm.wave(kh)
        x = wm.GAUGES[-1] * wm.DEPTH
        back = (2.0 * wm.flume_length(kh) - x) / cg
        assert back == pytest.approx(wm.window(kh, x)[1] + T)
        assert wm.window(kh, wm.GAUGES[0] * wm.DEPTH)[0] > wm.RAMP * T


@pytest.mark.parametrize("paddle", ["piston", "flap"])
def test_the_wavemaker_scenes_move_their_paddle_for_biesels_height(paddle):
    """The study's scene at kh = 1.5: the paddle's period solves the dispersion relation,
    its stroke at the still level times Biesel's ratio is the asked height, and the flume
    and water reach the computed length."""
    wm = load("wavemaker.py", folder="docs/validation")
    scene, stroke = wm.scene(paddle, 1.5, 0.2, 0.02)
    motion = scene.walls[1].motion
    k = 1.5 / wm.DEPTH
    assert (2 * np.pi / motion.period) ** 2 == pytest.approx(G * k * np.tanh(1.5))
    if paddle == "piston":
        half = motion.amplitude[0]
    else:
        half = wm.DEPTH * np.tan(np.radians(motion.angle_amplitude))
    assert 2 * half * wm.biesel(1.5, paddle) == pytest.approx(0.2 * wm.DEPTH)
    assert scene.walls[0].points[-1][0] == pytest.approx(wm.flume_length(1.5))
    assert [p.name for p in scene.probes] == ["eta_2h", "eta_3h", "eta_4h"]


def test_gorings_paddle_makes_the_solitary_waves_stroke_and_speed():
    """X(t) = (H/(k d)) tanh(k (c t - X)): the full stroke is sqrt(16 H d / 3) and the
    paddle moves at c eta / (d + eta), eta = H sech^2(k (c t - X)) the wave at it."""
    sw = load("solitary.py", folder="docs/validation")
    H, d = 0.3, 1.0
    t = np.linspace(0.0, 2 * sw.TAU, 20001)
    X = sw.paddle_stroke(t, H, d)
    assert X[-1] - X[0] == pytest.approx(np.sqrt(16 * H * d / 3), rel=1e-3)
    k, c = np.sqrt(3 * H / (4 * d**3)), sw.celerity(H, d)
    eta = H / np.cosh(k * (c * (t - sw.TAU) - X)) ** 2
    assert np.gradient(X, t)[1:-1] == pytest.approx((c * eta / (d + eta))[1:-1], abs=2e-6)


def test_the_solitary_case_carries_the_paddle_table_and_the_profile_frames():
    """The bundled table is Goring's law from rest; the case's extra frames are the
    profiles' times T = 15, 20, 25, 30 from the benchmark's origin."""
    sw = load("solitary.py", folder="docs/validation")
    table = np.loadtxt(sw.TABLE, delimiter=",", skiprows=2)
    assert table[0, 1] == 0.0
    assert table[:, 1] == pytest.approx(sw.paddle_stroke(table[:, 0]) - sw.paddle_stroke(0.0), abs=1e-6)
    scene = load_scene(sw.CASE)
    assert scene.output.frames == pytest.approx([sw.scene_time(T) for T in sw.PROFILE_TIMES], abs=1e-6)
    assert scene.numerics.end_time >= sw.scene_time(44.9)


def test_the_solitary_profile_reads_a_flat_surface_and_the_run_up_the_tip():
    """A lattice of water 0.1 d above the still level over the flume reads eta = 0.1 d to
    dx/2; a tip 2 m past the shoreline is a run-up of 2 / 19.85 d."""
    sw = load("solitary.py", folder="docs/validation")
    dx = 0.05
    x, y = np.meshgrid(np.arange(0.0, 29.0, dx) + dx / 2, np.arange(0.0, 1.1, dx) + dx / 2)
    points = np.column_stack([x.ravel(), y.ravel()])
    eta = sw.profile(points, dx, np.array([2.0, 10.0, 20.0]))
    assert eta == pytest.approx(0.1, abs=dx / 2)
    probes = as_probes({"time": np.array([0.0, 1.0]), "front": np.array([sw.SHORE, sw.SHORE + 2.0])})
    assert sw.runup(probes) == pytest.approx(2.0 / 19.85)
    mean, low, high = sw.lab_runup()
    assert low <= mean <= high and 0.4 < mean < 0.7


def test_the_breaking_measure_finds_a_vertical_front_and_not_a_smooth_wave():
    """Frames of water filled up to a surface: a solitary wave's sech^2 never counts as
    breaking; a bore with a vertical face at x/d = 4 does, there, to a spacing."""
    sw = load("solitary.py", folder="docs/validation")
    dx = 0.05

    def frame(surface):
        x, y = np.meshgrid(np.arange(0.0, 44.0, dx) + dx / 2, np.arange(0.0, 1.6, dx) + dx / 2)
        xd = (sw.SHORE - x) / sw.D
        return np.column_stack([x[y < surface(xd)], y[y < surface(xd)]])

    smooth = frame(lambda xd: sw.D * (1.0 + 0.3 / np.cosh(0.47 * (xd - 8.0)) ** 2))
    bore = frame(lambda xd: sw.D * (1.0 + np.where((xd > 4.0) & (xd < 9.0), 0.3, 0.0)))
    assert np.isnan(sw.breaking([(15.0, smooth)], dx)[0])
    T, x = sw.breaking([(15.0, smooth), (16.0, bore)], dx)
    assert T == 16.0 and x == pytest.approx(4.0, abs=dx / sw.D)


def test_the_figure_finds_the_completed_runs_of_its_height_and_dx(tmp_path):
    wm = load("wavemaker.py", folder="docs/validation")
    for name, status in (("piston_kh0.5_H0.2_dx0.015", "completed"), ("flap_kh2_H0.2_dx0.015", "completed"),
                         ("flap_kh0.5_H0.2_dx0.015", "diverged: speed above the limit"),
                         ("piston_kh1_H0.1_dx0.015", "completed"), ("piston_kh1_H0.2_dx0.01", "completed")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(f'{{"status": "{status}"}}')
    (tmp_path / "flap_kh1_H0.2_dx0.015").mkdir()  # interrupted: no summary
    assert wm.finished(tmp_path, 0.2, 0.015) == [("flap", 2.0), ("piston", 0.5)]


def test_a_void_is_told_from_the_top_surface():
    """enclosed_surface marks the free-surface particles of a hole inside the water, not
    those of its top or of its side faces."""
    sw = load("solitary.py", folder="docs/validation")
    dx = 0.1
    x, y = np.meshgrid((np.arange(30) + 0.5) * dx, (np.arange(12) + 0.5) * dx)
    pts = np.c_[x.ravel(), y.ravel()]
    hole = (np.abs(pts[:, 0] - 1.5) < 0.25) & (np.abs(pts[:, 1] - 0.45) < 0.15)  # a 5 x 3 void
    pts = pts[~hole]
    free = (pts[:, 1] > 1.1) | (pts[:, 0] < 0.1) | (pts[:, 0] > 2.9)  # the top and the ends
    rim = (np.abs(pts[:, 0] - 1.5) < 0.35) & (np.abs(pts[:, 1] - 0.45) < 0.25)  # the void's edge
    edge = sw.enclosed_surface(pts, np.ones(len(pts), dtype=bool), free | rim, dx)
    assert np.array_equal(edge, rim)


def test_the_first_harmonic_is_read_apart_from_the_second():
    """A surface a1 cos(wt) + a2 cos(2wt + pi/2) + 0.01 over whole periods (a second
    harmonic out of a Stokes wave's phase, as a paddle's free one is): the fit returns
    the mean and each amplitude; the crest-to-trough height the wave measure reads is
    larger than 2 a1."""
    wm = load("wavemaker.py", folder="docs/validation")
    T = 1.26
    t = np.arange(0.0, 3 * T, 1e-3)
    eta = 0.03 * np.cos(2 * np.pi * t / T) + 0.005 * np.cos(4 * np.pi * t / T + np.pi / 2) + 0.01
    mean, amp = wm.harmonics(t, eta, T)
    assert mean == pytest.approx(0.01, abs=1e-9) and amp[:2] == pytest.approx([0.03, 0.005], abs=1e-9)
    heights, _ = wm.waves(np.r_[t, t + 3 * T], np.r_[eta, eta] - 0.01, 0.1, 6 * T)
    assert heights.mean() > 2 * 0.03 * 1.04
