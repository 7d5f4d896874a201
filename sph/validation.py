"""Data files (the repository's data/ folder) and a run's probes against them.

The scene's [[validation]] comparisons (sph.scene.Comparison) are read by
:func:`scene_comparison` and :func:`scene_errors`: each probe column in its time and value
units, each data file scaled and offset to the same units, and the measures of
sph.scene.MEASURE_TYPES (docs/outputs.md lists their keys). A front probe is read at the
leading edge of its farthest particle's cell (x + dx/2), so that Martin & Moyce's
Z = x/a is 1 at t = 0 as in the experiment.

The functions and constants named ZHOU_* serve the documentation's studies of Zhou's
record (data/README.md): its clock known to the range ZHOU_T0_RANGE, T = (t - t0)
sqrt(g/H), h/H, p/(rho g H), and the frictionless references (ZHOU_REFERENCES) at the
sensor's centre, z = 0.16 m.
"""

import numpy as np

from .scene import data_folder, probe_columns, scale_names, scale_value

ZHOU_T0_RANGE = (3.37, 3.43)  # s, the gate's opening on the experiment's clock
ZHOU_H = 0.6  # m
ZHOU_FILES = {"H1": "zhou_1999/depth_H1_x2.725m.csv", "H2": "zhou_1999/depth_H2_x2.228m.csv",
              "P1": "zhou_1999/wall_pressure_z0.16m.csv"}
ZHOU_GAUGES = ("H1", "H2")  # the depth gauges; the other record is the wall pressure
ZHOU_PLATEAU = (3.5, 5.0)  # the wall pressure's plateau after the first peak, in t sqrt(g/H)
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


def clock_offsets(offset, step=0.005):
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


def front_lead(model, experiment, upto=np.inf):
    """The smallest relative lead (model - exp) / exp of a model's series over the
    experimental points up to ``upto``: >= 0 when the model leads at every point."""
    tm, zm = model
    te, ze = experiment
    keep = (te >= tm[0]) & (te <= min(tm[-1], upto + 1e-12))
    if not keep.any():
        return float("nan")
    return float(np.min((np.interp(te[keep], tm, zm) - ze[keep]) / ze[keep]))


def best_delay(model, experiment, delays, upto=np.inf):
    """(dT, largest relative error) of the start delay in ``delays`` that brings the
    model's series closest to every experimental point up to ``upto``: the model read
    at T - dT. Instant-release models lead Martin & Moyce's fronts by 0.2-0.3 in T, the
    time their gate took to lift."""
    tm, zm = model
    best = (float("nan"), float("inf"))
    for d in delays:
        e = compare((tm + d, zm), experiment, upto=upto)
        if e["n"] and e["max_relative"] < best[1]:
            best = (float(d), e["max_relative"])
    return best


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


def as_probes(columns):
    """A structured array like :func:`read_probes`'s from {name: 1-D array} (with "time")."""
    names = list(columns)
    out = np.empty(len(columns["time"]), dtype=[(n, float) for n in names])
    for n in names:
        out[n] = np.asarray(columns[n], dtype=float)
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


def _row(label, model=None, record=None, error=None, best=None, references=None):
    return {"measure": label, "model": model, "record": record, "error": error, "best": best,
            "references": references}


# --------------------------------------------------------------------------- #
# The scene's [[validation]] comparisons (sph.scene.Comparison)
# --------------------------------------------------------------------------- #

CLOCK_STEP = 0.005  # s between the time offsets over which a range's best error is taken
COMPARISON_LEGEND = ("error: |model - record| (relative: |model/record - 1|, where the row says so); "
                     "best: the smallest over the range of time offsets; against a band of references: "
                     "the distance to the band")


def _unit(value, names):
    return scale_value("", value, names)


def model_series(scene, c, probes):
    """(T, v) of the probe column ``c.probe`` in the comparison's units: t / time_unit
    and v / value_unit; a front probe at its cell's leading edge, x + dx/2."""
    names = scale_names(scene)
    v = np.asarray(probes[c.probe], dtype=float)
    if any(p.type == "front" and p.name == c.probe for p in scene.probes):
        v = v + 0.5 * scene.numerics.dx
    return (np.asarray(probes["time"], dtype=float) / _unit(c.time_unit, names),
            v / _unit(c.value_unit, names))


def data_series(scene, c, d, offset):
    """(T, v) of the data file ``d`` in the comparison's units, its time offset
    ``offset`` [s]: t = time_scale * column 1 - offset, in time order (samples at one
    time keep their order in the file), read through its sensor where it has one."""
    names = scale_names(scene)
    t, y = _time_ordered(*load(d.file))
    T = (t * _unit(d.time_scale, names) - offset) / _unit(c.time_unit, names)
    v = y * _unit(d.value_scale, names) / _unit(c.value_unit, names)
    return moving_average(T, v, d.sensor) if d.sensor > 0.0 else (T, v)


def _event(m, series):
    """The time of an "arrival" measure's event in ``series`` (:func:`held_crossing`
    of ``level``, above the series' own mean over ``baseline`` where given)."""
    level = m.level
    if m.baseline is not None:
        base = covered_mean(*series, m.baseline)
        if not np.isfinite(base):
            return float("nan")
        level = base + level
    return held_crossing(*series, level, after=-np.inf if m.after is None else m.after, hold=m.hold)


def _peak(m, series):
    """(time, value) of a "peak" measure: the largest value over ``window``, measured
    from the series' own crossing of ``from_level`` where given."""
    a, b = m.window
    if m.from_level is not None:
        t0 = held_crossing(*series, m.from_level)
        if not np.isfinite(t0):
            return float("nan"), float("nan")
        a, b = t0 + a, t0 + b
    return window_peak(*series, (a, b))


def _level(m, series):
    """A "mean" measure: the mean of the samples over ``window`` (:func:`window_mean`)."""
    return window_mean(*_finite(*series), m.window)


def _at_points(m, model, record):
    """The measures read at the record's points: rms, max_relative, lead, best_delay."""
    if m.type in ("rms", "max_relative"):
        return {m.key: compare(model, record, upto=m.upto)[m.type]}
    if m.type == "lead":
        return {m.key: front_lead(model, record, upto=np.inf if m.upto is None else m.upto)}
    if m.type == "window_rms":
        return {m.key: window_rms(model, record, window=m.window, step=m.step)}
    delays = m.delays[0] + m.step * np.arange(int(np.floor((m.delays[1] - m.delays[0]) / m.step + 1e-9)) + 1)
    d, err = best_delay(model, record, np.round(delays, 12), upto=np.inf if m.upto is None else m.upto)
    return {m.key: d, "delayed_max_relative": err}


def measure_values(m, model, sensor, records):
    """{suffix: (value, kind)} of one measure (sph.scene.measure_outputs): ``model`` the
    raw model series, ``sensor`` the model as its sensor reads it, ``records`` the data
    series (one, or a band). Kind: "once" the model's own, "clock" a record's or a lead
    (each end of an offset range), "error" (each end and the best over the range)."""
    if m.type == "noise":
        return {m.key: (high_pass_rms(*model, width=m.width), "once")}
    if m.type in ("rms", "max_relative", "lead", "window_rms", "best_delay"):
        kinds = {"lead": "clock", "best_delay": "clock"}
        return {k: (v, kinds.get(m.type, "error")) for k, v in _at_points(m, sensor, records[0]).items()}
    if m.type == "peak":
        pairs = [("", 1, False), ("_time", 0, False)]
        values = [_peak(m, s) for s in (sensor, *records)]
    elif m.type == "mean":
        pairs = [("", None, True)]
        values = [_level(m, s) for s in (sensor, *records)]
    else:
        pairs = [("", None, False)]
        values = [_event(m, s) for s in (sensor, *records)]
    out = {}
    for suffix, index, relative in pairs:
        mine, *theirs = (v if index is None else v[index] for v in values)
        key = f"{m.key}{suffix}"
        out[key] = (mine, "once")
        if len(theirs) > 1:
            out[f"{key}_error"] = (range_distance(mine, theirs), "once")
            out[f"{key}_references"] = ((float(min(theirs)), float(max(theirs))), "band")
            continue
        record = theirs[0]
        out[f"{key}_record"] = (record, "clock")
        if m.type == "arrival":
            out[f"{key}_lead"] = (record - mine, "clock")
        error = abs(mine / record - 1.0) if relative else abs(mine - record)
        out[f"{key}_error"] = (error, "error")
    return out


def _comparison_values(scene, c, probes):
    """{t0: {key: (value, kind)}} of a comparison's measures at each offset t0 of its
    clock (the ends and the grid of a range), and the (ends, grid)."""
    model = model_series(scene, c, probes)
    sensor = moving_average(*model, c.sensor) if c.sensor > 0.0 else model
    if len(c.data) > 1:
        records = [data_series(scene, c, d, d.time_offset) for d in c.data]
        values = {}
        for m in c.measures:
            values.update({f"{c.name}_{k}": v for k, v in measure_values(m, model, sensor, records).items()})
        return {0.0: values}, (0.0,), (0.0,)
    ends, grid = clock_offsets(c.data[0].time_offset, step=CLOCK_STEP)
    at = {}
    for t0 in dict.fromkeys((*ends, *grid)):
        record = [data_series(scene, c, c.data[0], t0)]
        at[t0] = {}
        for m in c.measures:
            at[t0].update({f"{c.name}_{k}": v for k, v in measure_values(m, model, sensor, record).items()})
    return at, ends, grid


#: the SI unit of each probe type's columns
PROBE_UNITS = {"front": "m", "height": "m", "depth": "m", "pressure": "Pa", "wall_pressure": "Pa",
               "force": "N/m", "divergence": "1/s"}


def unit_label(value, si):
    """ "[unit]" of a comparison's time or value unit: its expression, or the number
    times the SI unit ``si``."""
    if isinstance(value, str):
        return f" [{value}]"
    return f" [{si}]" if value == 1.0 else f" [{value:g} {si}]"


def probe_unit(scene, column):
    """The SI unit of a probes.csv column (N m/m for a force probe's moment)."""
    for p in scene.probes:
        if column in probe_columns(p):
            return "N m/m" if column.endswith("_mz") and p.type == "force" else PROBE_UNITS[p.type]
    return ""


def _measure_label(c, m, si):
    """The rows' labels of one measure: [(label, the key of the row's value)]; ``si``
    the probe's SI unit."""
    t, v = unit_label(c.time_unit, "s"), unit_label(c.value_unit, si)
    upto = "" if m.upto is None else f" up to {m.upto:g}"
    window = "" if m.window is None else f"[{m.window[0]:g}, {m.window[1]:g}]"
    n, k = c.name, m.key
    if m.type == "rms":
        return [(f"{n} RMS{upto}{v}", k)]
    if m.type == "max_relative":
        return [(f"{n} largest relative error{upto}", k)]
    if m.type == "lead":
        return [(f"{n} smallest relative lead{upto}", k)]
    if m.type == "window_rms":
        return [(f"{n} RMS over {window}{v}", k)]
    if m.type == "best_delay":
        return [(f"{n} best start delay{upto}{t}", k), (f"{n} after the delay, largest relative error",
                                                        "delayed_max_relative")]
    if m.type == "noise":
        return [(f"{n} noise (width {m.width:g}){v}", k)]
    if m.type == "mean":
        return [(f"{n} {k}: mean over {window}{v}" + ("" if len(c.data) > 1 else ", relative"), k)]
    if m.type == "peak":
        start = "" if m.from_level is None else f" after > {m.from_level:g}"
        return [(f"{n} {k}: largest over {window}{start}{v}", k), (f"{n} {k} time{t}", f"{k}_time")]
    held = "" if not m.hold else f", held {m.hold:g}"
    over = "" if m.baseline is None else f" over its mean on [{m.baseline[0]:g}, {m.baseline[1]:g}]"
    after = "" if m.after is None else f" after {m.after:g}"
    return [(f"{n} {k}: > {m.level:g}{over}{held}{after}{t}", k)]


def _comparison_rows(c, at, ends, errors, si):
    ranged = len(ends) > 1
    band = len(c.data) > 1
    rows = []
    for m in c.measures:
        for label, suffix in _measure_label(c, m, si):
            key = f"{c.name}_{suffix}"
            kind = at[ends[0]][key][1]
            if m.type == "noise":
                rows.append(_row(label, model=errors[key]))
                continue
            if f"{key}_error" not in at[ends[0]]:  # a measure read at the record's points
                rows.append(_row(label, error=[at[t0][key][0] for t0 in ends],
                                 best=errors[key] if ranged and kind == "error" else None))
                continue
            error = [at[t0][f"{key}_error"][0] for t0 in ends]
            if band:
                rows.append(_row(label, errors[key], error=error, references=list(at[ends[0]][f"{key}_references"][0])))
                continue
            records = [at[t0][f"{key}_record"][0] for t0 in ends]
            rows.append(_row(label, errors[key], records, error, best=errors[f"{key}_error"] if ranged else None))
    return rows


def scene_comparison(scene, probes):
    """A run's probes (:func:`read_probes`) against the scene's [[validation]]
    comparisons: {"errors": the flat measures (:func:`scene_errors`), "tables": one per
    run of consecutive comparisons with the same label and time offsets, each
    {"title", "clock_offset_s" (the ends of the offset range, or its one value, in a
    list), "rows"}, "legend"}. Each row {"measure", "model", "record" and "error" (one
    value per end of the clock, or None), "best" (the smallest error over a range, or
    None), "references" ((smallest, largest) of a band, or None)}. A comparison whose
    probe is not in ``probes`` is left out; None when none is left. Raises
    FileNotFoundError when a data file is missing."""
    present = [c for c in scene.validation if c.probe in probes.dtype.names]
    if not present:
        return None
    errors, tables = {}, []
    for c in present:
        at, ends, grid = _comparison_values(scene, c, probes)
        kinds = {key: kind for key, (_, kind) in at[ends[0]].items() if kind != "band"}
        flat = over_the_clock({t0: {k: v for k, (v, _) in values.items()} for t0, values in at.items()},
                              kinds, ends, grid)
        errors.update(flat)
        rows = _comparison_rows(c, at, ends, flat, probe_unit(scene, c.probe))
        offsets = list(ends) if isinstance(c.clock, tuple) or c.clock else None
        label = c.label or ", ".join(d.file for d in c.data)
        if tables and tables[-1]["label"] == label and tables[-1]["clock_offset_s"] == offsets:
            tables[-1]["rows"] += rows
            continue
        tables.append({"label": label, "clock_offset_s": offsets, "rows": rows})
    for table in tables:
        table["title"] = f"against {table.pop('label')}"
        if table["clock_offset_s"]:
            table["title"] += (f", the data's time offset {' and '.join(f'{t0:g}' for t0 in table['clock_offset_s'])}"
                               " s")
    return {"errors": errors, "tables": tables, "legend": COMPARISON_LEGEND}


def scene_errors(scene, probes):
    """Flat {key: value} of a run's probes (:func:`read_probes`) against the scene's
    [[validation]] comparisons whose probes are in ``probes`` ({} when none is). Each measure writes NAME_SUFFIX (sph.scene.measure_outputs; NAME the
    comparison's name, by default its probe). With a time-offset range [a, b], each
    measure that depends on the offset also at both ends, ``key@a`` and ``key@b``
    (:func:`clock_key`), and each error under its own key the smallest over the range,
    sampled every CLOCK_STEP (:func:`over_the_clock`). Raises FileNotFoundError when a
    data file is missing."""
    comparison = scene_comparison(scene, probes)
    return comparison["errors"] if comparison else {}


def _cell(value, width=13):
    if value is None:
        return " " * width
    if isinstance(value, str):
        return f"{value:>{width}}"
    return f"{value:>{width}.3f}" if np.isfinite(value) else f"{'-':>{width}}"


def _format_table(table):
    rows = table["rows"]
    ends = table["clock_offset_s"] or [None]
    ranged = len(ends) > 1
    at = [f"@{t0:g}" if ranged else "" for t0 in ends]
    with_model = any(r["model"] is not None for r in rows)
    with_record = any(r["record"] is not None or r["references"] is not None for r in rows)
    width = max(len(r["measure"]) for r in rows) + 2
    head = ([_cell("model")] if with_model else []) + ([_cell("record" + a) for a in at] if with_record else [])
    head += [_cell("error" + a) for a in at] + ([_cell("best")] if ranged else [])
    lines = [f"{table['title']}:", f"{'measure':<{width}}" + "".join(head)]
    for r in rows:
        if r["references"] is not None:
            record = [f"{r['references'][0]:.2f}-{r['references'][1]:.2f}"] * len(ends)
        else:
            record = r["record"] or [None] * len(ends)
        cells = [_cell(r["model"])] if with_model else []
        cells += [_cell(x) for x in record] if with_record else []
        cells += [_cell(x) for x in (r["error"] or [None] * len(ends))] + ([_cell(r["best"])] if ranged else [])
        lines.append((f"{r['measure']:<{width}}" + "".join(cells)).rstrip())
    return lines


def format_comparison(comparison):
    """The lines of :func:`scene_comparison`'s tables: per table its title, then per
    row the measure, the model's value, the record at each end of the time offset (a
    band's range of references), the error at each end and, for a range, the best over
    it ("-": not measured, e.g. a run too short for the measure's window); the model
    and record columns only where a row has them; then the legend."""
    lines = []
    for table in comparison["tables"]:
        lines += _format_table(table)
    return lines + [comparison["legend"]]
