"""Experimental data (the repository's data/ folder) and the error of a run's probes against it.

Scalings (data/README.md):
- Martin & Moyce: column width a, height n^2 a. Front: T = n t sqrt(g/a), Z = x/a;
  residual height at the back wall: tau = t sqrt(g/a), h / (n^2 a).
  The model's front is the leading edge of its farthest particle's cell
  (probe x + dx/2), so that Z = 1 at t = 0 as in the experiment.
- Zhou et al.: the gate opens at t0 on the experiment's clock, one offset for all three
  files, known only to the range ZHOU_T0_RANGE (data/README.md gives the reasons);
  T = (t - t0) sqrt(g/H), h/H, p/(rho g H). The pressure record is compared with the
  wall probe at 0.2 H (the literature's P1), the frictionless references
  (ZHOU_REFERENCES) with the wall point at the sensor's centre, z = 0.16 m.
"""

import numpy as np

from .scene import data_folder

ZHOU_T0_RANGE = (3.37, 3.43)  # s, the gate's opening on the experiment's clock
ZHOU_T0_STEP = 0.005  # s between the clock offsets over which a range's best value is taken
ZHOU_H = 0.6  # m
ZHOU_FILES = {"H1": "zhou_1999/depth_H1_x2.725m.csv", "H2": "zhou_1999/depth_H2_x2.228m.csv",
              "P1": "zhou_1999/wall_pressure_z0.16m.csv"}
ZHOU_GAUGES = ("H1", "H2")  # the depth gauges; the other record is the wall pressure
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
# a depth gauge is wet above 0.02 H (0.012 m: twice the dry record's offset of 0.005-0.006 m),
# held for 0.1 in t sqrt(g/H) (a drop or a digitised spike that passes the gauge is not
# its arrival)
ZHOU_WET = 0.02
ZHOU_WET_HOLD = 0.1
ZHOU_BETWEEN = (3.0, 5.0)  # the gauges between the surge and the reflected bore, in t sqrt(g/H)
ZHOU_BORE_AFTER = 4.0  # the reflected bore is looked for after the surge has passed H1
ZHOU_BORE_RISE = 0.1  # h/H: the bore lifts H1 this far above its mean over ZHOU_BETWEEN
ZHOU_ONSET = 0.1  # p/(rho g H): the wall pressure's onset, where the sensor first exceeds it
ZHOU_RMS_STEP = 0.01  # t sqrt(g/H) between the times a depth RMS over a window is taken at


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


def zhou(t0, files=ZHOU_FILES, H=ZHOU_H, rho=1000.0, g=9.81):
    """Experimental H1, H2 (T, h/H) and wall pressure P (T, p/(rho g H)), with the
    gate opening at ``t0`` [s] on their clock; ``files`` maps H1, H2 and the pressure
    probe (P1, or P) to data files."""
    out = {}
    for name, relative in files.items():
        t, v = load(relative)
        out[name if name in ZHOU_GAUGES else "P"] = ((t - t0) * np.sqrt(g / H),
                                                     v / (H if name in ZHOU_GAUGES else rho * g * H))
    return out


def clock_offsets(offset, step=ZHOU_T0_STEP):
    """(the ends, the offsets sampled every ``step`` from the first end to the last, both
    included) of a clock offset: one number, or a range [a, b] with a <= b."""
    if np.ndim(offset) == 0:
        return (float(offset),), (float(offset),)
    a, b = (float(x) for x in offset)
    grid = a + step * np.arange(int(np.floor((b - a) / step + 1e-9)) + 1)
    if b - grid[-1] > 1e-9:
        grid = np.append(grid, b)
    return tuple(dict.fromkeys((a, b))), tuple(float(round(x, 9)) for x in grid)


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


def _finite(t, y):
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(t) & np.isfinite(y)
    return t[keep], y[keep]


def held_crossing(t, y, level, after=-np.inf, hold=0.0):
    """The first time from ``after`` on at which y rises above ``level`` and stays above
    it: over consecutive samples spanning at least ``hold``, or to the series' end. The
    time is interpolated linearly between the last sample at or below the level and the
    first above it (not before ``after``; the first sample from ``after`` on where y is
    above the level there already); NaN where y never does."""
    t, y = _finite(t, y)
    above = y > level
    i, n = int(np.searchsorted(t, after)), t.size
    while i < n:
        if not above[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and above[j + 1]:
            j += 1
        if t[j] - t[i] >= hold or j == n - 1:
            if i == 0 or above[i - 1]:  # above from the first sample looked at
                return float(t[i])
            cross = t[i - 1] + (level - y[i - 1]) * (t[i] - t[i - 1]) / (y[i] - y[i - 1])
            return float(max(cross, after))
        i = j + 1
    return float("nan")


def first_arrival(T, h, threshold=ZHOU_WET, hold=ZHOU_WET_HOLD):
    """When a depth gauge h(T) [h/H] first wets: h rises above ``threshold`` (0.02 H)
    and holds for ``hold`` (:func:`held_crossing`)."""
    return held_crossing(T, h, threshold, hold=hold)


def covered_mean(T, h, window):
    """Duration-weighted mean of h over T in ``window`` (:func:`box_mean`); NaN unless
    the series covers the whole window."""
    T, h = _finite(T, h)
    if T.size < 2 or T[0] > window[0] or T[-1] < window[1]:
        return float("nan")
    return float(box_mean(T, h, 0.5 * (window[0] + window[1]), window[1] - window[0]))


def bore_arrival(T, h, window=ZHOU_BETWEEN, rise=ZHOU_BORE_RISE, after=ZHOU_BORE_AFTER, hold=ZHOU_WET_HOLD):
    """When the bore reflected from the far wall reaches a gauge h(T) [h/H]: the first
    time after T = ``after`` (4: the surge has passed) at which h rises ``rise`` (0.1 H)
    above its own mean over ``window`` (3-5, between the surge and the bore:
    :func:`covered_mean`) and holds for ``hold`` (:func:`held_crossing`). A level of the
    gauge's own, not a fixed depth, so that a model that is shallower or deeper behind
    the surge is timed by the same jump."""
    level = covered_mean(T, h, window)
    return held_crossing(T, h, level + rise, after=after, hold=hold) if np.isfinite(level) else float("nan")


def window_rms(model, experiment, window=ZHOU_BETWEEN, step=ZHOU_RMS_STEP):
    """RMS over time of model - experiment for T in ``window``: both series
    interpolated linearly every ``step`` (so that the record's uneven sampling weighs
    nothing); NaN unless both cover the whole window."""
    (tm, ym), (te, ye) = _finite(*model), _finite(*experiment)
    if min(tm.size, te.size) < 2 or max(tm[0], te[0]) > window[0] or min(tm[-1], te[-1]) < window[1]:
        return float("nan")
    grid = np.linspace(window[0], window[1], int(round((window[1] - window[0]) / step)) + 1)
    return float(np.sqrt(np.mean((np.interp(grid, tm, ym) - np.interp(grid, te, ye)) ** 2)))


def range_distance(value, bounds):
    """How far ``value`` lies outside [min(bounds), max(bounds)]: 0 inside."""
    lo, hi = min(bounds), max(bounds)
    return float(max(lo - value, value - hi, 0.0)) if np.isfinite(value) else float("nan")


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
    of H1 and H2 up to T = ``upto`` and their RMS over ZHOU_BETWEEN
    (:func:`window_rms`: "H1_between", "H2_between"); (model, experiment) pairs of
    each gauge's first arrival (:func:`first_arrival`: "H1_arrival", "H2_arrival"),
    the reflected bore's arrival at H1 (:func:`bore_arrival`: "H1_bore"), the wall
    pressure's first rise time, first peak (time, value), mean over ZHOU_IMPACT
    ("impact"), plateau mean and second peak (time, value), the model's pressure read
    through a sensor of time resolution ``window`` (:func:`moving_average`); the raw
    model pressure's noise."""
    sensor = moving_average(*model["P"], window)
    out = {"H1": compare(model["H1"], experiment["H1"], upto=upto),
           "H2": compare(model["H2"], experiment["H2"], upto=upto),
           "rise": (first_rise(*sensor), first_rise(*experiment["P"])),
           "peak": (first_peak(*sensor), first_peak(*experiment["P"])),
           "impact": (window_mean(*sensor, ZHOU_IMPACT), window_mean(*experiment["P"], ZHOU_IMPACT)),
           "plateau": (window_mean(*sensor, ZHOU_PLATEAU), window_mean(*experiment["P"], ZHOU_PLATEAU)),
           "second_peak": (window_peak(*sensor, ZHOU_SECOND_PEAK),
                           window_peak(*experiment["P"], ZHOU_SECOND_PEAK)),
           "noise": high_pass_rms(*model["P"]),
           "H1_bore": (bore_arrival(*model["H1"]), bore_arrival(*experiment["H1"]))}
    for gauge in ZHOU_GAUGES:
        out[f"{gauge}_arrival"] = (first_arrival(*model[gauge]), first_arrival(*experiment[gauge]))
        out[f"{gauge}_between"] = window_rms(model[gauge], experiment[gauge])
    return out


def tip_depth(T, h):
    """H1's depth just behind the surge tip: its duration-weighted mean over ZHOU_TIP."""
    return float(box_mean(T, h, 0.5 * (ZHOU_TIP[0] + ZHOU_TIP[1]), ZHOU_TIP[1] - ZHOU_TIP[0]))


def zhou_impact(model, experiment, window=ZHOU_SENSOR_WINDOW):
    """The impact's measures as (model, experiment) pairs (as from :func:`zhou_model`
    and :func:`zhou`): H1's depth just behind the surge tip (:func:`tip_depth`), the
    wall pressure's first rise (:func:`first_rise`), its mean over ZHOU_IMPACT and its
    plateau mean (ZHOU_PLATEAU), the model's pressure read through a sensor of time
    resolution ``window``."""
    m = sensor_measures(*model["P"], window)
    return {"tip_depth": (tip_depth(*model["H1"]), tip_depth(*experiment["H1"])),
            "rise": (m["rise"], first_rise(*experiment["P"])),
            "impact": (m["impact"], window_mean(*experiment["P"], ZHOU_IMPACT)),
            "plateau": (m["plateau"], window_mean(*experiment["P"], ZHOU_PLATEAU))}


def sensor_measures(T, p, window=ZHOU_SENSOR_WINDOW):
    """A simulated wall pressure (T, p/(rho g H)) read through a sensor of time
    resolution ``window`` (:func:`moving_average`): its onset (first above ZHOU_ONSET),
    its first rise (above 0.25), its mean over ZHOU_IMPACT and its plateau mean
    (ZHOU_PLATEAU)."""
    sensor = moving_average(T, p, window)
    return {"onset": first_rise(*sensor, threshold=ZHOU_ONSET), "rise": first_rise(*sensor),
            "impact": window_mean(*sensor, ZHOU_IMPACT), "plateau": window_mean(*sensor, ZHOU_PLATEAU)}


def reference_measures(window=ZHOU_SENSOR_WINDOW):
    """(smallest, largest) over the frictionless references (:func:`zhou_references`)
    of each of their :func:`sensor_measures`."""
    m = [sensor_measures(*ref["P"], window) for ref in zhou_references().values()]
    return {key: (min(x[key] for x in m), max(x[key] for x in m)) for key in m[0]}


def read_probes(path):
    """probes.csv as a structured array (one field per column, at least 1-D)."""
    return np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True))


# Zhou's measures in scene_errors, {p} the pressure probe of the [validation] table, by
# how they depend on the clock: "error" on it, smaller is better (a range of clock
# offsets gives each end and the best over the range), "clock" on it (each end), "once"
# not at all (the model's own, or a record's measure that moves with the clock).
ZHOU_MEASURES = (
    ("H1_rms", "error"), ("H2_rms", "error"), ("{p}_rise_error", "error"), ("{p}_peak_time_error", "error"),
    ("{p}_peak_error", "once"), ("{p}_plateau_error", "error"), ("{p}_second_peak_time_error", "error"),
    ("{p}_noise", "once"), ("{p}_impact_error", "error"),
    ("{p}_rise", "once"), ("{p}_impact", "once"), ("{p}_plateau", "once"),
    ("{p}_rise_record", "clock"), ("{p}_impact_record", "clock"), ("{p}_plateau_record", "clock"),
    ("H1_between_rms", "error"), ("H2_between_rms", "error"),
    ("H1_arrival", "once"), ("H2_arrival", "once"), ("H1_arrival_record", "clock"), ("H2_arrival_record", "clock"),
    ("H1_arrival_lead", "clock"), ("H2_arrival_lead", "clock"),
    ("H1_bore", "once"), ("H1_bore_record", "clock"), ("H1_bore_error", "error"),
)
ZHOU_POINT = "P_point"  # the probe at the sensor's centre that is held to the frictionless references
ZHOU_POINT_MEASURES = ("onset", "impact", "plateau")


def zhou_measures(e, p="P1"):
    """The flat measures of ZHOU_MEASURES from :func:`zhou_errors` ``e`` at one clock
    offset, ``p`` the pressure probe's name. Times in t sqrt(g/H), depths in H,
    pressures in rho g H. Errors: the RMS of the depths up to ZHOU_UPTO and over
    ZHOU_BETWEEN; |model - record| of the rise, peak and second-peak times and of the
    bore's arrival; |model/record - 1| of the mean over ZHOU_IMPACT ("impact") and of
    the plateau; |model - record| of the first peak's value. The model's rise, impact,
    plateau, arrivals and bore, the record's (``_record``), and each gauge's lead,
    record - model (positive where the model arrives first)."""
    (rise_m, rise_e), ((tm, pm), (te, pe)) = e["rise"], e["peak"]
    (impact_m, impact_e), (plat_m, plat_e) = e["impact"], e["plateau"]
    ((t2m, _), (t2e, _)), (bore_m, bore_e) = e["second_peak"], e["H1_bore"]
    out = {"H1_rms": e["H1"]["rms"], "H2_rms": e["H2"]["rms"], f"{p}_rise_error": abs(rise_m - rise_e),
           f"{p}_peak_time_error": abs(tm - te), f"{p}_peak_error": abs(pm - pe),
           f"{p}_plateau_error": abs(plat_m / plat_e - 1.0), f"{p}_second_peak_time_error": abs(t2m - t2e),
           f"{p}_noise": e["noise"], f"{p}_impact_error": abs(impact_m / impact_e - 1.0),
           f"{p}_rise": rise_m, f"{p}_impact": impact_m, f"{p}_plateau": plat_m,
           f"{p}_rise_record": rise_e, f"{p}_impact_record": impact_e, f"{p}_plateau_record": plat_e,
           "H1_bore": bore_m, "H1_bore_record": bore_e, "H1_bore_error": abs(bore_m - bore_e)}
    for gauge in ZHOU_GAUGES:
        arrival_m, arrival_e = e[f"{gauge}_arrival"]
        out.update({f"{gauge}_between_rms": e[f"{gauge}_between"], f"{gauge}_arrival": arrival_m,
                    f"{gauge}_arrival_record": arrival_e, f"{gauge}_arrival_lead": arrival_e - arrival_m})
    return out


def point_measures(T, p, references):
    """P_point's :func:`sensor_measures` (onset, impact, plateau: ``P_point_<measure>``)
    and each one's distance to the frictionless references' range (``references``, as
    from :func:`reference_measures`; ``P_point_<measure>_error``, 0 inside it)."""
    m = sensor_measures(T, p)
    out = {f"{ZHOU_POINT}_{k}": m[k] for k in ZHOU_POINT_MEASURES}
    out.update({f"{ZHOU_POINT}_{k}_error": range_distance(m[k], references[k]) for k in ZHOU_POINT_MEASURES})
    return out


def clock_key(key, t0):
    """``key@t0``, t0 [s] in the shortest form (``P1_rise_error@3.37``)."""
    return f"{key}@{t0:g}"


def over_the_clock(measures_at, kinds, ends, grid):
    """Flat {key: value} of measures that depend on the clock: ``measures_at`` maps each
    offset of ``grid`` to its {key: value}, ``kinds`` gives each key's kind (as in
    ZHOU_MEASURES). One offset: every key as it is. A range (``ends``, the offsets of
    ``grid`` between them): "once" keys as at the first end, "clock" keys at each end
    (``key@t0``), "error" keys at each end and, under the key itself, their smallest
    value over ``grid``."""
    first = measures_at[ends[0]]
    if len(grid) == 1:
        return {key: first[key] for key in kinds}
    out = {}
    for key, kind in kinds.items():
        if kind == "once":
            out[key] = first[key]
            continue
        if kind == "error":
            values = [measures_at[t0][key] for t0 in grid if np.isfinite(measures_at[t0][key])]
            out[key] = min(values) if values else float("nan")
        out.update({clock_key(key, t0): measures_at[t0][key] for t0 in ends})
    return out


# (label, model key, record key, error key) of the comparison's table; {p} is the pressure
# probe. The error of an arrival is the model's lead, record - model.
ZHOU_ROWS = (
    ("H1 depth RMS, T <= 6 [H]", None, None, "H1_rms"),
    ("H2 depth RMS, T <= 6 [H]", None, None, "H2_rms"),
    ("H1 depth RMS, T in [3, 5] [H]", None, None, "H1_between_rms"),
    ("H2 depth RMS, T in [3, 5] [H]", None, None, "H2_between_rms"),
    ("H1 wets (h > 0.02 H), error: lead [T]", "H1_arrival", "H1_arrival_record", "H1_arrival_lead"),
    ("H2 wets (h > 0.02 H), error: lead [T]", "H2_arrival", "H2_arrival_record", "H2_arrival_lead"),
    ("H1 reflected bore arrives [T]", "H1_bore", "H1_bore_record", "H1_bore_error"),
    ("{p} rise (p > 0.25 rho g H) [T]", "{p}_rise", "{p}_rise_record", "{p}_rise_error"),
    ("{p} mean, T in [2.9, 3.4] [rho g H], relative", "{p}_impact", "{p}_impact_record", "{p}_impact_error"),
    ("{p} plateau, T in [3.5, 5] [rho g H], relative", "{p}_plateau", "{p}_plateau_record", "{p}_plateau_error"),
    ("{p} first peak [rho g H]", None, None, "{p}_peak_error"),
    ("{p} first-peak time [T]", None, None, "{p}_peak_time_error"),
    ("{p} second-peak time [T]", None, None, "{p}_second_peak_time_error"),
    ("{p} noise [rho g H]", "{p}_noise", None, None),
)
ZHOU_POINT_ROWS = (  # (label, measure): against the frictionless references' range
    ("P_point onset (p > 0.1 rho g H) [T]", "onset"),
    ("P_point mean, T in [2.9, 3.4] [rho g H]", "impact"),
    ("P_point plateau, T in [3.5, 5] [rho g H]", "plateau"),
)
ZHOU_LEGEND = ("error: |model - record|, |model/record - 1| where relative; a gauge's lead: record - model "
               "(> 0: the model wets first); P_point: the distance to the frictionless references' range")
MARTIN_MOYCE_LEGEND = ("the front and the height against the measured points up to T = 3 "
                       "(sph.validation.martin_moyce_errors)")
MARTIN_MOYCE_ROWS = (  # (label, error key)
    ("front, largest relative error", "front_max_relative"), ("front RMS [a]", "front_rms"),
    ("front, smallest lead (relative)", "front_lead"), ("front, best start delay [T]", "front_delay"),
    ("front after the delay, largest relative error", "front_delayed_max_relative"),
    ("residual height, largest relative error", "height_max_relative"), ("residual height RMS", "height_rms"),
)


def _row(label, model=None, record=None, error=None, best=None, references=None):
    return {"measure": label, "model": model, "record": record, "error": error, "best": best,
            "references": references}


def zhou_rows(errors, p, ends, references=None):
    """The comparison table's rows (ZHOU_ROWS, then ZHOU_POINT_ROWS where ``references``
    are given) from the flat ``errors`` of :func:`over_the_clock`: each {"measure",
    "model", "record" and "error" (one value per end of the clock, or None), "best"
    (the smallest error over a range, or None), "references" ((smallest, largest), or
    None)}."""
    kinds = {key.format(p=p): kind for key, kind in ZHOU_MEASURES}
    ranged = len(ends) > 1

    def at_ends(key):
        if key is None:
            return None
        if kinds[key] == "once" or not ranged:
            return [errors[key]] * len(ends)
        return [errors[clock_key(key, t0)] for t0 in ends]

    rows = []
    for label, model, record, error in ZHOU_ROWS:
        model, record, error = (k.format(p=p) if k else None for k in (model, record, error))
        best = errors[error] if ranged and error and kinds[error] == "error" else None
        rows.append(_row(label.format(p=p), errors[model] if model else None, at_ends(record), at_ends(error), best))
    if references is not None:
        for label, k in ZHOU_POINT_ROWS:
            rows.append(_row(label, errors[f"{ZHOU_POINT}_{k}"], error=[errors[f"{ZHOU_POINT}_{k}_error"]] * len(ends),
                             references=list(references[k])))
    return rows


def scene_comparison(scene, probes):
    """A run's probes (:func:`read_probes`) against the experiment the scene's
    [validation] table names: {"experiment", "clock_offset_s" (the ends of the
    clock's range, or its one value, in a list; None where there is no clock),
    "errors" (:func:`scene_errors`), "rows" (the table :func:`format_comparison`
    prints: :func:`zhou_rows`), "legend" (what its errors are)}. None when the table
    names no experiment or the probes it names are not in ``probes``. Raises
    FileNotFoundError when a data file is missing."""
    v = scene.validation or {}
    g = scene.gravity_magnitude
    missing = [k for k in ("front", "residual_height", "H1", "H2", "P", "P1") if k in v and k not in probes.dtype.names]
    if missing:  # a scene whose probes were overridden away: nothing to compare
        return None
    if all(k in v for k in ("a", "n2", "front", "residual_height")):
        experiment = {"front": load(v["front"]), "height": load(v["residual_height"])}
        model = martin_moyce_model(probes["time"], probes["front"], probes["residual_height"],
                                   v["a"], v["n2"], scene.numerics.dx, g=g)
        e = martin_moyce_errors(model, experiment)
        errors = {"front_max_relative": e["front"]["max_relative"], "front_rms": e["front"]["rms"],
                  "front_lead": e["lead"], "front_delay": e["delay"][0],
                  "front_delayed_max_relative": e["delay"][1],
                  "height_max_relative": e["height"]["max_relative"], "height_rms": e["height"]["rms"]}
        return {"experiment": "Martin & Moyce 1952", "clock_offset_s": None, "errors": errors,
                "rows": [_row(label, error=[errors[key]]) for label, key in MARTIN_MOYCE_ROWS],
                "legend": MARTIN_MOYCE_LEGEND}
    if "clock_offset_s" in v and "H1" in v and "H2" in v and ("P1" in v or "P" in v):
        p = "P1" if "P1" in v else "P"
        H, rho = scene.water_height, scene.fluid.density
        ends, grid = clock_offsets(v["clock_offset_s"])
        model = zhou_model(probes["time"], probes["H1"], probes["H2"], probes[p], H=H, rho=rho, g=g)
        files = {k: v[k] for k in ("H1", "H2", p)}
        measures_at = {t0: zhou_measures(zhou_errors(model, zhou(t0, files, H=H, rho=rho, g=g)), p)
                       for t0 in dict.fromkeys((*ends, *grid))}
        errors = over_the_clock(measures_at, {key.format(p=p): kind for key, kind in ZHOU_MEASURES}, ends, grid)
        references = None
        if ZHOU_POINT in probes.dtype.names:
            references = reference_measures()
            T, point = zhou_model(probes["time"], probes["H1"], probes["H2"], probes[ZHOU_POINT],
                                  H=H, rho=rho, g=g)["P"]
            errors.update(point_measures(T, point, references))
        return {"experiment": "Zhou et al. 1999", "clock_offset_s": list(ends), "errors": errors,
                "rows": zhou_rows(errors, p, ends, references), "legend": ZHOU_LEGEND}
    return None


def scene_errors(scene, probes):
    """Flat {measure: value} of a run's probes (:func:`read_probes`) against the
    experiment named by the scene's [validation] table, {} when it names none.

    Martin & Moyce (the table has a, n2 and the data files of the probes front and
    residual_height): front_max_relative, front_rms, front_lead, front_delay,
    front_delayed_max_relative, height_max_relative, height_rms.

    Zhou (the table has clock_offset_s and the data files of H1, H2 and the pressure
    probe p, P1 or P): :func:`zhou_measures`, in t sqrt(g/H), H and rho g H:
    H1_rms, H2_rms, p_rise_error, p_peak_time_error, p_peak_error, p_plateau_error,
    p_second_peak_time_error, p_noise, p_impact_error; the model's p_rise, p_impact,
    p_plateau and the record's p_rise_record, p_impact_record, p_plateau_record;
    H1_between_rms, H2_between_rms (over ZHOU_BETWEEN); H1_arrival, H2_arrival (the
    model's, :func:`first_arrival`), H1_arrival_record, H2_arrival_record,
    H1_arrival_lead, H2_arrival_lead (record - model); H1_bore (the model's,
    :func:`bore_arrival`), H1_bore_record, H1_bore_error. With a clock_offset_s range
    [a, b], each measure that depends on the clock also at both ends, ``key@a`` and
    ``key@b`` (:func:`clock_key`), and each error under its own key the smallest over
    the range, sampled every ZHOU_T0_STEP (:func:`over_the_clock`). With a probe named
    P_point: :func:`point_measures` against the frictionless references.

    {} too when the probes the table names are not in ``probes``. Raises
    FileNotFoundError when a data file is missing.
    """
    comparison = scene_comparison(scene, probes)
    return comparison["errors"] if comparison else {}


def _cell(value, width=13):
    if value is None:
        return " " * width
    if isinstance(value, str):
        return f"{value:>{width}}"
    return f"{value:>{width}.3f}" if np.isfinite(value) else f"{'-':>{width}}"


def format_comparison(comparison):
    """The lines of :func:`scene_comparison`'s table: measure, model, the record at
    each end of the clock (the frictionless references' range for P_point), the error
    at each end and, for a range, the best over it ("-": not measured, e.g. a run too
    short for the measure's window); the model and record columns only where a row
    has them."""
    rows = comparison["rows"]
    ends = comparison["clock_offset_s"] or [None]
    ranged = len(ends) > 1
    at = [f"@{t0:g}" if ranged else "" for t0 in ends]
    with_model = any(r["model"] is not None for r in rows)
    with_record = any(r["record"] is not None or r["references"] is not None for r in rows)
    width = max(len(r["measure"]) for r in rows) + 2
    head = ([_cell("model")] if with_model else []) + ([_cell("record" + a) for a in at] if with_record else [])
    head += [_cell("error" + a) for a in at] + ([_cell("best")] if ranged else [])
    if comparison["clock_offset_s"] is None:
        title = f"against {comparison['experiment']}:"
    else:
        title = (f"against {comparison['experiment']}, the gate opening at t0 = "
                 f"{' and '.join(f'{t0:g}' for t0 in ends)} s on the record's clock (T = t sqrt(g/H)):")
    lines = [title, f"{'measure':<{width}}" + "".join(head)]
    for r in rows:
        if r["references"] is not None:
            record = [f"{r['references'][0]:.2f}-{r['references'][1]:.2f}"] * len(ends)
        else:
            record = r["record"] or [None] * len(ends)
        cells = [_cell(r["model"])] if with_model else []
        cells += [_cell(x) for x in record] if with_record else []
        cells += [_cell(x) for x in (r["error"] or [None] * len(ends))] + ([_cell(r["best"])] if ranged else [])
        lines.append((f"{r['measure']:<{width}}" + "".join(cells)).rstrip())
    return lines + [comparison["legend"]]
