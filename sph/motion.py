"""Prescribed rigid motions of the tank or of a wall body (a scene's ``motion`` tables).

A motion moves a body from its scene position by a displacement d(t) and a rotation
theta(t) (counter-clockwise) about a pivot p: a point x of the body is at

    X(t) = p + d(t) + R(theta(t)) (x - p),

with velocity V = d' + theta' k x R (x - p) and acceleration
A = d'' + theta'' k x R (x - p) - theta'^2 R (x - p) (k the unit vector out of the plane).

Motion types (sph.scene.Motion):

``harmonic``
    d = r(t) a sin(2 pi t / T + phi), theta = r(t) theta_a sin(2 pi t / T + phi), with
    r(t) = s^3 (10 - 15 s + 6 s^2), s = t / (ramp T) clipped to [0, 1]: a start from
    rest with continuous acceleration (ramp = 0: r = 1).
``velocity``
    d' = v q(t): q rises from 0 at ``start`` to 1 at ``start + ramp`` and falls back to 0
    from ``stop - ramp`` to ``stop`` along the same smooth step, d its integral.
``table``
    d and theta from a file's rows (t, x, y, angle in degrees), a cubic spline through
    them (C2; "not-a-knot": exact for a motion cubic in t), held at the first row before
    it and at the last after it (a table that does not start and end at rest jumps in
    velocity there).

:class:`Kinematics` holds a motion's state at one time; :func:`kinematics` evaluates
it; :func:`frame_acceleration` is the tank frame's apparent acceleration.
"""
import os
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

TABLE_COLUMNS = ("t [s]", "x [m]", "y [m]", "angle [deg]")


@dataclass(frozen=True)
class Kinematics:
    """A rigid motion at one time: displacement d (m), its velocity and acceleration,
    the angle theta (rad), its rate omega and its acceleration alpha, about ``pivot``."""

    d: np.ndarray
    v: np.ndarray
    a: np.ndarray
    theta: float
    omega: float
    alpha: float
    pivot: np.ndarray

    def position(self, x):
        """(N, 2) positions of body points ``x`` (their scene positions) at this time."""
        return self.pivot + self.d + (np.asarray(x, dtype=float) - self.pivot) @ rotation(self.theta).T

    def to_scene(self, X):
        """(N, 2) the scene positions of the body points now at ``X``: the inverse of
        :meth:`position`."""
        return self.pivot + (np.asarray(X, dtype=float) - self.pivot - self.d) @ rotation(self.theta)

    def velocity(self, x):
        """(N, 2) velocities of body points ``x`` (scene positions)."""
        r = (np.asarray(x, dtype=float) - self.pivot) @ rotation(self.theta).T
        return self.v + self.omega * np.column_stack([-r[:, 1], r[:, 0]])

    def acceleration(self, x):
        """(N, 2) accelerations of body points ``x`` (scene positions)."""
        r = (np.asarray(x, dtype=float) - self.pivot) @ rotation(self.theta).T
        return self.a + self.alpha * np.column_stack([-r[:, 1], r[:, 0]]) - self.omega**2 * r


def rotation(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def smooth_step(s):
    """(q, dq/ds, d2q/ds2) of q = s^3 (10 - 15 s + 6 s^2) on s clipped to [0, 1]: 0 and 1
    at the ends with zero slope and curvature there."""
    s = float(np.clip(s, 0.0, 1.0))
    return (s**3 * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) ** 2,
            60.0 * s * (1.0 - s) * (1.0 - 2.0 * s))


def _step_integral(s):
    """The integral of smooth_step's q from 0 to s (s in [0, 1])."""
    s = float(np.clip(s, 0.0, 1.0))
    return 2.5 * s**4 - 3.0 * s**5 + s**6


def kinematics(motion, t):
    """The :class:`Kinematics` of a scene's Motion at time ``t`` (s)."""
    pivot = np.zeros(2) if motion.pivot is None else np.asarray(motion.pivot, dtype=float)
    if motion.type == "harmonic":
        return _harmonic(motion, t, pivot)
    if motion.type == "velocity":
        return _velocity(motion, t, pivot)
    return _table(motion, t, pivot)


def _harmonic(m, t, pivot):
    w = 2.0 * np.pi / m.period
    phase = w * t + np.radians(m.phase)
    s, c = np.sin(phase), np.cos(phase)
    if m.ramp > 0.0:
        q, dq, ddq = smooth_step(t / (m.ramp * m.period))
        span = m.ramp * m.period
        dq, ddq = dq / span, ddq / span**2
    else:
        q, dq, ddq = 1.0, 0.0, 0.0
    f, df, ddf = q * s, dq * s + q * w * c, ddq * s + 2.0 * dq * w * c - q * w * w * s
    amp, ang = np.asarray(m.amplitude, dtype=float), np.radians(m.angle_amplitude)
    return Kinematics(amp * f, amp * df, amp * ddf, ang * f, ang * df, ang * ddf, pivot)


def _velocity(m, t, pivot):
    v = np.asarray(m.velocity, dtype=float)
    up, down = m.start, m.stop - m.ramp
    q_up, dq_up, _ = smooth_step((t - up) / m.ramp)
    q_down, dq_down, _ = smooth_step((t - down) / m.ramp)
    q = q_up - q_down
    dq = (dq_up - dq_down) / m.ramp
    # the integrals of the two steps (each 1 after its ramp)
    travelled = (m.ramp * _step_integral((t - up) / m.ramp) + max(0.0, t - up - m.ramp)
                 - m.ramp * _step_integral((t - down) / m.ramp) - max(0.0, t - m.stop))
    return Kinematics(v * travelled, v * q, v * dq, 0.0, 0.0, 0.0, pivot)


def table_spline(path):
    """(first time, last time, the cubic spline through a motion table's rows: x, y
    and the angle in rad), read again when the file changes."""
    return _table_spline(str(path), os.stat(path).st_mtime_ns)


@lru_cache(maxsize=16)
def _table_spline(path, mtime):
    from scipy.interpolate import CubicSpline

    rows = read_table(path)
    values = np.column_stack([rows[:, 1], rows[:, 2], np.radians(rows[:, 3])])
    return rows[0, 0], rows[-1, 0], CubicSpline(rows[:, 0], values, bc_type="not-a-knot")


def read_table(path):
    """A motion table's rows (n, 4): comma-separated t, x, y, angle, after any header
    lines (lines that do not start with a number)."""
    rows = []
    with open(path) as f:
        for line in f:
            text = line.strip()
            if not text or not (text[0].isdigit() or text[0] in "+-."):
                if rows:
                    raise ValueError(f"line {len(rows) + 1}: {text[:40]!r} after the first row of numbers")
                continue
            fields = [x.strip() for x in text.split(",")]
            if len(fields) != 4:
                raise ValueError(f"a row has {len(fields)} columns, expected 4 ({', '.join(TABLE_COLUMNS)}): "
                                 f"{text[:60]!r}")
            rows.append([float(x) for x in fields])
    return np.asarray(rows, dtype=float).reshape(-1, 4)


def _table(m, t, pivot):
    t0, t1, spline = table_spline(m.file)
    tc = min(max(t, t0), t1)
    held = tc != t
    value, rate, curvature = spline(tc), spline(tc, 1), spline(tc, 2)
    if held:
        rate, curvature = np.zeros(3), np.zeros(3)
    return Kinematics(value[:2], rate[:2], curvature[:2], float(value[2]), float(rate[2]), float(curvature[2]),
                      pivot)


def frame_acceleration(k, gravity, x, u):
    """(N, 2) gravity plus the apparent accelerations in the frame of a tank moving as
    ``k`` (:class:`Kinematics`), at tank-frame positions ``x`` with tank-frame
    velocities ``u``: R(-theta)(g - d'') - alpha k x r + omega^2 r - 2 omega k x u,
    r = x - pivot."""
    back = rotation(-k.theta)
    uniform = back @ (np.asarray(gravity, dtype=float) - k.a)
    r = np.asarray(x, dtype=float) - k.pivot
    perp_r = np.column_stack([-r[:, 1], r[:, 0]])
    perp_u = np.column_stack([-u[:, 1], u[:, 0]])
    return uniform - k.alpha * perp_r + k.omega**2 * r - 2.0 * k.omega * perp_u


def largest_frame_gravity(motion, gravity, span, end_time, samples=2001):
    """The largest |g| in the frame of a tank moving as ``motion`` over [0, end_time]:
    |R(-theta)(g - d'')| plus its rotation's apparent accelerations at ``span`` from the
    pivot, (|theta''| + theta'^2) span, sampled at ``samples`` times (m/s^2)."""
    g = np.asarray(gravity, dtype=float)
    largest = 0.0
    for t in np.linspace(0.0, end_time, samples):
        k = kinematics(motion, t)
        largest = max(largest, float(np.linalg.norm(rotation(-k.theta) @ (g - k.a)))
                      + (abs(k.alpha) + k.omega**2) * span)
    return largest


def extremes(motion, points, end_time, samples=2001):
    """(largest speed, largest acceleration) of the body points ``points`` over
    [0, end_time], sampled at ``samples`` times (m/s, m/s^2)."""
    speed = accel = 0.0
    for t in np.linspace(0.0, end_time, samples):
        k = kinematics(motion, t)
        speed = max(speed, float(np.max(np.hypot(*k.velocity(points).T))))
        accel = max(accel, float(np.max(np.hypot(*k.acceleration(points).T))))
    return speed, accel
