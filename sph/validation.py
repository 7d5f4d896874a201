"""Experimental data (the repository's data/ folder) and the error of a run's probes against it.

Scalings (data/README.md):
- Martin & Moyce: column width a, height n^2 a. Front: T = n t sqrt(g/a), Z = x/a;
  residual height at the back wall: tau = t sqrt(g/a), h / (n^2 a).
  The model's front is the leading edge of its farthest particle's cell
  (probe x + dx/2), so that Z = 1 at t = 0 as in the experiment.
- Zhou et al.: the gate opens at t0 = 3.42 s on the experiment's clock, one offset
  for all three files (data/README.md gives the reason); T = t sqrt(g/H), h/H,
  p/(rho g H).
"""

import numpy as np

from .scene import data_folder

ZHOU_T0 = 3.42  # s, opening of the gate on the experiment's clock
ZHOU_H = 0.6  # m
ZHOU_FILES = {"H1": "zhou_1999/depth_H1_x2.725m.csv", "H2": "zhou_1999/depth_H2_x2.228m.csv",
              "P": "zhou_1999/wall_pressure_z0.16m.csv"}
MARTIN_MOYCE_UPTO = 3.0  # errors over the experimental points up to T = 3 and tau = 3
MARTIN_MOYCE_DELAYS = np.round(np.arange(0.0, 0.3501, 0.01), 2)  # start delays tried, in T
ZHOU_UPTO = 6.0  # depth errors over the points up to t sqrt(g/H) = 6
ZHOU_PLATEAU = (3.5, 5.0)  # the wall pressure's plateau after the first peak, in t sqrt(g/H)
ZHOU_SECOND_PEAK = (5.0, 7.0)  # where the reflected jet's plunge gives the second peak
ZHOU_TIP = (2.2, 2.7)  # H1 just behind the surge tip, before the tongue reaches the wall
ZHOU_IMPACT = (2.9, 3.4)  # the impact's first half unit after a frictionless tip reaches the wall
#: Frictionless SPH solutions of Zhou's dam break at H/dx = 400 (simulations, not
#: measurements; data/README.md), times from the release. Label: {"P": (the wall
#: pressure at the sensor's height z = 0.16 m, its units: "SI" for t [s] and p [Pa],
#: "scaled" for t sqrt(g/H) and p/(rho g H)), "front": the surge tip, t [s] and x [m],
#: and "tank": the tank's length [m] (where published), "dx": the particle spacing [m]}.
ZHOU_REFERENCES = {
    "WCSPH, H/dx = 400 (TrixiParticles.jl)": {
        "P": ("zhou_1999/sph_wcsph_H400_wall_pressure_z0.16m.csv", "SI"),
        "front": "zhou_1999/sph_wcsph_H400_front.csv", "dx": 0.0015, "tank": 3.2196},
    "EDAC, H/dx = 400 (TrixiParticles.jl)": {
        "P": ("zhou_1999/sph_edac_H400_wall_pressure_z0.16m.csv", "SI"),
        "front": "zhou_1999/sph_edac_H400_front.csv", "dx": 0.0015, "tank": 3.2196},
    "incompressible delta-SPH, H/dx = 400 (De Courcy et al. 2024)": {
        "P": ("zhou_1999/decourcy_2024_wall_pressure_z0.16m.csv", "scaled"), "dx": 0.0015},
}
#: Marrone et al. (2011)'s delta-SPH at H/dx = 320 and their probe P1, which simulations
#: place at or off z = 0.16 m (data/README.md): t sqrt(g/H), p/(rho g H)
ZHOU_MARRONE_2011 = "zhou_1999/marrone_2011_wall_pressure_P1.csv"
ZHOU_H2_X = 2.228  # m, gauge H2 from the left wall
# the model's wall pressure is read as a sensor of this time resolution (t sqrt(g/H); 25 ms):
# the digitised record has a sample every 0.044, so it holds nothing shorter than about 0.1
ZHOU_SENSOR_WINDOW = 0.1


def data_dir():
    """``$SPH_DATA`` or the repository's ``data/`` folder (sph.scene.data_folder)."""
    path = data_folder()
    if not path.is_dir():
        raise FileNotFoundError(f"experimental data not found at {path} (set SPH_DATA)")
    return path


def load(relative):
    """(x, y) columns of a data file (two header lines)."""
    a = np.loadtxt(data_dir() / relative, delimiter=",", skiprows=2)
    return a[:, 0], a[:, 1]


def martin_moyce(column):
    """Experimental front (T, Z) and residual height (tau, h/h0); column "square" or "2to1"."""
    if column == "square":
        return {"front": load("martin_moyce_1952/front_square_column.csv"),
                "height": load("martin_moyce_1952/height_square_column.csv")}
    if column == "2to1":
        return {"front": load("martin_moyce_1952/front_n2_column_a2.25in.csv"),
                "height": load("martin_moyce_1952/height_n2_column_a2.25in.csv")}
    raise ValueError(f"column: {column!r} is not one of 'square', '2to1'")


def martin_moyce_model(time, front, height, a, n2, dx, g=9.81):
    """The model's (T, Z) and (tau, h/h0) in Martin & Moyce's variables."""
    tau = time * np.sqrt(g / a)
    return {"front": (np.sqrt(n2) * tau, (front + 0.5 * dx) / a), "height": (tau, height / (n2 * a))}


def koshizuka_oka():
    """Koshizuka & Oka's measured front (T, Z) of the column L wide, 2L high: T = t sqrt(2g/L)."""
    return {"front": load("koshizuka_oka_1996/front.csv")}


def koshizuka_oka_model(time, front, front0, L, g=9.81):
    """A model's front in Koshizuka & Oka's variables, (T, Z) with Z = 1 + (x - x0)/L:
    the front's advance from its start x0 (for this solver's lattice, x0 = L - dx/2,
    which makes Z the Martin & Moyce scaling (x + dx/2)/L)."""
    return np.asarray(time) * np.sqrt(2.0 * g / L), 1.0 + (np.asarray(front) - front0) / L


def zhou(files=ZHOU_FILES, t0=ZHOU_T0, H=ZHOU_H, rho=1000.0, g=9.81):
    """Experimental H1, H2 (T, h/H) and wall pressure (T, p/(rho g H)); ``files``
    maps H1, H2, P to data files, ``t0`` is the gate opening on their clock."""
    out = {}
    for name, scale in (("H1", H), ("H2", H), ("P", rho * g * H)):
        t, v = load(files[name])
        out[name] = ((t - t0) * np.sqrt(g / H), v / scale)
    return out


def zhou_references(H=ZHOU_H, rho=1000.0, g=9.81):
    """The frictionless references (ZHOU_REFERENCES), keyed by label: "P", their wall
    pressure at z = 0.16 m as (T, p/(rho g H)) in time order, "front" (where published)
    as (T, x [m]) with "tank", and "dx". A digitised curve that repeats a time (both edges of a
    plotted line) keeps the order of its file among those samples."""
    out = {}
    for label, ref in ZHOU_REFERENCES.items():
        relative, units = ref["P"]
        t, p = load(relative)
        if units == "SI":
            t, p = t * np.sqrt(g / H), p / (rho * g * H)
        out[label] = {"P": _time_ordered(t, p), "dx": ref["dx"]}
        if "front" in ref:
            t, x = load(ref["front"])
            out[label].update(front=(t * np.sqrt(g / H), x), tank=ref["tank"])
    return out


def zhou_marrone_2011():
    """(T, p/(rho g H)) of ZHOU_MARRONE_2011, in time order."""
    return _time_ordered(*load(ZHOU_MARRONE_2011))


def _time_ordered(t, p):
    """(t, p) sorted by t; samples at one time (a digitised line's two edges) keep
    their order in the file."""
    order = np.argsort(t, kind="stable")
    return t[order], p[order]


def front_arrivals(T, x, tank_length, dx):
    """When the surge tip x(T) passes gauge H2 and when it comes within dx of the far
    wall (:func:`first_rise`; NaN where it does not)."""
    return first_rise(T, x, ZHOU_H2_X), first_rise(T, x, tank_length - dx)


def zhou_model(time, H1, H2, P, H=ZHOU_H, rho=1000.0, g=9.81):
    """The model's H1, H2 (T, h/H) and P (T, p/(rho g H)) in the experiment's variables."""
    T = time * np.sqrt(g / H)
    return {"H1": (T, H1 / H), "H2": (T, H2 / H), "P": (T, P / (rho * g * H))}


def compare(model, experiment, upto=None):
    """Model series interpolated at the experimental points (within the model's
    time range and up to ``upto``): RMS and max of the differences, the largest
    relative difference, and the number of points."""
    tm, ym = model
    te, ye = experiment
    keep = (te >= tm[0]) & (te <= tm[-1])
    if upto is not None:
        keep &= te <= upto + 1e-12
    if not keep.any():
        return {"rms": float("nan"), "max": float("nan"), "max_relative": float("nan"), "n": 0}
    d = np.interp(te[keep], tm, ym) - ye[keep]
    rel = np.abs(d) / np.maximum(np.abs(ye[keep]), 1e-12)
    return {"rms": float(np.sqrt(np.mean(d**2))), "max": float(np.max(np.abs(d))),
            "max_relative": float(np.max(rel)), "n": int(keep.sum())}


def first_rise(t, p, threshold=0.25):
    """Time at which p first exceeds ``threshold`` (NaN if never). The default, 0.25
    rho g H, lies above the blips of up to 0.16 before t sqrt(g/H) = 2.8 in Zhou's record,
    long before the surge arrives."""
    above = np.nonzero(p > threshold)[0]
    return float(t[above[0]]) if above.size else float("nan")


def first_peak(t, p, threshold=0.25, window=1.0):
    """(time, value) of the largest p within ``window`` after the first rise."""
    t0 = first_rise(t, p, threshold)
    if not np.isfinite(t0):
        return float("nan"), float("nan")
    sel = (t >= t0) & (t <= t0 + window)
    i = np.argmax(p[sel])
    return float(t[sel][i]), float(p[sel][i])


def window_mean(t, p, window):
    """Mean of p over t in [window[0], window[1]] (NaN where no sample lies there)."""
    sel = (t >= window[0]) & (t <= window[1])
    return float(np.mean(p[sel])) if sel.any() else float("nan")


def window_peak(t, p, window):
    """(time, value) of the largest p over t in [window[0], window[1]] (NaNs where empty)."""
    sel = (t >= window[0]) & (t <= window[1])
    if not sel.any():
        return float("nan"), float("nan")
    i = np.argmax(p[sel])
    return float(t[sel][i]), float(p[sel][i])


def box_mean(t, p, at, width):
    """Mean of the sampled series p(t) over windows of ``width`` centred on the times
    ``at``, weighted by duration: from the running trapezoidal integral of p, so a
    short spike counts by its area wherever it falls between the reading times. A
    window past either end keeps its part inside [t[0], t[-1]]. Non-finite samples (a
    probe with no particle in reach) are left out, the series joined across them."""
    t, p = np.asarray(t, dtype=float), np.asarray(p, dtype=float)
    keep = np.isfinite(t) & np.isfinite(p)
    t, p = t[keep], p[keep]
    if t.size == 0:
        return np.full(np.shape(at), np.nan)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))])
    lo = np.clip(np.asarray(at) - 0.5 * width, t[0], t[-1])
    hi = np.clip(np.asarray(at) + 0.5 * width, t[0], t[-1])
    span = hi - lo
    inside = np.interp(hi, t, integral) - np.interp(lo, t, integral)
    return np.where(span > 0, inside / np.where(span > 0, span, 1.0), np.interp(at, t, p))


def moving_average(t, p, width):
    """(grid, :func:`box_mean` of p over ``width`` at each grid time): a sensor of time
    resolution ``width``, read every width/20 from t[0] (so a reading does not depend
    on how long the series runs on after it)."""
    if len(t) < 3:
        return np.asarray(t, dtype=float), np.asarray(p, dtype=float)
    step = width / 20
    grid = t[0] + step * np.arange(int((t[-1] - t[0]) / step) + 1)
    return grid, box_mean(t, p, grid, width)


def high_pass_rms(t, p, width=0.2):
    """RMS over time of p minus its moving average over ``width`` (same units as t),
    one window in from either end: the noise of a pressure signal."""
    if len(t) < 3:
        return float("nan")
    t, p = np.asarray(t, dtype=float), np.asarray(p, dtype=float)
    keep = np.isfinite(t) & np.isfinite(p)
    t, p = t[keep], p[keep]
    if t.size < 3:
        return float("nan")
    d2 = (p - box_mean(t, p, t, width)) ** 2
    inner = (t >= t[0] + width) & (t <= t[-1] - width)
    if inner.sum() < 2:
        inner = np.ones_like(inner)
    ti, di = t[inner], d2[inner]
    duration = ti[-1] - ti[0]
    if duration <= 0:
        return float(np.sqrt(np.mean(di)))
    return float(np.sqrt(np.sum(0.5 * (di[1:] + di[:-1]) * np.diff(ti)) / duration))


def sloshing_mode(length, depth, g=9.81):
    """The first sloshing mode of a tank of ``length`` filled to ``depth`` (linear
    theory): (k, omega, period), k = pi / length, omega^2 = g k tanh(k depth)."""
    k = np.pi / length
    omega = float(np.sqrt(g * k * np.tanh(k * depth)))
    return k, omega, 2.0 * np.pi / omega


def sloshing_velocity(positions, length, depth, amplitude):
    """The first mode's velocity where its surface is flat, the bed at y = 0 and the
    walls at x = 0 and ``length``: the gradient of phi = B cosh(k y) cos(k x) cos(omega t),
    scaled so that |u| = ``amplitude`` at the surface at mid-tank. The depth-mean
    horizontal velocity at mid-tank then varies as -cos(omega t)."""
    k, _, _ = sloshing_mode(length, depth)
    x, y = positions[:, 0], positions[:, 1]
    scale = amplitude / np.cosh(k * depth)
    return np.column_stack([-scale * np.cosh(k * y) * np.sin(k * x), scale * np.sinh(k * y) * np.cos(k * x)])


def zero_crossings(t, v):
    """The times where v changes sign, linearly interpolated between samples."""
    t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    i = np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))
    return t[i] - v[i] * (t[i + 1] - t[i]) / (v[i + 1] - v[i])


def front_lead(model, experiment, upto=MARTIN_MOYCE_UPTO):
    """The smallest relative lead (model - exp) / exp of the model's front over the
    experimental points up to T = ``upto``: >= 0 when the model leads at every point."""
    tm, zm = model
    te, ze = experiment
    keep = (te >= tm[0]) & (te <= min(tm[-1], upto + 1e-12))
    if not keep.any():
        return float("nan")
    return float(np.min((np.interp(te[keep], tm, zm) - ze[keep]) / ze[keep]))


def best_delay(model, experiment, upto=MARTIN_MOYCE_UPTO, delays=MARTIN_MOYCE_DELAYS):
    """(dT, largest relative error) of the start delay in ``delays`` that brings the
    model's front closest to every experimental point up to T = ``upto``: the model
    read at T - dT. Instant-release models lead Martin & Moyce's fronts by 0.2-0.3 in
    T, the time their gate took to lift."""
    tm, zm = model
    best = (float("nan"), float("inf"))
    for d in delays:
        e = compare((tm + d, zm), experiment, upto=upto)
        if e["n"] and e["max_relative"] < best[1]:
            best = (float(d), e["max_relative"])
    return best


def martin_moyce_errors(model, experiment, upto=MARTIN_MOYCE_UPTO):
    """:func:`compare` of the front and the residual height (both as from
    :func:`martin_moyce_model` and :func:`martin_moyce`) up to T, tau = ``upto``;
    the front's smallest lead (:func:`front_lead`) and its best start delay with the
    error left (:func:`best_delay`)."""
    return {"front": compare(model["front"], experiment["front"], upto=upto),
            "height": compare(model["height"], experiment["height"], upto=upto),
            "lead": front_lead(model["front"], experiment["front"], upto=upto),
            "delay": best_delay(model["front"], experiment["front"], upto=upto)}


def zhou_errors(model, experiment, upto=ZHOU_UPTO, window=ZHOU_SENSOR_WINDOW):
    """Zhou's measures (as from :func:`zhou_model` and :func:`zhou`): :func:`compare`
    of H1 and H2 up to T = ``upto``; (model, experiment) pairs of the wall pressure's
    first rise time, first peak (time, value), plateau mean and second peak (time,
    value), the model's pressure read through a sensor of time resolution ``window``
    (:func:`moving_average`); the raw model pressure's noise."""
    sensor = moving_average(*model["P"], window)
    return {"H1": compare(model["H1"], experiment["H1"], upto=upto),
            "H2": compare(model["H2"], experiment["H2"], upto=upto),
            "rise": (first_rise(*sensor), first_rise(*experiment["P"])),
            "peak": (first_peak(*sensor), first_peak(*experiment["P"])),
            "plateau": (window_mean(*sensor, ZHOU_PLATEAU), window_mean(*experiment["P"], ZHOU_PLATEAU)),
            "second_peak": (window_peak(*sensor, ZHOU_SECOND_PEAK),
                            window_peak(*experiment["P"], ZHOU_SECOND_PEAK)),
            "noise": high_pass_rms(*model["P"])}


def tip_depth(T, h):
    """H1's depth just behind the surge tip: its duration-weighted mean over ZHOU_TIP."""
    return float(box_mean(T, h, 0.5 * (ZHOU_TIP[0] + ZHOU_TIP[1]), ZHOU_TIP[1] - ZHOU_TIP[0]))


def zhou_impact(model, experiment, window=ZHOU_SENSOR_WINDOW):
    """The impact's measures as (model, experiment) pairs (as from :func:`zhou_model`
    and :func:`zhou`): H1's depth just behind the surge tip (:func:`tip_depth`), the
    wall pressure's first rise (:func:`first_rise`) and its mean over ZHOU_IMPACT, the
    model's pressure read through a sensor of time resolution ``window``."""
    m = sensor_measures(*model["P"], window)
    return {"tip_depth": (tip_depth(*model["H1"]), tip_depth(*experiment["H1"])),
            "rise": (m["rise"], first_rise(*experiment["P"])),
            "impact": (m["impact"], window_mean(*experiment["P"], ZHOU_IMPACT))}


def sensor_measures(T, p, window=ZHOU_SENSOR_WINDOW):
    """A simulated wall pressure (T, p/(rho g H)) read through a sensor of time
    resolution ``window`` (:func:`moving_average`): its first rise, its mean over
    ZHOU_IMPACT and its plateau mean (ZHOU_PLATEAU)."""
    sensor = moving_average(T, p, window)
    return {"rise": first_rise(*sensor), "impact": window_mean(*sensor, ZHOU_IMPACT),
            "plateau": window_mean(*sensor, ZHOU_PLATEAU)}


def read_probes(path):
    """probes.csv as a structured array (one field per column, at least 1-D)."""
    return np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True))


def scene_errors(scene, probes):
    """Flat {measure: value} of a run's probes (:func:`read_probes`) against the
    experiment named by the scene's [validation] table, {} when it names none.

    Martin & Moyce (the table has a, n2 and the data files of the probes front and
    residual_height): front_max_relative, front_rms, front_lead, front_delay,
    front_delayed_max_relative, height_max_relative, height_rms.
    Zhou (the table has clock_offset_s and the data files of H1, H2, P):
    H1_rms, H2_rms, P_rise_error, P_peak_time_error, P_second_peak_time_error (in
    t sqrt(g/H)), P_peak_error, P_plateau_error (relative: |model/exp - 1|), P_noise.
    {} too when the probes the table names are not in ``probes``. Raises
    FileNotFoundError when a data file is missing.
    """
    v = scene.validation or {}
    g = scene.gravity_magnitude
    missing = [k for k in ("front", "residual_height", "H1", "H2", "P") if k in v and k not in probes.dtype.names]
    if missing:  # a scene whose probes were overridden away: nothing to compare
        return {}
    if all(k in v for k in ("a", "n2", "front", "residual_height")):
        experiment = {"front": load(v["front"]), "height": load(v["residual_height"])}
        model = martin_moyce_model(probes["time"], probes["front"], probes["residual_height"],
                                   v["a"], v["n2"], scene.numerics.dx, g=g)
        e = martin_moyce_errors(model, experiment)
        return {"front_max_relative": e["front"]["max_relative"], "front_rms": e["front"]["rms"],
                "front_lead": e["lead"], "front_delay": e["delay"][0], "front_delayed_max_relative": e["delay"][1],
                "height_max_relative": e["height"]["max_relative"], "height_rms": e["height"]["rms"]}
    if all(k in v for k in ("clock_offset_s", "H1", "H2", "P")):
        H, rho = scene.water_height, scene.fluid.density
        experiment = zhou({k: v[k] for k in ("H1", "H2", "P")}, t0=v["clock_offset_s"], H=H, rho=rho, g=g)
        model = zhou_model(probes["time"], probes["H1"], probes["H2"], probes["P"], H=H, rho=rho, g=g)
        e = zhou_errors(model, experiment)
        (rise_m, rise_e), ((tm, pm), (te, pe)) = e["rise"], e["peak"]
        (plat_m, plat_e), ((t2m, _), (t2e, _)) = e["plateau"], e["second_peak"]
        return {"H1_rms": e["H1"]["rms"], "H2_rms": e["H2"]["rms"], "P_rise_error": abs(rise_m - rise_e),
                "P_peak_time_error": abs(tm - te), "P_peak_error": abs(pm - pe),
                "P_plateau_error": abs(plat_m / plat_e - 1.0), "P_second_peak_time_error": abs(t2m - t2e),
                "P_noise": e["noise"]}
    return {}
