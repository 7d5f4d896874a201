"""Tests of sph/scene.py: TOML scene files -> validated frozen dataclasses."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import pickle
import tempfile
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sph.scene import (
    Comparison,
    DataSeries,
    Measure,
    Probe,
    Relaxation,
    Scene,
    SceneError,
    Water,
    apply_overrides,
    load_scene,
    parse_scene,
)

# The contract's example scene, verbatim.
CONTRACT_TOML = """\
name = "zhou_1999"
description = "Dam break against a vertical wall (Zhou et al. 1999)"
[fluid]
density = 1000.0              # kg/m^3
viscosity = 1.0e-6            # kinematic, m^2/s  (>= 0)
gravity = [0.0, -9.81]        # m/s^2
[tank]                        # rectangle with its lower-left inner corner at (0, 0)
length = 3.22                 # m
height = 1.0                  # m, height of the side walls
lid = false                   # true closes the top with a wall
lid_velocity = 0.0            # m/s along +x, for cavity flows
[[water]]                     # one table per rectangle; at least one
x = [0.0, 1.2]
y = [0.0, 0.6]
[numerics]
dx = 0.01
h_over_dx = 2.5
scheme = "implicit"           # "implicit" | "explicit"
operators = "consistent"      # "consistent" | "standard"
weight = "paper"              # "paper" | "fm11"
courant = 0.12
end_time = 2.0
tolerance = 1.0e-3            # implicit loop: max|p(k+1) - p(k)| / (rho g H)
max_iterations = 50
relaxation = { pressure = 0.3, velocity = 0.4, position = 0.4 }
[physics]
artificial_viscosity = 0.2    # c_a; 0 = off
turbulence = "none"           # "none" | "sps"
shifting = 0.08               # beta; 0 = off
[output]
interval = 0.02
[[probes]]
type = "front"                # x of the fluid particle farthest from the back wall
name = "front"
[[probes]]
type = "height"               # needs x
name = "H1"
x = 2.725
[[probes]]
type = "wall_pressure"
name = "P"
wall = "right"
range = [0.115, 0.205]
"""

# Every key of the schema, with values different from the defaults.
FULL_TOML = """\
name = "full"
description = "every key set"
[fluid]
density = 998
viscosity = 2.0e-6
gravity = [0.5, -9.0]
[tank]
length = 2.0
height = 1.5
lid = true
lid_velocity = 1.25
[[water]]
x = [0.0, 0.5]
y = [0.0, 0.4]
[[water]]
x = [0.5, 2.0]
y = [0.0, 0.1]
[numerics]
dx = 0.02
h_over_dx = 3.0
scheme = "explicit"
operators = "standard"
weight = "fm11"
kernel = "wendland"
courant = 0.07
end_time = 1.5
tolerance = 2.0e-3
max_iterations = 30
relaxation = { pressure = 0.5, velocity = 0.6, position = 0.7 }
startup_length = 0.3
max_dt = 1.0e-3
min_dt = 1.0e-7
threads = 2
[physics]
artificial_viscosity = 0.1
turbulence = "sps"
shifting = 0.05
smagorinsky = 0.12
blending = 0.09
wall_guard = false
[surface]
kernel_sum = 0.7
lopsided = 0.3
b2_norm = 12.0
b1_det = 1.0e-5
[output]
interval = 0.01
checkpoint_steps = 100
checkpoint_seconds = 60
frames = [0.59, 0.28, 0.34, 0.46]
[[probes]]
type = "front"
name = "front"
[[probes]]
type = "height"
name = "H1"
x = 1.5
[[probes]]
type = "pressure"
name = "p0"
x = 0.25
y = 0.05
[[probes]]
type = "wall_pressure"
name = "P"
wall = "bottom"
range = [0.0, 0.5]
[[probes]]
type = "divergence"
name = "div"
[[probes]]
type = "height"
name = "H2"
x = 1.0
[[validation]]
probe = "P"
data = {file = "zhou_1999/wall_pressure_z0.16m.csv", time_offset = 3.42}
time_unit = "sqrt(H/g)"
value_unit = "rho*g*H"
measures = [{type = "arrival", key = "rise", level = 0.25}]
"""

MINIMAL = {
    "name": "mini",
    "fluid": {"density": 1000.0},
    "tank": {"length": 1.0, "height": 0.5},
    "water": [{"x": [0.0, 0.2], "y": [0.0, 0.1]}],
    "numerics": {"dx": 0.01, "end_time": 0.5},
}


def contract_raw() -> dict:
    return tomllib.loads(CONTRACT_TOML)


def full_raw() -> dict:
    return tomllib.loads(FULL_TOML)


# --------------------------------------------------------------------------- #
# Valid scenes
# --------------------------------------------------------------------------- #


def test_contract_example_parses():
    s = parse_scene(contract_raw())
    assert s.name == "zhou_1999"
    assert s.description.startswith("Dam break")
    assert s.fluid.density == 1000.0 and s.fluid.viscosity == 1.0e-6
    assert s.fluid.gravity == (0.0, -9.81)
    assert (s.tank.length, s.tank.height, s.tank.lid, s.tank.lid_velocity) == (3.22, 1.0, False, 0.0)
    assert s.water == (Water((0.0, 1.2), (0.0, 0.6)),)
    n = s.numerics
    assert (n.dx, n.h_over_dx, n.scheme, n.operators, n.weight) == (0.01, 2.5, "implicit", "consistent", "paper")
    assert (n.courant, n.end_time, n.tolerance, n.max_iterations) == (0.12, 2.0, 1e-3, 50)
    assert n.relaxation == Relaxation(pressure=0.3, velocity=0.4, position=0.4)
    assert n.h == pytest.approx(0.025)
    assert (s.physics.artificial_viscosity, s.physics.turbulence, s.physics.shifting) == (0.2, "none", 0.08)
    assert s.output.interval == 0.02
    assert s.probes == (
        Probe("front", "front"),
        Probe("height", "H1", x=2.725),
        Probe("wall_pressure", "P", wall="right", range=(0.115, 0.205)),
    )
    assert s.validation == ()
    assert s.water_height == 0.6
    assert s.pressure_scale == pytest.approx(1000.0 * 9.81 * 0.6)
    assert s.startup_length == 0.6


def test_full_scene_every_field():
    s = parse_scene(full_raw())
    assert s.name == "full" and s.description == "every key set"
    assert s.fluid.density == 998.0 and isinstance(s.fluid.density, float)
    assert s.fluid.viscosity == 2.0e-6
    assert s.fluid.gravity == (0.5, -9.0)
    assert s.tank.length == 2.0 and s.tank.height == 1.5
    assert s.tank.lid is True and s.tank.lid_velocity == 1.25
    assert s.water == (Water((0.0, 0.5), (0.0, 0.4)), Water((0.5, 2.0), (0.0, 0.1)))
    n = s.numerics
    assert n.dx == 0.02 and n.h_over_dx == 3.0 and n.h == pytest.approx(0.06)
    assert (n.scheme, n.operators, n.weight, n.kernel) == ("explicit", "standard", "fm11", "wendland")
    assert (n.courant, n.end_time, n.tolerance, n.max_iterations) == (0.07, 1.5, 2.0e-3, 30)
    assert n.relaxation == Relaxation(pressure=0.5, velocity=0.6, position=0.7)
    assert (n.startup_length, n.max_dt, n.min_dt, n.threads) == (0.3, 1.0e-3, 1.0e-7, 2)
    p = s.physics
    assert (p.artificial_viscosity, p.turbulence, p.shifting) == (0.1, "sps", 0.05)
    assert (p.smagorinsky, p.blending, p.wall_guard) == (0.12, 0.09, False)
    assert (s.surface.kernel_sum, s.surface.lopsided, s.surface.b2_norm, s.surface.b1_det) == (0.7, 0.3, 12.0, 1.0e-5)
    o = s.output
    assert (o.interval, o.checkpoint_steps, o.checkpoint_seconds) == (0.01, 100, 60.0)
    assert isinstance(o.checkpoint_seconds, float)
    assert o.frames == (0.28, 0.34, 0.46, 0.59)
    assert s.probes == (
        Probe("front", "front"),
        Probe("height", "H1", x=1.5),
        Probe("pressure", "p0", x=0.25, y=0.05),
        Probe("wall_pressure", "P", wall="bottom", range=(0.0, 0.5)),
        Probe("divergence", "div"),
        Probe("height", "H2", x=1.0),
    )
    assert s.validation == (Comparison(
        probe="P", name="P", data=(DataSeries(file="zhou_1999/wall_pressure_z0.16m.csv", time_offset=3.42),),
        time_unit="sqrt(H/g)", value_unit="rho*g*H", measures=(Measure(type="arrival", key="rise", level=0.25,
                                                                       hold=0.0),)),)
    assert s.water_height == 0.4
    assert s.startup_length == 0.3
    assert s.pressure_scale == pytest.approx(998.0 * math.hypot(0.5, -9.0) * 0.4)


def test_minimal_scene_defaults():
    s = parse_scene(copy.deepcopy(MINIMAL))
    assert s.description == ""
    assert s.fluid.viscosity == 1.0e-6 and s.fluid.gravity == (0.0, -9.81)
    assert s.tank.lid is False and s.tank.lid_velocity == 0.0
    n = s.numerics
    assert n.h_over_dx == 2.5
    assert (n.scheme, n.operators, n.weight, n.kernel) == ("implicit", "consistent", "paper", "quadratic")
    assert n.courant == 0.25 and n.tolerance == 1e-3 and n.max_iterations == 50
    assert n.relaxation == Relaxation(pressure=0.3, velocity=0.4, position=0.4)
    assert n.startup_length is None and n.max_dt is None and n.min_dt == 1e-8 and n.threads == 0
    assert n.neighbour_skin == 1.0 and n.solver_tolerance == pytest.approx(1e-6)
    p = s.physics
    assert (p.artificial_viscosity, p.turbulence, p.shifting) == (0.2, "none", 0.08)
    assert (p.smagorinsky, p.blending, p.wall_guard) == (0.10, 0.08, True)
    assert (s.surface.kernel_sum, s.surface.lopsided, s.surface.b2_norm, s.surface.b1_det) == (0.80, 0.25, 14.0, 1e-6)
    assert s.output.interval == pytest.approx(0.5 / 100)
    assert (s.output.checkpoint_steps, s.output.checkpoint_seconds, s.output.frames) == (500, 600.0, ())
    assert s.probes == () and s.validation == ()
    assert s.startup_length == s.water_height == 0.1


def test_explicit_scheme_defaults():
    raw = apply_overrides(MINIMAL, ["numerics.scheme=explicit"])
    s = parse_scene(raw)
    assert s.numerics.courant == 0.1
    assert s.physics.shifting == 0.10
    assert s.numerics.neighbour_skin == 1.0  # (as implicit: test_minimal_scene_defaults)
    assert parse_scene(apply_overrides(raw, ["numerics.neighbour_skin=0.5"])).numerics.neighbour_skin == 0.5


def test_partial_relaxation_table_fills_defaults():
    s = parse_scene(apply_overrides(MINIMAL, ["numerics.relaxation.pressure=0.2"]))
    assert s.numerics.relaxation == Relaxation(pressure=0.2, velocity=0.4, position=0.4)


def test_probe_name_defaults_to_type():
    raw = apply_overrides(MINIMAL, ['probes=[{type = "divergence"}]'])
    assert parse_scene(raw).probes == (Probe("divergence", "divergence"),)


def test_scene_is_frozen_and_hashable():
    s = parse_scene(full_raw())
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.name = "x"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.numerics.dx = 1.0  # type: ignore[misc]
    hash(s)


def test_pressure_scale_without_gravity():
    raw = apply_overrides(MINIMAL, ["fluid.gravity=[0, 0]", "tank.lid=true", "tank.lid_velocity=2.0"])
    assert parse_scene(raw).pressure_scale == pytest.approx(1000.0 * 4.0)
    raw = apply_overrides(MINIMAL, ["fluid.gravity=[0, 0]"])
    assert parse_scene(raw).pressure_scale > 0


@pytest.mark.parametrize(
    "overrides",
    [
        ["numerics.h_over_dx=1.2"],
        ["numerics.h_over_dx=5.0"],
        ["numerics.courant=2.0"],
        ["physics.shifting=0.5"],
        ["physics.shifting=0"],
        ["physics.artificial_viscosity=0"],
        ["fluid.viscosity=0"],
        ["numerics.relaxation={pressure=1.0, velocity=1, position=1.0}"],
        ["numerics.max_iterations=1"],
        ["tank.lid=true", "tank.lid_velocity=-1.0"],
        ["water[0].x=[0.0, 0.04]", "water[0].y=[0.0, 0.04]"],  # exactly 4 dx
        ["water[0].x=[0.0, 1.0000000000000002]"],  # on the wall up to rounding
        ["water[0].y=[-1e-17, 0.5]"],
        ["water[1]={x=[0.2, 1.0], y=[0.0, 0.05]}"],  # touching, not overlapping
        ["water[1]={x=[0.0, 0.2], y=[0.1, 0.2]}"],  # stacked
        ['probes=[{type="wall_pressure", wall="bottom", range=[0, 1.0]}]'],
        ['probes=[{type="wall_pressure", wall="left", range=[0, 0.5]}]'],
        ['probes=[{type="pressure", x=0, y=0}, {type="pressure", name="q", x=1.0, y=0.5}]'],
        ['probes=[{type="height", x=0.999}]'],
        ['probes=[{type="depth", x=0.025}, {type="depth", name="d", x=0.975}]'],  # h from each wall
        ["output.checkpoint_steps=0", "output.checkpoint_seconds=0"],
        ["output.frames=[0, 3.5]"],  # frames after end_time are allowed (ignored)
        ["numerics.max_dt=1e-8"],  # == min_dt
        ["numerics.threads=8"],
        ["fluid.density=1"],
        ["validation=[]"],
        ["description=\"\""],
    ],
)
def test_boundary_values_accepted(overrides):
    s = parse_scene(apply_overrides(MINIMAL, overrides))
    assert parse_scene(s.to_dict()) == s


def test_int_accepted_as_float_and_converted():
    s = parse_scene(apply_overrides(MINIMAL, ["fluid.density=1000", "numerics.end_time=2"]))
    assert type(s.fluid.density) is float and type(s.numerics.end_time) is float


# --------------------------------------------------------------------------- #
# Rejected scenes
# --------------------------------------------------------------------------- #


def _delete(raw: dict, path: str) -> dict:
    raw = copy.deepcopy(raw)
    node = raw
    parts = path.split(".")
    for p in parts[:-1]:
        if "[" in p:
            name, idx = p[:-1].split("[")
            node = node[name][int(idx)]
        else:
            node = node[p]
    del node[parts[-1]]
    return raw


# (id, overrides applied to the contract scene, expected key, extra text in message)
REJECTED = [
    # unknown keys
    ("unknown-top", ["colour=1"], "colour", "unknown key"),
    ("unknown-misplaced", ["dx=0.01"], "dx", "numerics.dx"),
    ("unknown-typo", ["numerics.shceme=implicit"], "numerics.shceme", "numerics.scheme"),
    ("unknown-nested", ["numerics.relaxation.presure=0.3"], "numerics.relaxation.presure", "pressure"),
    ("unknown-water", ["water[0].z=1"], "water[0].z", "unknown key"),
    ("unknown-probe", ["probes[1].height=1"], "probes[1].height", "unknown key"),
    ("unknown-fluid", ["fluid.rho=1"], "fluid.rho", "unknown key"),
    ("unknown-tank", ["tank.width=1"], "tank.width", "unknown key"),
    ("unknown-physics", ["physics.sps=1"], "physics.sps", "unknown key"),
    ("unknown-surface", ["surface.kernelsum=1"], "surface.kernelsum", "kernel_sum"),
    ("unknown-output", ["output.every=1"], "output.every", "unknown key"),
    ("unknown-relaxation-top", ["relaxation.pressure=0.2"], "relaxation", "numerics.relaxation"),
    ("bad-wall-gradient", ["numerics.wall_gradient=cubic"], "numerics.wall_gradient", "'quadratic', 'linear'"),
    ("bad-wall-condition", ["numerics.wall_condition=slip"], "numerics.wall_condition", "'momentum', 'gravity'"),
    ("disorder-too-large", ["numerics.disorder=0.5"], "numerics.disorder", "[0, 0.45]"),
    ("disorder-negative", ["numerics.disorder=-0.1"], "numerics.disorder", "[0, 0.45]"),
    ("seed-negative", ["numerics.seed=-1"], "numerics.seed", "numerics.seed"),
    ("bad-preconditioner", ["numerics.preconditioner=cholesky"], "numerics.preconditioner", "'ilu'"),
    ("bad-surface-condition", ["surface.condition=neumann"], "surface.condition", "'extrapolated', 'dirichlet'"),
    ("bad-surface-distance", ["surface.distance=0"], "surface.distance", "surface.distance"),
    ("big-surface-distance", ["surface.distance=3"], "surface.distance", "surface.distance"),
    ("bad-contact-fraction", ["surface.contact_fraction=1.5"], "surface.contact_fraction", "surface.contact_fraction"),
    # wrong types
    ("type-string-number", ['fluid.density="1000"'], "fluid.density", "number"),
    ("type-bool-number", ["fluid.density=true"], "fluid.density", "number"),
    ("type-list-number", ["numerics.dx=[0.01]"], "numerics.dx", "number"),
    ("type-nan", ["numerics.dx=nan"], "numerics.dx", "finite"),
    ("type-inf", ["numerics.end_time=inf"], "numerics.end_time", "finite"),
    ("type-float-int", ["numerics.max_iterations=50.0"], "numerics.max_iterations", "integer"),
    ("type-bool-int", ["numerics.max_iterations=true"], "numerics.max_iterations", "integer"),
    ("type-threads", ["numerics.threads=1.5"], "numerics.threads", "integer"),
    ("type-steps", ["output.checkpoint_steps=\"10\""], "output.checkpoint_steps", "integer"),
    ("type-lid", ["tank.lid=1"], "tank.lid", "boolean"),
    ("type-wall-guard", ['physics.wall_guard="yes"'], "physics.wall_guard", "boolean"),
    ("type-name", ["name=3"], "name", "string"),
    ("type-description", ["description=[1]"], "description", "string"),
    ("type-scheme", ["numerics.scheme=3"], "numerics.scheme", "'implicit', 'explicit'"),
    ("type-section", ["fluid=3"], "fluid", "table"),
    ("type-water-table", ["water={x=[0,1], y=[0,0.5]}"], "water", "array"),
    ("type-water-item", ["water[0]=3"], "water[0]", "table"),
    ("type-probes", ['probes={type="front"}'], "probes", "array"),
    ("type-probe-item", ["probes[0]=\"front\""], "probes[0]", "table"),
    ("type-relaxation", ["numerics.relaxation=0.3"], "numerics.relaxation", "table"),
    ("type-frames", ["output.frames=0.3"], "output.frames", "array"),
    ("type-frame-item", ['output.frames=[0.1, "a"]'], "output.frames[1]", "number"),
    ("type-validation", ["validation=3"], "validation", "table"),
    ("type-validation-date", ["validation[0].probe=1979-05-27"], "validation[0].probe", "date"),
    ("type-probe-x", ['probes[1].x="2.7"'], "probes[1].x", "number"),
    ("type-startup", ["numerics.startup_length=false"], "numerics.startup_length", "number"),
    # sizes and ranges
    ("dx-zero", ["numerics.dx=0"], "numerics.dx", "> 0"),
    ("dx-negative", ["numerics.dx=-0.01"], "numerics.dx", "> 0"),
    ("length-zero", ["tank.length=0"], "tank.length", "> 0"),
    ("height-negative", ["tank.height=-1"], "tank.height", "> 0"),
    ("density-zero", ["fluid.density=0"], "fluid.density", "> 0"),
    ("end-time-zero", ["numerics.end_time=0"], "numerics.end_time", "> 0"),
    ("interval-zero", ["output.interval=0"], "output.interval", "> 0"),
    ("courant-zero", ["numerics.courant=0"], "numerics.courant", "(0, 2]"),
    ("courant-big", ["numerics.courant=2.01"], "numerics.courant", "(0, 2]"),
    ("tolerance-zero", ["numerics.tolerance=0"], "numerics.tolerance", "> 0"),
    ("tolerance-negative", ["numerics.tolerance=-1e-3"], "numerics.tolerance", "> 0"),
    ("viscosity-negative", ["fluid.viscosity=-1e-6"], "fluid.viscosity", ">= 0"),
    ("ca-negative", ["physics.artificial_viscosity=-0.1"], "physics.artificial_viscosity", ">= 0"),
    ("shifting-negative", ["physics.shifting=-0.01"], "physics.shifting", "[0, 0.5]"),
    ("shifting-big", ["physics.shifting=0.51"], "physics.shifting", "[0, 0.5]"),
    ("smagorinsky-negative", ["physics.smagorinsky=-0.1"], "physics.smagorinsky", ">= 0"),
    ("blending-zero", ["physics.blending=0"], "physics.blending", "> 0"),
    ("relax-p-zero", ["numerics.relaxation.pressure=0"], "numerics.relaxation.pressure", "(0, 1]"),
    ("relax-u-big", ["numerics.relaxation.velocity=1.1"], "numerics.relaxation.velocity", "(0, 1]"),
    ("relax-r-negative", ["numerics.relaxation.position=-0.4"], "numerics.relaxation.position", "(0, 1]"),
    ("max-iterations-zero", ["numerics.max_iterations=0"], "numerics.max_iterations", ">= 1"),
    ("h-over-dx-small", ["numerics.h_over_dx=1.1"], "numerics.h_over_dx", "[1.2, 5]"),
    ("h-over-dx-big", ["numerics.h_over_dx=5.01"], "numerics.h_over_dx", "[1.2, 5]"),
    ("startup-zero", ["numerics.startup_length=0"], "numerics.startup_length", "> 0"),
    ("max-dt-zero", ["numerics.max_dt=0"], "numerics.max_dt", "> 0"),
    ("min-dt-zero", ["numerics.min_dt=0"], "numerics.min_dt", "> 0"),
    ("min-dt-above-max", ["numerics.max_dt=1e-9"], "numerics.min_dt", "numerics.max_dt"),
    ("threads-negative", ["numerics.threads=-1"], "numerics.threads", ">= 0"),
    ("skin-negative", ["numerics.neighbour_skin=-0.5"], "numerics.neighbour_skin", "[0, 5]"),
    ("skin-huge", ["numerics.neighbour_skin=100"], "numerics.neighbour_skin", "[0, 5]"),
    ("solver-tolerance-zero", ["numerics.solver_tolerance=0"], "numerics.solver_tolerance", "(0, 0.001]"),
    ("solver-tolerance-loose", ["numerics.solver_tolerance=0.01"], "numerics.solver_tolerance", "(0, 0.001]"),
    ("steps-negative", ["output.checkpoint_steps=-1"], "output.checkpoint_steps", ">= 0"),
    ("seconds-negative", ["output.checkpoint_seconds=-1"], "output.checkpoint_seconds", ">= 0"),
    ("frame-negative", ["output.frames=[0.28, -0.1]"], "output.frames[1]", ">= 0"),
    ("kernel-sum-zero", ["surface.kernel_sum=0"], "surface.kernel_sum", "> 0"),
    ("lopsided-zero", ["surface.lopsided=0"], "surface.lopsided", "> 0"),
    ("b2-negative", ["surface.b2_norm=-14"], "surface.b2_norm", "> 0"),
    ("b1-zero", ["surface.b1_det=0"], "surface.b1_det", "> 0"),
    # gravity
    ("gravity-one", ["fluid.gravity=[-9.81]"], "fluid.gravity", "exactly two"),
    ("gravity-three", ["fluid.gravity=[0, -9.81, 0]"], "fluid.gravity", "exactly two"),
    ("gravity-string", ["fluid.gravity=down"], "fluid.gravity", "two numbers"),
    ("gravity-bool", ["fluid.gravity=[true, -9.81]"], "fluid.gravity[0]", "number"),
    # water rectangles
    ("water-x-reversed", ["water[0].x=[1.2, 0.0]"], "water[0].x", "x0 < x1"),
    ("water-x-empty", ["water[0].x=[0.5, 0.5]"], "water[0].x", "x0 < x1"),
    ("water-y-reversed", ["water[0].y=[0.6, 0.0]"], "water[0].y", "y0 < y1"),
    ("water-x-short", ["water[0].x=[0.0]"], "water[0].x", "exactly two"),
    ("water-left", ["water[0].x=[-0.1, 1.2]"], "water[0].x", "tank.length"),
    ("water-right", ["water[0].x=[0.0, 3.3]"], "water[0].x", "tank.length"),
    ("water-below", ["water[0].y=[-0.01, 0.6]"], "water[0].y", "tank.height"),
    ("water-above", ["water[0].y=[0.0, 1.1]"], "water[0].y", "tank.height"),
    ("water-overlap", ["water[1]={x=[1.0, 2.0], y=[0.0, 0.1]}"], "water[1]", "water[0]"),
    ("water-inside", ["water[1]={x=[0.2, 0.4], y=[0.2, 0.4]}"], "water[1]", "overlaps"),
    ("water-few-dx", ["numerics.dx=0.2"], "numerics.dx", "water[0].y"),
    ("water-thin", ["water[1]={x=[1.2, 3.0], y=[0.0, 0.03]}"], "numerics.dx", "water[1].y"),
    ("water-narrow", ["water[1]={x=[1.2, 1.23], y=[0.0, 0.3]}"], "numerics.dx", "water[1].x"),
    ("water-empty", ["water=[]"], "water", "at least one"),
    # probes
    ("height-x-zero", ["probes[1].x=0"], "probes[1].x", "tank.length"),
    ("height-x-length", ["probes[1].x=3.22"], "probes[1].x", "tank.length"),
    ("height-x-outside", ["probes[1].x=-1"], "probes[1].x", "tank.length"),
    ("pressure-x-outside", ['probes[3]={type="pressure", name="p", x=-0.1, y=0.1}'], "probes[3].x", "tank.length"),
    ("pressure-y-outside", ['probes[3]={type="pressure", name="p", x=1.0, y=1.5}'], "probes[3].y", "tank.height"),
    ("pressure-needs-y", ['probes[3]={type="pressure", name="p", x=1.0}'], "probes[3].y", "missing"),
    ("height-needs-x", ['probes[3]={type="height", name="H2"}'], "probes[3].x", "missing"),
    ("depth-x-near-left-wall", ['probes[3]={type="depth", name="D", x=0.02}'], "probes[3].x", "h <= x <= tank.length - h"),
    ("depth-x-near-right-wall", ['probes[3]={type="depth", name="D", x=3.2}'], "probes[3].x", "h <= x <= tank.length - h"),
    ("depth-needs-x", ['probes[3]={type="depth", name="D"}'], "probes[3].x", "missing"),
    ("wall-needs-range", ['probes[3]={type="wall_pressure", name="Q", wall="left"}'], "probes[3].range", "missing"),
    ("wall-needs-wall", ['probes[3]={type="wall_pressure", name="Q", range=[0, 0.1]}'], "probes[3].wall", "missing"),
    ("wall-bad", ['probes[2].wall="top"'], "probes[2].wall", "'left', 'right', 'bottom'"),
    ("wall-range-reversed", ["probes[2].range=[0.205, 0.115]"], "probes[2].range", "a < b"),
    ("wall-range-negative", ["probes[2].range=[-0.1, 0.205]"], "probes[2].range", "right wall"),
    ("wall-range-side", ["probes[2].range=[0.5, 1.2]"], "probes[2].range", "tank.height"),
    ("wall-range-bottom", ['probes[2].wall="bottom"', "probes[2].range=[3.0, 3.3]"], "probes[2].range", "tank.length"),
    ("wall-range-type", ["probes[2].range=0.1"], "probes[2].range", "two numbers"),
    ("probe-type-bad", ['probes[0].type="velocity"'], "probes[0].type", "'front', 'height'"),
    ("probe-type-missing", ['probes[3]={name="q"}'], "probes[3].type", "missing"),
    ("probe-name-empty", ['probes[0].name=""'], "probes[0].name", "non-empty"),
    ("probe-name-blank", ['probes[0].name="  "'], "probes[0].name", "non-empty"),
    ("probe-name-time", ['probes[0].name="time"'], "probes[0].name", "time"),
    ("probe-name-Time", ['probes[0].name="Time"'], "probes[0].name", "time"),
    ("probe-name-comma", ['probes[0].name="a,b"'], "probes[0].name", "commas"),
    ("probe-name-quote", ["probes[0].name='a\"b'"], "probes[0].name", "quotes"),
    ("probe-name-newline", ['probes[0].name="a\\nb"'], "probes[0].name", "control"),
    ("probe-name-duplicate", ['probes[2].name="H1"'], "probes[2].name", "probes[1]"),
    ("probe-extra-key", ["probes[0].x=1.0"], "probes[0].x", "'front'"),
    ("probe-extra-wall", ['probes[1].wall="left"'], "probes[1].wall", "'height'"),
    # tank
    ("lid-velocity-no-lid", ["tank.lid_velocity=1.0"], "tank.lid_velocity", "tank.lid"),
    # choices
    ("scheme", ["numerics.scheme=implcit"], "numerics.scheme", "'implicit', 'explicit'"),
    ("operators", ["numerics.operators=consistant"], "numerics.operators", "'consistent', 'standard'"),
    ("weight", ["numerics.weight=FM11"], "numerics.weight", "'paper', 'fm11'"),
    ("kernel", ["numerics.kernel=cubic"], "numerics.kernel", "'quadratic', 'wendland'"),
    ("turbulence", ["physics.turbulence=les"], "physics.turbulence", "'none', 'sps'"),
    # name
    ("name-empty", ['name=""'], "name", "non-empty"),
    ("name-slash", ['name="a/b"'], "name", "path"),
]


@pytest.mark.parametrize("overrides,key,text", [c[1:] for c in REJECTED], ids=[c[0] for c in REJECTED])
def test_rejected(overrides, key, text):
    raw = apply_overrides(contract_raw(), overrides)
    with pytest.raises(SceneError) as info:
        parse_scene(raw)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.key == key
    assert str(err).startswith(f"{key}: ")
    assert text in str(err)


MISSING = [
    ("name", "name"),
    ("fluid.density", "fluid.density"),
    ("fluid", "fluid.density"),
    ("tank.length", "tank.length"),
    ("tank.height", "tank.height"),
    ("tank", "tank.length"),
    ("water", "water"),
    ("water[0].x", "water[0].x"),
    ("water[0].y", "water[0].y"),
    ("numerics.dx", "numerics.dx"),
    ("numerics.end_time", "numerics.end_time"),
    ("numerics", "numerics.dx"),
    ("probes[0].type", "probes[0].type"),
    ("probes[1].x", "probes[1].x"),
    ("probes[2].wall", "probes[2].wall"),
    ("probes[2].range", "probes[2].range"),
]


@pytest.mark.parametrize("path,key", MISSING)
def test_missing_required(path, key):
    with pytest.raises(SceneError) as info:
        parse_scene(_delete(contract_raw(), path))
    assert info.value.key == key
    assert str(info.value).startswith(f"{key}: ")


def test_exact_message_of_a_bad_choice():
    raw = apply_overrides(contract_raw(), ["numerics.scheme=implcit"])
    with pytest.raises(SceneError, match="numerics.scheme: 'implcit' is not one of 'implicit', 'explicit'"):
        parse_scene(raw)


def test_not_a_table():
    for bad in (None, 3, "scene", [contract_raw()]):
        with pytest.raises(SceneError):
            parse_scene(bad)  # type: ignore[arg-type]


def test_none_only_absent_for_optional_keys():
    raw = contract_raw()
    raw["numerics"]["max_dt"] = None
    raw["validation"] = None
    assert parse_scene(raw).numerics.max_dt is None
    raw["numerics"]["courant"] = None
    with pytest.raises(SceneError, match="numerics.courant"):
        parse_scene(raw)


def test_scene_error_pickles():
    err = SceneError("numerics.dx", "must be > 0, got 0", source="a.toml")
    back = pickle.loads(pickle.dumps(err))
    assert (back.key, back.problem, back.source, str(back)) == (err.key, err.problem, err.source, str(err))


# --------------------------------------------------------------------------- #
# Overrides
# --------------------------------------------------------------------------- #


def test_override_bare_and_quoted_string():
    a = apply_overrides(contract_raw(), ["numerics.scheme=explicit"])
    b = apply_overrides(contract_raw(), ['numerics.scheme="explicit"'])
    c = apply_overrides(contract_raw(), [" numerics.scheme = explicit "])
    assert a["numerics"]["scheme"] == b["numerics"]["scheme"] == c["numerics"]["scheme"] == "explicit"


def test_override_numbers_bools_lists_tables():
    raw = apply_overrides(contract_raw(), [
        "numerics.dx=0.005",
        "numerics.max_iterations=20",
        "tank.lid=true",
        "fluid.gravity=[0, -1.0]",
        "numerics.relaxation={pressure=0.2, velocity=0.3, position=0.3}",
        "output.frames=[0.28, 0.34]",
    ])
    assert raw["numerics"]["dx"] == 0.005 and raw["numerics"]["max_iterations"] == 20
    assert raw["tank"]["lid"] is True
    assert raw["fluid"]["gravity"] == [0, -1.0]
    assert raw["numerics"]["relaxation"] == {"pressure": 0.2, "velocity": 0.3, "position": 0.3}
    s = parse_scene(raw)
    assert s.numerics.dx == 0.005 and s.output.frames == (0.28, 0.34)


def test_override_nested_and_new_tables():
    raw = apply_overrides(contract_raw(), ["numerics.relaxation.pressure=0.2", "surface.b2_norm=20", "physics.turbulence=sps"])
    assert raw["numerics"]["relaxation"] == {"pressure": 0.2, "velocity": 0.4, "position": 0.4}
    assert raw["surface"] == {"b2_norm": 20}
    s = parse_scene(raw)
    assert s.numerics.relaxation.pressure == 0.2 and s.surface.b2_norm == 20.0 and s.physics.turbulence == "sps"


def test_override_array_indexing():
    raw = apply_overrides(contract_raw(), [
        "water[0].x=[0, 0.1]",
        "water[1].x=[2.0, 3.22]",
        "water[1].y=[0, 0.05]",
        "probes[1].x=2.228",
        'probes[3]={type="divergence", name="div"}',
        "probes[4].type=front",
        "probes[4].name=tip",
    ])
    s = parse_scene(raw)
    assert s.water == (Water((0.0, 0.1), (0.0, 0.6)), Water((2.0, 3.22), (0.0, 0.05)))
    assert s.probes[1].x == 2.228
    assert s.probes[3] == Probe("divergence", "div") and s.probes[4] == Probe("front", "tip")


def test_override_value_with_equals_sign_and_empty_value():
    raw = apply_overrides(contract_raw(), ["description=a=b", "name="])
    assert raw["description"] == "a=b" and raw["name"] == ""


def test_override_single_string_and_no_mutation():
    base = contract_raw()
    before = copy.deepcopy(base)
    raw = apply_overrides(base, "numerics.dx=0.02")
    assert raw["numerics"]["dx"] == 0.02
    assert base == before
    raw["fluid"]["gravity"].append(1)
    assert base == before


@pytest.mark.parametrize(
    "override,text",
    [
        ("numerics.dx", "numerics.dx"),
        ("numerics.dx 0.1", "numerics.dx 0.1"),
        ("=0.1", "=0.1"),
        ("  =0.1", "empty key"),
        ("numerics..dx=0.1", "numerics..dx"),
        (".dx=0.1", ".dx"),
        ("numerics.=0.1", "numerics."),
        ("water[x].x=1", "water[x].x"),
        ("water[0.x=1", "water[0.x"),
        ("water[5].x=[0, 1]", "index 5"),
        ("name.first=1", "name.first"),
        ("fluid[0]=1", "fluid[0]"),
        ("tank.length[0]=1", "tank.length[0]"),
    ],
)
def test_malformed_override(override, text):
    with pytest.raises(SceneError) as info:
        apply_overrides(contract_raw(), [override])
    assert text in str(info.value)


def test_override_not_a_string():
    with pytest.raises(SceneError):
        apply_overrides(contract_raw(), [3])  # type: ignore[list-item]


# --------------------------------------------------------------------------- #
# load_scene
# --------------------------------------------------------------------------- #


def test_load_scene_with_overrides(tmp_path):
    path = tmp_path / "zhou.toml"
    path.write_text(CONTRACT_TOML, encoding="utf-8")
    s = load_scene(path, overrides=("numerics.dx=0.005", "numerics.scheme=explicit"))
    assert s.numerics.dx == 0.005 and s.numerics.scheme == "explicit"
    assert s.numerics.courant == 0.12  # given in the file, so not the explicit default
    assert load_scene(str(path)) == parse_scene(contract_raw())


def test_load_scene_syntax_error_names_file_and_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\n[fluid]\ndensity = = 3\n', encoding="utf-8")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    msg = str(info.value)
    assert str(path) in msg and "line 3" in msg


def test_load_scene_errors_are_scene_errors(tmp_path):
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.toml")
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path)  # a directory
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(SceneError, match="UTF-8"):
        load_scene(path)
    path = tmp_path / "scheme.toml"
    path.write_text(CONTRACT_TOML.replace('"implicit"', '"implcit"'), encoding="utf-8")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert info.value.key == "numerics.scheme"
    assert str(info.value).startswith(f"{path}: numerics.scheme: ")
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path / "scheme.toml", ["numerics.scheme"])
    assert "malformed override" in str(info.value)


def test_load_scene_huge_integer(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text("name = " + "9" * 5000 + "\n", encoding="utf-8")
    with pytest.raises(SceneError):
        load_scene(path)


# --------------------------------------------------------------------------- #
# to_dict round trip
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("raw", [contract_raw(), full_raw(), MINIMAL], ids=["contract", "full", "minimal"])
def test_to_dict_round_trip(raw):
    s = parse_scene(copy.deepcopy(raw))
    d = s.to_dict()
    assert parse_scene(d) == s
    # plain data only: survives JSON (summary.json, checkpoints)
    assert parse_scene(json.loads(json.dumps(d))) == s
    # no None values, so it is TOML-representable too
    def walk(v):
        assert v is not None
        if isinstance(v, dict):
            for x in v.values():
                walk(x)
        elif isinstance(v, list):
            for x in v:
                walk(x)
        else:
            assert isinstance(v, (str, int, float, bool))
    walk(d)


def test_to_dict_is_a_copy():
    s = parse_scene(full_raw())
    d = s.to_dict()
    d["validation"][0]["probe"] = "changed"
    assert s.validation[0].probe == "P"


def test_to_dict_fills_defaults():
    d = parse_scene(copy.deepcopy(MINIMAL)).to_dict()
    assert d["numerics"]["courant"] == 0.25 and d["physics"]["shifting"] == 0.08
    assert d["output"]["interval"] == pytest.approx(0.005)
    assert "max_dt" not in d["numerics"] and d["validation"] == []


# --------------------------------------------------------------------------- #
# Property-based tests: nothing but SceneError, ever
# --------------------------------------------------------------------------- #

_KEY_NAMES = sorted({
    "name", "description", "fluid", "tank", "water", "numerics", "physics", "surface",
    "output", "probes", "validation", "density", "viscosity", "gravity", "length",
    "height", "lid", "lid_velocity", "x", "y", "dx", "h_over_dx", "scheme", "operators",
    "weight", "kernel", "courant", "end_time", "tolerance", "max_iterations",
    "relaxation", "pressure", "velocity", "position", "startup_length", "max_dt",
    "min_dt", "threads", "neighbour_skin", "solver_tolerance", "artificial_viscosity", "turbulence", "shifting",
    "smagorinsky", "blending", "wall_guard", "kernel_sum",
    "lopsided", "b2_norm", "b1_det", "interval", "checkpoint_steps",
    "checkpoint_seconds", "frames", "type", "wall", "range",
})
_WORDS = ["implicit", "explicit", "consistent", "standard", "paper", "fm11", "quadratic",
          "wendland", "none", "sps", "front", "height",
          "pressure", "wall_pressure", "divergence", "left", "right", "bottom", "time", ""]

keys = st.sampled_from(_KEY_NAMES) | st.text(max_size=8)
scalars = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.integers(min_value=-(10**400), max_value=10**400)
    | st.sampled_from([2**63, -(2**63) - 1])
    | st.sampled_from([1, -1]).map(lambda sign: sign * 10**5000)  # str() of it fails
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.floats(min_value=-5.0, max_value=5.0)
    | st.sampled_from(_WORDS)
    | st.text(max_size=10)
)
values = st.recursive(
    scalars,
    lambda children: st.lists(children, max_size=4) | st.dictionaries(keys, children, max_size=5),
    max_leaves=30,
)

FAST = settings(max_examples=200, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _only_scene_error(call):
    try:
        result = call()
    except SceneError:
        return None
    assert isinstance(result, Scene)
    assert parse_scene(result.to_dict()) == result
    return result


_TOML_LINES = CONTRACT_TOML.splitlines() + FULL_TOML.splitlines()


@FAST
@given(st.one_of(
    st.text(max_size=300),
    st.lists(st.sampled_from(_TOML_LINES) | st.text(max_size=20), max_size=40).map("\n".join),
    st.lists(st.sampled_from(_TOML_LINES), min_size=len(_TOML_LINES) // 2, max_size=len(_TOML_LINES)).map("\n".join),
))
def test_random_toml_text_only_scene_error(text):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.toml")
        with open(path, "w", encoding="utf-8", errors="surrogatepass") as f:
            f.write(text)
        _only_scene_error(lambda: load_scene(path))


@FAST
@given(st.binary(max_size=300) | st.builds(lambda a, b: a + b, st.just(CONTRACT_TOML.encode()), st.binary(max_size=50)))
def test_random_bytes_only_scene_error(data):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.toml")
        with open(path, "wb") as f:
            f.write(data)
        _only_scene_error(lambda: load_scene(path))


@FAST
@given(st.dictionaries(keys, values, max_size=8) | values)
def test_random_nested_dicts_only_scene_error(raw):
    _only_scene_error(lambda: parse_scene(raw))


@FAST
@given(st.dictionaries(st.sampled_from(_KEY_NAMES), values, max_size=6), st.data())
def test_random_sections_only_scene_error(section, data):
    raw = contract_raw()
    name = data.draw(st.sampled_from(["fluid", "tank", "numerics", "physics", "surface", "output"]))
    raw[name] = section
    _only_scene_error(lambda: parse_scene(raw))


def _paths(node, prefix=()):
    """Every path (tuple of keys and indices) into a nested dict/list."""
    out = []
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    else:
        return out
    for k, v in items:
        out.append(prefix + (k,))
        out.extend(_paths(v, prefix + (k,)))
    return out


_FULL_PATHS = _paths(full_raw())


@FAST
@given(st.lists(st.tuples(st.sampled_from(_FULL_PATHS), st.sampled_from(["set", "delete", "add"]), values, keys),
                min_size=1, max_size=3))
def test_random_mutations_only_scene_error(mutations):
    raw = full_raw()
    for path, action, value, new_key in mutations:
        node = raw
        try:
            for k in path[:-1]:
                node = node[k]
            target = node[path[-1]]  # the path may have gone away after an earlier mutation
        except (KeyError, IndexError, TypeError):
            continue
        if action == "set":
            node[path[-1]] = value
        elif action == "delete":
            del node[path[-1]]
        elif isinstance(target, dict):
            target[new_key] = value
        elif isinstance(target, list):
            target.append(value)
        else:
            node[path[-1]] = value
    _only_scene_error(lambda: parse_scene(raw))


@FAST
@given(st.lists(st.sampled_from(_FULL_PATHS), min_size=1, max_size=2),
       st.lists(st.text(max_size=12) | st.sampled_from(["1", "0", "-1", "true", "[0, 1]", "{}", "inf", "nan", "implicit", "[", '"'])))
def test_random_overrides_only_scene_error(paths, texts):
    def dotted(path):
        out = ""
        for k in path:
            out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else k)
        return out
    overrides = [f"{dotted(p)}={t}" for p, t in zip(paths, texts)] + texts[len(paths):]
    _only_scene_error(lambda: parse_scene(apply_overrides(full_raw(), overrides)))


# --------------------------------------------------------------------------- #
# Odds and ends
# --------------------------------------------------------------------------- #


def test_water_geometry_helpers():
    w = parse_scene(contract_raw()).water[0]
    assert (w.width, w.height) == (1.2, 0.6)
    assert w.area == pytest.approx(0.72)


def test_huge_integer_is_a_scene_error():
    raw = contract_raw()
    for big in (10**400, 10**5000, -(10**5000)):
        raw["fluid"]["density"] = big
        with pytest.raises(SceneError, match="fluid.density: number too large"):
            parse_scene(raw)
    raw = contract_raw()
    raw["name"] = 10**5000
    with pytest.raises(SceneError, match="name: expected a string"):
        parse_scene(raw)


def test_override_that_is_not_a_single_toml_value_is_a_string():
    raw = apply_overrides(contract_raw(), ["description=1\nw = 2"])
    assert raw["description"] == "1\nw = 2"


def _comparison(**change):
    """The full scene's comparison of its wall pressure P with the record, changed."""
    c = {"probe": "P", "data": {"file": "zhou_1999/wall_pressure_z0.16m.csv", "time_offset": 3.42},
         "time_unit": "sqrt(H/g)", "value_unit": "rho*g*H", "measures": [{"type": "rms"}]}
    c.update(change)
    return {k: v for k, v in c.items() if v is not None}


@pytest.mark.parametrize("change, key, words", [
    ({"note": "later"}, "validation[0].note", "unknown key"),
    ({"probe": "H3"}, "validation[0].probe", "not a probes.csv column of this scene; its columns: front, H1"),
    ({"probe": None}, "validation[0].probe", "required"),
    ({"data": None}, "validation[0].data", "required"),
    ({"data": "../x.csv"}, "validation[0].data", "relative"),
    ({"data": 3}, "validation[0].data", "a data file"),
    ({"data": {"file": "zhou_1999/wall_pressure_z0.16m.csv", "scale": 2}}, "validation[0].data.scale", "unknown"),
    ({"measures": []}, "validation[0].measures", "non-empty array"),
    ({"measures": [{"type": "rmse"}]}, "validation[0].measures[0].type", "did you mean 'rms'"),
    ({"measures": [{"type": "mean"}]}, "validation[0].measures[0].window", "required"),
    ({"measures": [{"type": "mean", "window": [5, 3]}]}, "validation[0].measures[0].window", "a < b"),
    ({"measures": [{"type": "rms", "level": 0.1}]}, "validation[0].measures[0].level",
     "not an option of a 'rms' measure; its options: upto"),
    ({"measures": [{"type": "noise", "width": 0}]}, "validation[0].measures[0].width", "> 0"),
    ({"measures": [{"type": "rms"}, {"type": "rms", "upto": 3}]}, "validation[0].measures[1].key",
     "'P_rms' is already taken"),
    ({"measures": [{"type": "arrival", "level": 0.1}, {"type": "rms", "key": "arrival_lead"}]},
     "validation[0].measures[1].key", "'P_arrival_lead' is already taken"),
    ({"measures": [{"type": "rms", "key": "a b"}]}, "validation[0].measures[0].key", "letters, digits"),
    ({"time_unit": 0}, "validation[0].time_unit", "> 0"),
    ({"time_unit": "sqrt(H/g"}, "validation[0].time_unit", "not an expression"),
    ({"value_unit": "rho*g*depth"}, "validation[0].value_unit", "'depth' is not allowed"),
    ({"value_unit": "__import__('os')"}, "validation[0].value_unit", "not allowed"),
    ({"value_unit": "H - 1"}, "validation[0].value_unit", "> 0, got -0.6"),
    ({"value_unit": "sqrt(-H)"}, "validation[0].value_unit", "> 0"),
    ({"sensor": -0.1}, "validation[0].sensor", ">= 0"),
    ({"data": [{"file": "a.csv"}, {"file": "b.csv"}]}, "validation[0].measures[0].type",
     "a 'rms' measure takes one data file; against a band of 2 the types are arrival, mean, peak, noise"),
    ({"data": [{"file": "a.csv", "time_offset": [1, 2]}, {"file": "b.csv"}], "measures": [{"type": "noise"}]},
     "validation[0].data[0].time_offset", "takes one data file"),
])
def test_the_validation_comparisons_are_checked(change, key, words):
    raw = full_raw()
    raw["validation"] = [_comparison(**change)]
    with pytest.raises(SceneError, match=words) as err:
        parse_scene(raw)
    assert err.value.key == key


def test_the_old_validation_table_names_the_new_form():
    raw = full_raw()
    raw["validation"] = {"H1": "zhou_1999/depth_H1_x2.725m.csv", "clock_offset_s": 3.42}
    with pytest.raises(SceneError, match=r"expected an array of tables \(\[\[validation\]\]") as err:
        parse_scene(raw)
    assert err.value.key == "validation"


def test_a_scale_is_a_number_or_an_expression_of_the_scenes_scales():
    from sph.scene import scale_names, scale_value

    s = parse_scene(full_raw())
    names = scale_names(s)
    assert names == {"H": 0.4, "g": pytest.approx(math.hypot(0.5, -9.0)), "rho": 998.0, "dx": 0.02}
    assert scale_value("k", "sqrt(H/g)", names) == math.sqrt(0.4 / names["g"])
    assert scale_value("k", "rho*g*H", names) == 998.0 * names["g"] * 0.4
    assert scale_value("k", "2**-1 * (dx + 0.5*dx) / -(-1)", names) == pytest.approx(0.015)
    assert scale_value("k", 0.057, names) == 0.057


@pytest.mark.parametrize("clock, stored", [
    (3.42, 3.42), (0, 0.0), ([3.37, 3.43], (3.37, 3.43)), ([0, 2], (0.0, 2.0)), ([3.4, 3.4], (3.4, 3.4)),
])
def test_the_time_offset_is_one_number_or_a_range(clock, stored):
    raw = full_raw()
    raw["validation"] = [_comparison(data={"file": "zhou_1999/wall_pressure_z0.16m.csv", "time_offset": clock})]
    s = parse_scene(raw)
    assert s.validation[0].clock == stored
    assert parse_scene(s.to_dict()) == s


@pytest.mark.parametrize("clock, words", [
    ([3.43, 3.37], r"0 <= a <= b, got \[3.43, 3.37\]"),
    ([-0.1, 3.0], r"0 <= a <= b, got \[-0.1, 3\]"),
    ([3.37], "array of length 1"),
    ([3.37, 3.4, 3.43], "array of length 3"),
    ([3.37, "3.43"], "expected a number, got string"),
    ([True, 3.43], "expected a number, got boolean"),
    ([3.37, float("nan")], "finite"),
    ("3.42", "one number >= 0 or a range"),
    (-1.0, ">= 0"),
    ({"a": 1}, "one number >= 0 or a range"),
])
def test_a_bad_time_offset_names_the_key_and_what_is_allowed(clock, words):
    raw = full_raw()
    raw["validation"] = [_comparison(data={"file": "zhou_1999/wall_pressure_z0.16m.csv", "time_offset": clock})]
    with pytest.raises(SceneError, match=words) as err:
        parse_scene(raw)
    assert err.value.key == "validation[0].data.time_offset"


def test_the_zhou_case_reads_the_record_at_the_literatures_probe_p1():
    """cases/zhou_1999.toml: the record compared with the pressure probe P1 at 0.2 H on
    the far wall, the clock as the range [3.37, 3.43] s, P_point at the sensor's centre
    against the band of frictionless references, and the sensor band P beside it."""
    from sph.scene import load_scene

    s = load_scene("zhou_1999")
    probes = {p.name: p for p in s.probes}
    assert probes["P1"] == Probe("pressure", "P1", x=3.22, y=0.12)
    assert probes["P1"].x == s.tank.length and probes["P1"].y == pytest.approx(0.2 * s.water_height)
    assert probes["P_point"] == Probe("pressure", "P_point", x=3.22, y=0.16)
    assert probes["P"] == Probe("wall_pressure", "P", wall="right", range=(0.115, 0.205))
    compared = {c.probe: c for c in s.validation}
    assert list(compared) == ["H1", "H2", "P1", "P_point"]
    assert {compared[k].data[0].file for k in ("H1", "H2", "P1")} == {
        "zhou_1999/depth_H1_x2.725m.csv", "zhou_1999/depth_H2_x2.228m.csv", "zhou_1999/wall_pressure_z0.16m.csv"}
    assert all(compared[k].clock == (3.37, 3.43) for k in ("H1", "H2", "P1"))
    assert len(compared["P_point"].data) == 3 and compared["P_point"].clock == 0.0


def test_apply_overrides_needs_a_table():
    with pytest.raises(SceneError):
        apply_overrides([1, 2], ["a=1"])  # type: ignore[arg-type]


def test_null_probe_keys():
    raw = contract_raw()
    raw["probes"][0]["x"] = None  # JSON null on a key the probe does not use: fine
    assert parse_scene(raw).probes[0] == Probe("front", "front")
    raw["probes"][1]["x"] = None  # on a key it needs: missing
    with pytest.raises(SceneError, match=r"probes\[1\]\.x: required key is missing"):
        parse_scene(raw)


def test_disorder_moves_fluid_only_within_its_bound_and_is_seeded():
    from sph.particles import scene_particles

    base = parse_scene(copy.deepcopy(MINIMAL))
    p0 = scene_particles(base)
    moved = [scene_particles(parse_scene(apply_overrides(MINIMAL, ["numerics.disorder=0.4", f"numerics.seed={k}"])))
             for k in (0, 0, 1)]
    fluid = p0.kind == 0
    d = moved[0].positions - p0.positions
    assert (abs(d[fluid]) <= 0.4 * p0.dx + 1e-15).all() and abs(d[fluid]).max() > 0.3 * p0.dx
    assert (d[~fluid] == 0).all()
    assert (moved[0].positions == moved[1].positions).all()
    assert not (moved[0].positions == moved[2].positions).all()


@pytest.mark.parametrize("override, key", [
    ("tank.height=1e308", "tank.height"),  # no particle count at all
    ("tank.length=1e12", "tank.length"),  # 5e13 spacings
    ("numerics.dx=1e-300", "tank.length"),
    ("numerics.dx=0.0001", "numerics.dx"),  # 7e7 fluid particles: far beyond any 2-core machine's memory
])
def test_a_scene_too_large_to_build_is_refused_before_anything_is_allocated(override, key):
    from pathlib import Path

    from sph.scene import load_scene

    zhou = Path(__file__).resolve().parents[1] / "cases" / "zhou_1999.toml"
    with pytest.raises(SceneError) as err:
        load_scene(zhou, overrides=[override])
    assert err.value.key == key


def test_the_implicit_solver_tolerance_follows_the_loop_tolerance_unless_given():
    def numerics(**keys):
        raw = copy.deepcopy(MINIMAL)
        raw["numerics"].update(keys)
        return parse_scene(raw).numerics

    assert numerics(tolerance=1e-5).solver_tolerance == pytest.approx(1e-8)
    assert numerics(tolerance=10.0).solver_tolerance == pytest.approx(1e-3)  # the key's bound
    assert numerics(tolerance=1e-5, solver_tolerance=1e-10).solver_tolerance == 1e-10
    assert numerics(scheme="explicit", tolerance=1e-5).solver_tolerance == 1e-6  # no loop


def test_bundled_cases_by_name():
    from sph.scene import bundled_cases, load_scene

    cases = bundled_cases()
    assert {"zhou_1999", "martin_moyce_square", "hydrostatic_tank"} <= set(cases)
    assert all(description for _, description in cases.values())
    assert load_scene("zhou_1999").name == "zhou_1999"
    with pytest.raises(SceneError, match="bundled cases: .*zhou_1999"):
        load_scene("zhou")
