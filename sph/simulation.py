"""``sph run``: a scene from t = 0 (or its last checkpoint) to its end time, with
frames, probes, diagnostics, checkpoints and a summary, all written atomically.

Outputs in the run folder:
- particles.pvd, particles_NNNNN.vtu: a frame at t = 0, every output.interval, at
  output.frames, and at the last step (point data pressure, velocity, kind,
  free_surface, divergence);
- probes.csv: time and one column per probe, a row every step;
- diagnostics.csv: per step dt, iterations, GMRES iterations, last pressure
  change, mean |div u| at the new positions (the step's geometry: interior,
  near walls, near the free surface);
- summary.json (with, for a scene with [[validation]], the comparison with its
  data files, which ``sph run`` also prints); checkpoint.npz.
A run that blows up or is interrupted stops with a message naming the cause, the
step, the time and the particle, writes a last frame, a checkpoint and the
summary (status "diverged: ..." or "interrupted"), and keeps everything it wrote.
"""
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .motion import kinematics, rotation
from .output import (
    PROBES_NAME,
    FrameWriter,
    ProbeWriter,
    load_checkpoint,
    save_checkpoint,
    write_summary,
)
from .particles import lattice_shortfalls, scene_particles
from .physics import ViscousSolveError
from .pressure import PressureSolveError, fluid_mean
from .probes import BodyLayout, ProbeState, divergence_classes, moved_layout, probe_values, unreadable
from .scene import SceneError, parse_scene, probe_columns
from .stepping import IterationError, State, Stepper
from .vectors import lengths

DIAGNOSTICS = ("dt", "iterations", "gmres_iterations", "pressure_change",
               "div_interior", "div_near_wall", "div_near_surface", "div_all", "wall_pressure_max",
               "wall_pressure_gap", "wall_viscous", "weak_rows", "threads", "step_seconds")
MAX_RETRIES = 4  # a step whose implicit loop or pressure solve fails, or whose new state fails
# check_state (a particle shot out), is retried with dt/2, dt/4, ...
SPEED_LIMIT_FACTOR = 10.0  # a speed above 10 sqrt(2 g H) (or 10 x the lid speed) is a blow-up


class RunFailed(RuntimeError):
    """A run stopped by an error that is not a blow-up (out of memory, a bug); raised
    from that error, after the run's outputs are written (:func:`run`)."""


class RunDiverged(RuntimeError):
    """A blow-up: its cause, where, and the time-step halvings its step took (retries)."""

    def __init__(self, cause, step, t, particle=None, detail="", retries=0):
        where = f" (particle {particle})" if particle is not None else ""
        super().__init__(f"{cause} at step {step}, t = {t:.6g} s{where}{': ' + detail if detail else ''}")
        self.cause, self.step, self.time, self.particle, self.detail = cause, step, t, particle, detail
        self.retries = retries


@dataclass
class Stats:
    steps: int = 0
    iterations: list = field(default_factory=list)
    div_interior: list = field(default_factory=list)
    wall_clock: float = 0.0
    retries: int = 0

    def state(self):
        return {"steps": self.steps, "iterations": np.asarray(self.iterations, dtype=np.int64),
                "div_interior": np.asarray(self.div_interior, dtype=np.float64), "wall_clock": self.wall_clock,
                "retries": self.retries}

    @classmethod
    def from_state(cls, d):
        return cls(int(d["steps"]), [int(v) for v in d["iterations"]],
                   [float(v) for v in d["div_interior"]], float(d["wall_clock"]), int(d["retries"]))


def output_times(scene):
    """Sorted frame times: 0, every interval up to end_time, the extra frames, end_time;
    times within 1e-10 max(1, end_time) of an earlier one are that one (k interval
    and end_time can differ in the last bit: the run would land on the first and
    then face a step of 1e-18 s)."""
    end = scene.numerics.end_time
    k = int(np.floor(end / scene.output.interval + 1e-9))
    times = {0.0, end, *(i * scene.output.interval for i in range(k + 1))}
    times |= {t for t in scene.output.frames if t <= end}
    kept = []
    for t in sorted(times):
        if not kept or t - kept[-1] > 1e-10 * max(1.0, end):
            kept.append(t)
    return np.array(kept)


def divergence_breakdown(geom, kind, div):
    """(masks, means): the classes of sph.probes.divergence_classes at the step's
    geometry, and mean |div u| over each (interior, near walls, near the free
    surface, all); NaN for an empty class."""
    masks = divergence_classes(geom.nb, kind, geom.free_surface, div)
    a = np.abs(div)
    return masks, tuple(float(a[m].mean()) if m.any() else float("nan") for m in masks)


def sensed_pressure(state, geom):
    """The pressure the probes read: the solver's, but 0 where a contact-line wall
    particle's is negative. Its row extrapolates the fluid's pressure hydrostatically,
    which is negative on a wall particle above the water line; a sensor face there is
    in air."""
    p = state.pressure
    below = geom.contact & (p < 0.0)
    return np.where(below, 0.0, p) if below.any() else p


def wall_pressure_max(stepper, state, geom):
    """Largest |p| on the wet wall particles, in rho g H (0 without any)."""
    wet = stepper.wall & ~geom.dry
    return float(np.max(np.abs(state.pressure[wet]), initial=0.0)) / stepper.pressure_scale


def wall_pressure_gap(stepper, state, geom):
    """Largest |p_i - sum_f c_if p_f| over the wet wall particles in rho g H: how far a
    wall's pressure is from its fluid neighbours' kernel mean (the contact-line rows'
    c_if), the step's pressure before its shift. A wall-row defect shows as a gap
    well above the hydrostatic and dynamic difference across h."""
    wet = stepper.wall & ~geom.dry
    if not wet.any():
        return 0.0
    gap = np.abs(state.pressure - fluid_mean(geom, stepper.kind, state.pressure, wet))[wet]
    return float(np.max(gap, where=np.isfinite(gap), initial=0.0)) / stepper.pressure_scale


def frame_data(stepper, state, geom, div):
    """A frame's fields; in a moving tank ``velocity`` in the lab's frame and
    ``velocity_tank`` relative to the tank."""
    data = {
        "pressure": state.pressure,
        "velocity": state.velocity,
        "kind": stepper.kind.astype(np.int32),
        "free_surface": (geom.free_surface if geom is not None else np.zeros(stepper.kind.shape, bool)).astype(np.int32),
        "divergence": div if div is not None else np.full(stepper.kind.shape, np.nan),
        "wall_id": stepper.wall_id.astype(np.int32),
        "normal": stepper.normals,
    }
    if stepper.tank_motion is not None:
        k = kinematics(stepper.tank_motion, state.time)
        data["velocity"] = state.velocity @ rotation(k.theta).T + k.velocity(state.positions)
        data["velocity_tank"] = state.velocity
        data["normal"] = stepper.normals @ rotation(k.theta).T
    return data


def lab_positions(stepper, state):
    """The particles' positions in the lab's frame (a moving tank's frame moved with it)."""
    if stepper.tank_motion is None:
        return state.positions
    return kinematics(stepper.tank_motion, state.time).position(state.positions)


def check_state(stepper, state, speed_limit):
    """Blow-up detection: NaN/inf, a speed above the limit, a particle outside the tank."""
    bad = ~np.isfinite(state.positions).all(axis=1) | ~np.isfinite(state.velocity).all(axis=1)
    bad |= ~np.isfinite(state.pressure)
    if bad.any():
        i = int(np.argmax(bad))
        raise RunDiverged("NaN or infinite value", state.step, state.time, i)
    speed = lengths(state.velocity)
    if speed.max() > speed_limit:
        i = int(np.argmax(speed))
        raise RunDiverged("speed above the limit", state.step, state.time, i,
                          f"{speed[i]:.3g} m/s > {speed_limit:.3g} m/s")
    out = stepper.walls.outside(state.positions) & stepper.fluid
    if out.any():
        i = int(np.argmax(out))
        x, y = state.positions[i]
        raise RunDiverged("particle outside the tank", state.step, state.time, i, f"at ({x:.4g}, {y:.4g})")


def blow_up_speed(scene):
    """The speed above which a state is a blow-up: SPEED_LIMIT_FACTOR times the larger
    of sqrt(2 g H) and the lid speed (infinite in a scene with neither)."""
    g_abs = float(np.linalg.norm(scene.fluid.gravity))
    scale_speed = max(np.sqrt(2 * g_abs * scene.water_height), abs(scene.lid_velocity))
    return SPEED_LIMIT_FACTOR * scale_speed if scale_speed > 0 else np.inf


def step_with_retries(stepper, state, dt, geom, speed_limit, min_dt):
    """One accepted step from ``state``: (new state, StepReport, the dt taken, retries).
    A step whose implicit loop or pressure (or viscous) solve fails, or whose new state
    fails check_state, is taken again with dt/2, up to MAX_RETRIES times and not below
    min_dt; then RunDiverged, with the cause of the last try and its ``retries``. A dt
    below min_dt to begin with is RunDiverged at once."""
    if dt < min_dt:
        raise RunDiverged("time step below numerics.min_dt", state.step, state.time, detail=f"dt = {dt:.3g} s")
    for retry in range(MAX_RETRIES + 1):
        last_try = retry == MAX_RETRIES or dt / 2 < min_dt
        try:
            new, rep = stepper.step(state, dt, geom)
        except (IterationError, PressureSolveError, ViscousSolveError) as e:
            if last_try:
                cause = ("implicit loop did not converge" if isinstance(e, IterationError)
                         else "viscous solve failed" if isinstance(e, ViscousSolveError)
                         else "pressure solve failed")
                raise RunDiverged(cause, state.step + 1, state.time + dt,
                                  detail=f"{e} (after {retry} time-step halvings)", retries=retry)
        else:
            try:
                check_state(stepper, new, speed_limit)
                return new, rep, dt, retry
            except RunDiverged as e:  # a transient (one particle shot out) or a blow-up
                if last_try:
                    detail = f"{e.detail} (after {retry} time-step halvings)" if e.detail else \
                        f"after {retry} time-step halvings"
                    raise RunDiverged(e.cause, e.step, e.time, e.particle, detail, retries=retry) from None
        dt /= 2  # retry the step with half the time step


class Progress:
    def __init__(self, end_time, quiet, every=2.0):
        self.end, self.quiet, self.every = end_time, quiet, every
        self.start = time.perf_counter()
        self.last = -np.inf
        self.t0 = None

    def show(self, state, iterations, force=False):
        now = time.perf_counter()
        if self.quiet or (not force and now - self.last < self.every):
            return
        if self.t0 is None:
            self.t0 = (state.time, now)
        self.last = now
        done = state.time - self.t0[0]
        rate = done / (now - self.t0[1]) if now > self.t0[1] and done > 0 else 0.0
        left = f"left ~{(self.end - state.time) / rate:6.0f} s" if rate > 0 else "left: measuring"
        print(f"t = {state.time:.4f} / {self.end:g} s ({100 * state.time / self.end:5.1f}%)  step {state.step}  "
              f"iterations {iterations}  elapsed {now - self.start:6.1f} s  {left}",
              file=sys.stderr, flush=True)


def _flat(d, prefix=""):
    """{"a.b": value} of a nested dict (lists kept whole)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


# keys that do not change the computed steps (threads, skin: the same arithmetic,
# tested), or only what is written after the checkpoint's time (end time, output
# schedule: checked against the frames already written, _check_resume)
RESUME_NEUTRAL = ("numerics.threads", "numerics.neighbour_skin", "output.", "numerics.end_time",
                  "description", "name", "validation")


def resume_differences(saved, scene):
    """The scene keys that change the computed steps and differ between a
    checkpoint's recorded scene (``saved``: Scene.to_dict() when it was written) and
    ``scene``, as lines "key: checkpoint X, now Y" ("unset" where a key is absent);
    the RESUME_NEUTRAL keys aside."""
    a, b = _flat(saved), _flat(scene.to_dict())
    lines = []
    for key in sorted(set(a) | set(b)):
        if not key.startswith(RESUME_NEUTRAL) and a.get(key) != b.get(key):
            lines.append(f"{key}: checkpoint {a.get(key, 'unset')!r}, now {b.get(key, 'unset')!r}")
    return lines


def _check_resume(checkpoint, scene, out, n_particles, times):
    """Refuse (ValueError, before any file is touched) a checkpoint of another
    particle set, or one whose frames already written do not fall on this scene's
    output times; warn when it was written with settings that change the computed
    steps (another scene, an --set, or a default changed since): the resumed run then
    does not repeat the run done in one go."""
    n_saved = int(np.shape(checkpoint["positions"])[0])
    if n_saved != n_particles:
        raise ValueError(f"--resume: the checkpoint in {out} holds {n_saved} particles, this scene makes "
                         f"{n_particles} (numerics.dx, the tank or the water changed): resume with the "
                         f"settings the run began with")
    t, done = float(checkpoint["time"]), int(checkpoint["next_output"])
    written = times[:done]
    if "scene" in checkpoint:
        try:
            written = output_times(parse_scene(checkpoint["scene"]))[:done]
        except (SceneError, ValueError):
            pass  # a scene this version no longer reads: only the count check below
    now = times[times <= t * (1 + 1e-12) + 1e-300]
    if done > times.size or written.size != now.size or not np.allclose(written, now, rtol=1e-12, atol=1e-15):
        raise ValueError(f"--resume: the frames written up to t = {t:.6g} s ({', '.join(f'{v:.6g}' for v in written)}) "
                         f"are not this scene's output times up to then ({', '.join(f'{v:.6g}' for v in now)}): "
                         f"resume with the output settings the run began with (output.interval defaults to "
                         f"end_time / 100: give the run's first value to extend it; an end time off the "
                         f"interval is an output time: keep it with output.frames)")
    if "scene" not in checkpoint:
        warnings.warn(f"--resume: the checkpoint in {out} does not record its scene (written by an "
                      f"earlier version): the settings cannot be checked; defaults changed since include "
                      f"numerics.preconditioner (now \"lu\")",
                      RuntimeWarning, stacklevel=3)
        return
    lines = resume_differences(checkpoint["scene"], scene)
    if lines:
        shown = lines[:12] + ([f"... and {len(lines) - 12} more"] if len(lines) > 12 else [])
        warnings.warn(f"--resume: the checkpoint in {out} was written with other settings, so the "
                      f"resumed run will not repeat the run done in one go:\n  " + "\n  ".join(shown),
                      RuntimeWarning, stacklevel=3)


def _interrupted(exc):
    """Whether ``exc`` is a Ctrl-C: a KeyboardInterrupt that arrives inside a compiled
    (numba) function comes out as a SystemError ("returned a result with an exception
    set") raised from it."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def comparison(scene, out):
    """The run's probes in ``out`` against the scene's [[validation]] comparisons
    (:func:`sph.validation.scene_comparison`), for summary.json; a comparison that
    cannot be made (a missing data file, a probe overridden away) is {"error": why},
    with one warning line on stderr: it never fails the run."""
    from .validation import read_probes, scene_comparison

    try:
        c = scene_comparison(scene, read_probes(Path(out) / PROBES_NAME))
        if c is None:
            raise ValueError("the probes that [[validation]] names are not all in the scene")
        return c
    except Exception as exc:  # noqa: BLE001 - the run stands without its comparison
        why = f"{type(exc).__name__}: {exc}"
        print(f"warning: {scene.name}: no comparison with the experiment ({why})", file=sys.stderr)
        return {"error": why}


def run(scene, out_dir=None, max_steps=None, quiet=False, resume=False):
    """Run a validated scene; returns the summary dict (status "completed" or the reason)."""
    out = Path(out_dir or f"runs/{scene.name}")
    out.mkdir(parents=True, exist_ok=True)
    particles = scene_particles(scene)
    stepper = Stepper(scene, particles)
    n = particles.n
    bodies = BodyLayout.of(scene, particles)
    start = ProbeState(stepper.start_positions, stepper.u_wall, np.zeros(n), stepper.kind, particles.wall_id,
                       np.zeros(n, dtype=bool), scene.numerics.dx, scene.numerics.h, bodies=bodies)
    for k, name, filled, extent in lattice_shortfalls(scene.water, scene.numerics.dx):
        print(f"warning: water[{k}]: at dx = {scene.numerics.dx:g} m the particles fill a {name} of "
              f"{filled:.6g} m of the region's {extent:.6g} m ({filled / extent - 1:+.1%}); a dx that "
              f"divides it fills it exactly", file=sys.stderr)
    bad = unreadable(scene.probes, start, stepper.walls)
    if bad is not None:  # before any work: a probe that would write NaN or 0 for the whole run
        raise SceneError(f"probes[{bad[0]}].{bad[1]}", bad[2])
    if not quiet:
        print(f"{scene.name}: {int(stepper.fluid.sum())} fluid and {int(stepper.wall.sum())} wall particles, "
              f"{scene.numerics.scheme} scheme; the model:")
        for unit in stepper.units:
            print("  " + unit.line())
    names = [c for p in scene.probes for c in probe_columns(p)]
    times = output_times(scene)

    checkpoint = load_checkpoint(out) if resume else None
    if resume and checkpoint is None:
        print(f"--resume: no checkpoint in {out}; starting from t = 0", file=sys.stderr)
    if checkpoint is not None:
        _check_resume(checkpoint, scene, out, n, times)
        state = State(checkpoint["positions"], checkpoint["velocity"], checkpoint["pressure"],
                      float(checkpoint["time"]), int(checkpoint["step"]))
        stats = Stats.from_state(checkpoint["stats"])
        next_out = int(checkpoint["next_output"])
        stepper.restore_solver_state(checkpoint)  # the same preconditioner as the whole run's
        # scheduled frames only: a last-step frame of the interrupted run is not one
        frames = FrameWriter(out, resume_time=float(times[next_out - 1]))
        probes = ProbeWriter(out, names, resume_time=state.time)
        diags = ProbeWriter(out, DIAGNOSTICS, resume_time=state.time, filename="diagnostics.csv")
    else:
        state = State(stepper.start_positions.copy(), stepper.u_wall.copy(), np.zeros(n))
        stats = Stats()
        frames = FrameWriter(out)
        probes = ProbeWriter(out, names)
        diags = ProbeWriter(out, DIAGNOSTICS, filename="diagnostics.csv")
        geom0 = stepper.geometry(state.positions)
        frames.write(0.0, lab_positions(stepper, state), frame_data(stepper, state, geom0, None))
        next_out = 1
    speed_limit = blow_up_speed(scene)

    scene_record = scene.to_dict()  # in the summary, and in every checkpoint (_check_resume)

    def summary(status, message=""):
        its = stats.iterations
        return {
            "name": scene.name, "scheme": scene.numerics.scheme, "operators": scene.numerics.operators,
            "fluid_particles": int(stepper.fluid.sum()), "wall_particles": int(stepper.wall.sum()),
            "steps": stats.steps, "wall_clock_s": stats.wall_clock,
            "iterations_mean": float(np.mean(its)) if its else 0.0,
            "iterations_max": int(np.max(its)) if its else 0,
            "divergence_interior_mean": (float(np.nanmean(stats.div_interior))
                                         if np.isfinite(stats.div_interior).any() else None),
            "step_retries": stats.retries, "final_time": state.time, "end_time": scene.numerics.end_time, "status": status,
            "message": message, "threads": stepper.threads, "scene": scene_record,
            "model": [unit.as_dict() for unit in stepper.units],
        }

    def checkpoint_now():
        probes.flush()
        diags.flush()
        save_checkpoint(out, {"positions": state.positions, "velocity": state.velocity,
                              "pressure": state.pressure, "time": state.time, "step": state.step,
                              "next_output": next_out, "stats": stats.state(), "scene": scene_record,
                              **solver_state[0]})

    # the solver state as of the last completed step (an interrupted step may have
    # rebuilt the preconditioner; the checkpoint pairs the state with its own)
    solver_state = [stepper.solver_state()]
    progress = Progress(scene.numerics.end_time, quiet)
    wall0 = time.perf_counter() - stats.wall_clock
    last_checkpoint = time.perf_counter()
    geom = None
    status, message = "completed", ""
    failure = None
    phase = "step"  # "outputs" once the state has moved on and its outputs are being written
    steps_this_call = 0
    last = (None, None)
    end = scene.numerics.end_time
    try:
        while state.time < end * (1 - 1e-12) and (max_steps is None or steps_this_call < max_steps):
            phase = "step"
            dt = stepper.time_step(state)
            t_next = times[next_out] if next_out < len(times) else end
            if state.time + dt >= t_next - 1e-12 * max(1.0, end):
                dt = t_next - state.time  # land on the output time
            elif state.time + 1.5 * dt > t_next:
                dt = 0.5 * (t_next - state.time)  # two even steps rather than a sliver
            t_step = time.perf_counter()
            new, rep, dt, retries = step_with_retries(stepper, state, dt, geom, speed_limit, scene.numerics.min_dt)
            stats.retries += retries
            classes, breakdown = divergence_breakdown(rep.geometry, stepper.kind, rep.divergence)
            gap = wall_pressure_gap(stepper, new, rep.geometry)
            state, geom = stepper.after_step(new, rep, dt)
            t_step = time.perf_counter() - t_step
            phase = "outputs"
            solver_state[0] = stepper.solver_state()
            last = (rep.geometry, rep.divergence)
            stats.steps += 1
            steps_this_call += 1
            stats.iterations.append(rep.iterations)
            stats.div_interior.append(breakdown[0])
            pstate = ProbeState(state.positions, state.velocity, sensed_pressure(state, rep.geometry), stepper.kind,
                                particles.wall_id, rep.geometry.free_surface, scene.numerics.dx,
                                scene.numerics.h, rep.divergence, scene.numerics.kernel, interior=classes[0],
                                bodies=moved_layout(bodies, scene, state.time))
            probes.add(state.time, probe_values(scene.probes, pstate))
            diags.add(state.time, [dt, rep.iterations, rep.gmres_iterations, rep.pressure_change, *breakdown,
                                   wall_pressure_max(stepper, state, rep.geometry), gap, rep.wall_viscous,
                                   int(rep.geometry.weak.sum()), stepper.thread_choice.last, t_step])
            stats.wall_clock = time.perf_counter() - wall0
            framed = False
            if next_out < len(times) and state.time >= times[next_out] - 1e-12 * max(1.0, end):
                frames.write(state.time, lab_positions(stepper, state), frame_data(stepper, state, *last))
                next_out += 1
                framed = True
            c = scene.output
            # a checkpoint with every frame: an interrupted run loses at most one output interval
            if (framed or (c.checkpoint_steps and stats.steps % c.checkpoint_steps == 0)
                    or (c.checkpoint_seconds and time.perf_counter() - last_checkpoint > c.checkpoint_seconds)):
                checkpoint_now()
                last_checkpoint = time.perf_counter()
            progress.show(state, rep.iterations)
            phase = "step"  # this step's outputs are complete
        if state.time < end * (1 - 1e-12):
            status = "stopped"
            message = f"stopped after {steps_this_call} steps (--steps)"
    except RunDiverged as e:
        stats.retries += e.retries  # the halvings of the step that failed
        status, message = f"diverged: {e.cause}", str(e)
    except (KeyboardInterrupt, Exception) as exc:  # noqa: BLE001 - keep what the run wrote; raise an error
        if _interrupted(exc):
            status, message = "interrupted", f"interrupted at step {state.step}, t = {state.time:.6g} s"
        else:
            failure = exc
            where = (f"in step {state.step + 1} (from t = {state.time:.6g} s)" if phase == "step"
                     else f"writing the outputs of step {state.step} (t = {state.time:.6g} s)")
            status, message = f"failed: {type(exc).__name__}", f"{type(exc).__name__} {where}: {exc}"
    stats.wall_clock = time.perf_counter() - wall0
    try:
        # a last frame (not after a failure in writing the outputs) and a checkpoint of
        # the last step whose outputs are complete: after an error or an interrupt
        # while a step's outputs were written, the last checkpoint written stands
        if (failure is None or phase == "step") and (not frames.frames or frames.frames[-1][0] < state.time):
            frames.write(state.time, lab_positions(stepper, state), frame_data(stepper, state, *last))
        if phase == "step":
            checkpoint_now()
        result = summary(status, message)
        if scene.validation and status in ("completed", "stopped"):
            probes.flush()
            result["validation"] = comparison(scene, out)
        write_summary(out, result)
    except Exception as exc:  # noqa: BLE001 - the first error is the one to report
        if failure is None:
            raise
        failure.add_note(f"writing the run's outputs after it also failed: {type(exc).__name__}: {exc}")
    progress.show(state, stats.iterations[-1] if stats.iterations else 0, force=True)
    if failure is not None:
        raise RunFailed(message) from failure
    c = result.get("validation")
    if c and not quiet and "tables" in c:
        from .validation import format_comparison

        print("\n".join(f"{scene.name} {line}" if k == 0 else line for k, line in enumerate(format_comparison(c))))
    return result
