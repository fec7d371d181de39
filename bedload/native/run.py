"""Drives the native kernel through the stages of the run's schedule (bedload.schedule),
writing frames as it goes."""

from __future__ import annotations

import math
import signal
import sys
import threading
import time as wallclock

import numba
import numpy as np

from .._version import __version__
from ..blocks import physics_blocks
from ..placement import Bodies, initial_bodies, surface_origin
from ..constants import A2, ENERGY_SLACK, SETTLED_SLACK, SETTLED_SPEED, SETTLED_TIME, SKIN
from ..draws import seed_key
from ..errors import BedloadError, BlowUpError, InterruptedRun, RunDirError
from ..flow import FlowTable
from ..results import (CHECKPOINT, FLUSH_FRAMES, ResultWriter, energy_columns, open_result,
                       packing_record)
from ..scene import Scene
from ..schedule import schedule
from ..stability import blow_up_bounds, describe, require_stable, verdict
from . import kernel
from .jit import use_threads
from .neighbours import build_pairs, empty_pairs
from .structures import Bounds, Collisions, Fluid, Friction, Grains, Law, Pairs, Turbulence

FLUSH_SECONDS = 2.0  # wall seconds between chunks (and checkpoints) at most


class NativeModel:
    """The state of one native run and the compiled blocks the scene needs."""

    def __init__(self, scene: Scene, threads: int = 1):
        self.scene = scene
        b = initial_bodies(scene)
        d = scene.particles.diameter
        self.d, self.width, self.dt = d, scene.width, scene.time.dt
        self.fixed = b.fixed
        n = len(b)
        x = np.mod(b.x, self.width)
        image = np.floor_divide(b.x, self.width).astype(np.int64)
        self.grains = Grains(
            x=x, y=b.y.copy(), vx=b.vx.copy(), vy=b.vy.copy(), omega=b.omega.copy(),
            image=image, inv_mass=np.where(b.fixed, 0.0, 1.0 / scene.mass),
            inv_inertia=np.where(b.fixed, 0.0, 1.0 / scene.inertia),
            touched=np.zeros(n, np.uint8), fdx=np.zeros(n), fdy=np.zeros(n),
            x_ref=x + image * self.width, y_ref=b.y.copy())
        self.pairs = build_pairs(x, self.grains.y, self.grains.inv_mass, self.width,
                                 d * (1 + SKIN), empty_pairs())
        self.rebuilds = 0
        self.steps = 0
        c = scene.contact
        self.law = Law(d=d, kn=c.kn, eta_n=c.eta_n, dt=self.dt, width=self.width,
                       skin=SKIN * d, clip=c.normal_rule == "clip")
        # the blocks: None where the scene switches them off (absent from the kernel)
        self.blocks = on = physics_blocks(scene)
        self.friction = Friction(c.ks, c.eta_s, c.mu) if on.friction else None
        self.cap_n = scene.cap_n if on.cap_n else None
        self.cap_s = scene.cap_s if on.cap_s else None
        self.tally = None  # the cap tally of the stage (structures.py), with caps only
        if on.caps:
            self.tally = np.zeros((n, len(kernel.TALLY)), np.int64)
        self.weight = scene.weight if on.gravity else None
        if on.fluid and scene.fluid.drive == "slope" and self.weight is not None:
            # the bed is tilted by asin S: the submerged weight across it is cos(theta)
            # of the whole; along it, gravity on the grains (the fluid block's gx)
            self.weight *= math.sqrt(1.0 - scene.fluid.slope**2)
        self.two_way = None  # the fluid column (coupling.TwoWay), from the sheared run on
        self.y_origin = scene.fluid.origin if scene.explicit else None
        self.turb = None
        if on.turbulence:
            self.turb = Turbulence(xi=np.zeros(n), zeta=np.zeros(n), t_next=np.full(n, -np.inf),
                                   counter=np.zeros(n, np.int64),
                                   key=np.uint64(seed_key(scene.run.seed)))
        # impacts per grain since the last frame, counted where a scene asks
        self.collisions = None
        if on.collisions:
            reach = d * (1.0 + scene.output.collision_gap)
            self.collisions = Collisions(np.zeros(n, np.int64), reach * reach)
        self.bounds = self._bounds()
        self.threads = threads
        self._advance = kernel.advance
        if threads > 1:
            use_threads(threads)
            self._advance = kernel.advance_parallel

    @property
    def n(self) -> int:
        return self.grains.x.size

    def _bounds(self) -> Bounds:
        g = self.grains
        return Bounds(*blow_up_bounds(self.scene, Bodies(g.x, g.y, g.vx, g.vy, g.omega,
                                                         self.fixed)))

    def flow_scene(self):
        """The scene as the flow sees it once the flow origin is known: a flow whose depth
        is measured from the bottom (fluid.depth_from = "bottom") has its depth above the
        origin in fluid.depth, so that the log law, the flow table's intensities and the
        column's u* are of the one flow depth (coupling.flow_depth)."""
        s = self.scene
        if not self.blocks.fluid or s.fluid.depth_from == "origin" or self.y_origin is None:
            return s
        from .coupling import flow_depth
        return s.replace(**{"fluid.depth": flow_depth(s, self.grains.y, self.fixed,
                                                      self.y_origin)})

    def fluid_block(self, still: bool):
        """The fluid structure (drag and flow table); None when the scene has no fluid."""
        s = self.flow_scene()
        if not self.blocks.fluid:
            return None
        table = FlowTable(s, still=still)
        area = 0.5 * s.fluid.density * A2 * self.d**2
        return Fluid(table=table.table, y_lo=table.y_lo, inv_dy=1.0 / table.dy,
                     c_quad=area * s.fluid.cd_inf, c_lin=area * 24.0 * s.fluid.viscosity / self.d,
                     y0=0.0 if self.y_origin is None else self.y_origin,
                     gx=0.0 if still else s.slope_force)

    def advance(self, n_steps, t0, fluid, turb, column=None):
        """n_steps of the kernel; `column`: the two-way block (structures.Column), None
        in a one-way scene or stage."""
        status, done, culprit, value, self.pairs, rebuilds = self._advance(
            n_steps, t0, self.grains, self.pairs, self.law, self.friction, self.cap_n,
            self.cap_s, self.tally, self.weight, fluid, turb, self.collisions, self.bounds,
            self.threads, column)
        self.steps += done
        self.rebuilds += rebuilds
        return status, done, culprit, value

    # -- checkpoint -----------------------------------------------------------------------
    def state(self) -> dict:
        """Everything a resumed run needs to continue bit-identically."""
        out = {f"grain_{k}": a for k, a in self.grains._asdict().items()}
        out.update({f"pair_{k}": a for k, a in self.pairs._asdict().items()})
        out.update(rebuilds=self.rebuilds, steps=self.steps, bounds=np.array(self.bounds),
                   y_origin=np.nan if self.y_origin is None else self.y_origin)
        if self.turb is not None:  # the arrays; the key follows from the seed
            out.update({f"turb_{k}": a for k, a in self.turb._asdict().items() if k != "key"})
        if self.collisions is not None:
            out["collisions"] = self.collisions.count
        if self.tally is not None:
            out["cap_tally"] = self.tally
        if self.two_way is not None:
            out.update(self.two_way.state())
        return out

    def restore(self, saved: dict) -> dict:
        """Load a checkpoint; returns the entries that are not model state."""
        saved = dict(saved)
        for k, a in self.grains._asdict().items():
            a[:] = saved.pop(f"grain_{k}")
        dtypes = {k: a.dtype for k, a in empty_pairs()._asdict().items()}
        self.pairs = Pairs(**{k: saved.pop(f"pair_{k}").astype(dtypes[k], copy=False)
                              for k in Pairs._fields})
        self.rebuilds, self.steps = int(saved.pop("rebuilds")), int(saved.pop("steps"))
        self.bounds = Bounds(*(float(v) for v in saved.pop("bounds")))
        y0 = float(saved.pop("y_origin"))
        self.y_origin = None if np.isnan(y0) else y0
        if self.turb is not None:
            for k, a in self.turb._asdict().items():
                if k != "key":
                    a[:] = saved.pop(f"turb_{k}")
        if self.collisions is not None:
            self.collisions.count[:] = saved.pop("collisions")
        if self.tally is not None:
            self.tally[:] = saved.pop("cap_tally")
        if "column_u" in saved:
            self.start_two_way()
            self.two_way.restore(saved)
        return saved

    def start_two_way(self):
        """The fluid column of a two-way scene, at the start of its sheared run."""
        from .coupling import TwoWay
        if self.two_way is None:
            self.two_way = TwoWay(self.flow_scene(), self.grains, self.fixed, self.y_origin)

    def non_finite(self):
        """None where every force, spring, velocity, position and the kinetic energy are
        finite; else the first grain with a non-finite value (-1: a pair's or the sum's).
        The kernel checks positions and velocities; a NaN may start elsewhere (a force,
        a spring, an energy that overflows) and would otherwise finish as a run."""
        g, p = self.grains, self.pairs
        per_grain = (g.x, g.y, g.vx, g.vy, g.omega, g.fdx, g.fdy)
        bad = ~np.logical_and.reduce([np.isfinite(a) for a in per_grain])
        if bad.any():
            return int(np.argmax(bad))
        pairs_ok = all(np.isfinite(a).all() for a in (p.e_n, p.e_s, p.f_n, p.f_s))
        if not pairs_ok or not np.isfinite(self.kinetic_energy()):
            return -1
        return None

    # -- what a frame holds ------------------------------------------------------------
    def caps_record(self) -> dict | None:
        """The cap tally of the stage summed over the grains (kernel.TALLY), with the
        fractions it gives; None where the scene has no caps."""
        if self.tally is None:
            return None
        out = dict(zip(kernel.TALLY, (int(v) for v in self.tally.sum(axis=0))))
        steps, contacts = out["contact_steps"], out["contacts"]
        out.update(held_n_fraction=out["held_n_steps"] / steps if steps else None,
                   held_s_fraction=out["held_s_steps"] / steps if steps else None,
                   capped_contact_fraction=out["contacts_capped"] / contacts if contacts
                   else None)
        return out

    def live_contacts(self):
        """(i, j, f_n, f_s, e_n, e_s) of the pairs in contact."""
        p = self.pairs
        live = (p.active > 0) & (p.e_n > 0)
        return (p.i[live].astype(np.int64), p.j[live].astype(np.int64), p.f_n[live],
                p.f_s[live], p.e_n[live], p.e_s[live])

    def frame_columns(self, t):
        g, n = self.grains, self.n
        i, j = self.live_contacts()[:2]
        ncontact = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
        cols = dict(t=np.full(n, t), id=np.arange(n), x=g.x.copy(),
                    x_unwrapped=g.x + g.image * self.width, y=g.y.copy(),
                    vx=g.vx.copy(), vy=g.vy.copy(), omega=g.omega.copy(),
                    fixed=self.fixed.copy(), ncontact=ncontact, touched=g.touched.copy())
        if self.blocks.fluid:
            cols.update(fdx=g.fdx.copy(), fdy=g.fdy.copy())
        if self.collisions is not None:
            cols["collisions"] = self.collisions.count.copy()
            self.collisions.count[:] = 0
        g.touched[:] = 0
        return cols

    def _normals(self, i, j):
        """Unit normal (from i to j, minimum image) and centre distance of pairs."""
        g = self.grains
        dx = g.x[j] - g.x[i]
        dx -= self.width * np.round(dx / self.width)
        dy = g.y[j] - g.y[i]
        dist = np.hypot(dx, dy)
        return dx / dist, dy / dist, dist

    def contact_columns(self, t):
        """The contacts now. fn, fs in the pair's frame (n from i to j, t = (-n_y, n_x)):
        the force on i is -fn n - fs t, the torque on both -(d/2) fs (docs/model.md);
        e_n, e_s the springs (eqs. 7, 9), where the caps bind."""
        i, j, fn, fs, e_n, e_s = self.live_contacts()
        nx, ny, dist = self._normals(i, j)
        return dict(t=np.full(i.size, t), i=i, j=j, fn=fn, fs=fs,
                    fx=-fn * nx + fs * ny, fy=-fn * ny - fs * nx, overlap=self.d - dist,
                    e_n=e_n, e_s=e_s)

    def energy_columns(self, t):
        g = self.grains
        return energy_columns(t, g.vx, g.vy, g.omega, self.fixed, self.scene.mass,
                              self.scene.inertia)

    def kinetic_energy(self) -> float:
        return float(self.energy_columns(0.0)["ke"][0])

    def spring_energy(self):
        """Energy held in the contact springs; a pair not yet seen in contact holds
        kn * overlap from its first step on (the start of a new contact)."""
        p, c = self.pairs, self.scene.contact
        overlap = (self.d - self._normals(p.i, p.j)[2]).clip(0)
        en = np.where(p.active > 0, p.e_n, c.kn * overlap)
        energy = (en**2).sum() / (2.0 * c.kn)
        if self.scene.friction_on and c.ks > 0:
            energy += (p.e_s**2).sum() / (2.0 * c.ks)
        return float(energy)

    def mechanical_energy(self):
        """Kinetic, gravitational and spring energy: without a flow source it can only
        fall (the dashpots, slip and drag dissipate)."""
        return (self.kinetic_energy() + self.scene.weight * self.grains.y[~self.fixed].sum()
                + self.spring_energy())


def check_checkpoint(saved: dict, model: NativeModel, stages, path):
    """Every array of a checkpoint against what this scene's model holds (dtype, shape,
    index range, finiteness) before the kernel sees any: a crafted or damaged file is a
    RunDirError naming the entry, never a crash in compiled code."""
    n = model.n

    def bad(name, what):
        raise RunDirError(f"{path} is damaged: {name} {what}; rerun without --resume")

    def entry(name, shape=None, kinds="f"):
        if name not in saved:
            bad(name, "is missing")
        a = np.asarray(saved[name])
        if a.dtype.kind not in kinds:
            bad(name, f"has dtype {a.dtype}")
        if shape is not None and a.shape != shape:
            bad(name, f"has shape {a.shape}, not {shape}")
        return a

    def finite(name, a, allow=()):
        ok = np.isfinite(a)
        if "-inf" in allow:
            ok |= np.isneginf(a)
        if "nan" in allow:
            ok |= np.isnan(a)
        if not ok.all():
            bad(name, "holds a value that is not finite")

    for k, a in model.grains._asdict().items():
        b = entry(f"grain_{k}", a.shape, "f" if a.dtype.kind == "f" else "iu")
        if a.dtype.kind == "f":
            finite(f"grain_{k}", b)
        elif k == "image" and (np.abs(b) > 2**40).any():
            bad("grain_image", "holds an image count out of range")
        elif k == "touched" and ((b < 0) | (b > 1)).any():
            bad("grain_touched", "holds a flag other than 0 or 1")
    i = entry("pair_i", kinds="iu")
    if i.ndim != 1:
        bad("pair_i", f"has shape {i.shape}")
    m = i.size
    for k in Pairs._fields:
        kinds = "iu" if k in ("i", "j", "active", "apart") else "f"
        b = entry(f"pair_{k}", (m,), kinds)
        if kinds == "f":
            finite(f"pair_{k}", b)
        elif k == "active" and ((b < 0) | (b > 2)).any():
            bad("pair_active", "holds a flag other than 0, 1 or 2")
        elif k == "apart" and ((b < 0) | (b > 1)).any():
            bad("pair_apart", "holds a flag other than 0 or 1")
    j = entry("pair_j", (m,), "iu")
    if m and not ((i >= 0) & (i < j) & (j < n)).all():
        bad("pair_i, pair_j", f"name a grain outside 0..{n - 1} (or i >= j)")
    for name in ("rebuilds", "steps", "stage", "done"):
        v = entry(name, (), "iu")
        if v < 0:
            bad(name, "is negative")
    stage = int(saved["stage"])
    if stage >= len(stages) or int(saved["done"]) > stages[stage].steps:
        bad("stage, done", f"= ({stage}, {int(saved['done'])}) are past this scene's stages")
    bounds = entry("bounds", (3,))
    finite("bounds", bounds, allow=("-inf",))
    if not (bounds[:2] > 0).all():
        bad("bounds", "are not positive")
    finite("y_origin", entry("y_origin", ()), allow=("nan",))
    finite("energy_guard", entry("energy_guard", (len(EnergyGuard.FIELDS),)), allow=("nan",))
    wall = entry("wall", ())
    finite("wall", wall)
    if "compile" in saved:  # optional: a checkpoint without it resumes with 0 s of compile
        finite("compile", entry("compile", ()))
    if model.turb is not None:
        for k, a in model.turb._asdict().items():
            if k == "key":
                continue
            b = entry(f"turb_{k}", a.shape, "iu" if k == "counter" else "f")
            if k == "counter":
                if (b < 0).any():
                    bad("turb_counter", "is negative")
            else:
                finite(f"turb_{k}", b, allow=("-inf",) if k == "t_next" else ())
    if model.collisions is not None:
        if (entry("collisions", (n,), "iu") < 0).any():
            bad("collisions", "is negative")
    if model.tally is not None:
        if (entry("cap_tally", model.tally.shape, "iu") < 0).any():
            bad("cap_tally", "is negative")
    for name in sorted(k for k in saved if k.startswith("column_")):  # the fluid column's
        a = entry(name, kinds="fiu")
        finite(name, a)
        if name == "column_into" and not 0 <= int(a) < 10**9:
            bad(name, "is out of range")


class EnergyGuard:
    """Where nothing feeds energy in (packing, still water, no fluid), the mechanical
    energy (kinetic + gravitational + springs) can only fall: dashpots, slip and drag
    dissipate. A leapfrog past its limit gains energy before any other bound is reached.

    While grains move, the energy may not rise above its start by more than ENERGY_SLACK
    of a scale that covers the kinetic and spring energy at the start and the potential
    the grains could release falling to the floor (the energy of the half-step
    velocities is only that accurate while grains collide). Once the bed has settled (no
    loose grain faster than SETTLED_SPEED for SETTLED_TIME), the reference is the lowest
    energy since and the slack SETTLED_SLACK of the kinetic and spring energy then (the
    energy of a vibrating bed, measured at staggered times, swings by a fraction of it):
    a settled bed that gains energy is caught long before its grains move fast. A grain
    faster than SETTLED_SPEED again (a rearrangement) unsettles it."""

    FIELDS = ("reference", "scale", "quiet_since", "settled", "settled_reference",
              "settled_scale")

    def __init__(self, model: NativeModel, t: float, state=None):
        self.model = model
        if state is not None:
            for name, value in zip(self.FIELDS, state):
                setattr(self, name, float(value))
            self.settled = bool(self.settled)
            return
        floor = model.bounds.floor
        drop = 0.0
        if np.isfinite(floor):
            drop = model.scene.weight * (model.grains.y[~model.fixed] - floor).clip(0).sum()
        self.reference = model.mechanical_energy()
        self.scale = model.kinetic_energy() + model.spring_energy() + drop + 1e-12
        self.quiet_since, self.settled = np.nan, False
        self.settled_reference = self.settled_scale = np.nan
        self.gain(t)

    def gain(self, t: float) -> float:
        """The energy gained beyond the slack at time t (J); 0.0 where within it."""
        m = self.model
        energy = m.mechanical_energy()
        if float(m.energy_columns(t)["vmax"][0]) >= SETTLED_SPEED:
            self.quiet_since, self.settled = np.nan, False
        elif np.isnan(self.quiet_since):
            self.quiet_since = t
        elif not self.settled and t - self.quiet_since >= SETTLED_TIME:
            self.settled = True
            self.settled_reference = energy
            self.settled_scale = m.kinetic_energy() + m.spring_energy() + 1e-30
        if self.settled:
            self.settled_reference = min(self.settled_reference, energy)
            gained, slack = energy - self.settled_reference, SETTLED_SLACK * self.settled_scale
        else:
            gained, slack = energy - self.reference, ENERGY_SLACK * self.scale
        return gained if gained > slack else 0.0

    def state(self) -> np.ndarray:
        return np.array([float(getattr(self, name)) for name in self.FIELDS])


def _blow_up_message(scene, t, status, culprit, value):
    ok, worst = verdict(scene)
    what = kernel.STATUS[status]
    unit = {kernel.OVERLAP: " m", kernel.SPEED: " m/s", kernel.LEFT: " m",
            kernel.ENERGY: " J"}.get(status, "")
    who = f"particle {culprit}" if culprit >= 0 else "the system"
    cause = (f"time.dt = {scene.time.dt:g} s is past {describe(worst)}; reduce time.dt"
             if not ok else f"time.dt = {scene.time.dt:g} s is within {describe(worst)}; check "
             f"the forcing (fluid.shields) and the contact constants")
    return (f"blow-up at t = {t:.6g} s: {who} shows {what} ({value:.3g}{unit}); "
            f"{cause}")


NAME = "native"
OPTIONS = {"threads": "OpenMP threads of the kernel (results bit-identical to one thread)",
           "resume": "continue the stopped run in `out` from its last checkpoint"}


def run(scene: Scene, out, force=False, overwrite=False, progress=False, resume=False,
        threads: int = 1):
    """The native engine's run (bedload.engines.run)."""
    forced = require_stable(scene, force, native=True)
    if not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
        raise BedloadError(f"threads = {threads}: this machine offers 1 to "
                           f"{numba.config.NUMBA_NUM_THREADS}")
    model = NativeModel(scene, threads=threads)
    meta = dict(engine="native", engine_version=f"bedload {__version__}, numba {numba.__version__}",
                dt=scene.time.dt, n_particles=model.n, steps=0, threads=threads,
                y_origin=model.y_origin, forced=forced)
    writer = ResultWriter(out, scene, meta, overwrite=overwrite, resume=resume)
    with _Interrupts() as interrupts:
        try:
            driver = _Driver(scene, model, writer, progress, interrupts)
        except BaseException:
            writer.abandon()  # a refused checkpoint leaves the run as it was
            raise
        try:
            driver.run()
        except BaseException as exc:
            if not isinstance(exc, (BlowUpError, InterruptedRun)):
                try:
                    writer.close("failed", error=f"{type(exc).__name__}: {exc}")
                except RunDirError:
                    pass  # the disk that failed may refuse the last words too
            raise
    return open_result(out)


class _Driver:
    """Steps the model frame by frame through the stages, recording and checkpointing."""

    def __init__(self, scene, model, writer, progress, interrupts):
        self.scene, self.model, self.writer, self.interrupts = scene, model, writer, interrupts
        self.schedule = schedule(scene)
        self.stages = self.schedule.stages
        self.position = (0, 0)  # (stage index, steps done in it)
        self.guard = None
        self.wall_before = 0.0
        self.compile_s = 0.0  # of wall: the kernels compiled or loaded from the cache
        if writer.resumed is not None:
            self._restore(writer.resumed)
        self.bar = _progress_bar(self.schedule.n_total, progress)
        self.frames_buffered = 0
        self.last_flush = wallclock.perf_counter()

    def _restore(self, saved):
        check_checkpoint(saved, self.model, self.stages, self.writer.dir / CHECKPOINT)
        extra = self.model.restore(saved)
        self.writer.continue_resumed()
        self.position = (int(extra["stage"]), int(extra["done"]))
        guard = extra["energy_guard"]
        self.guard = None if np.isnan(guard[0]) else EnergyGuard(self.model, 0.0, guard)
        self.wall_before = float(extra["wall"])
        self.compile_s = float(extra.get("compile", 0.0))

    def record(self, t):
        m, w = self.model, self.writer
        w.add("frames", m.frame_columns(t))
        w.add("energy", m.energy_columns(t))
        if self.scene.output.contacts:
            w.add("contacts", m.contact_columns(t))
        self.frames_buffered += 1
        now = wallclock.perf_counter()
        if self.frames_buffered >= FLUSH_FRAMES or now - self.last_flush > FLUSH_SECONDS:
            self.checkpoint()

    def checkpoint(self):
        """Flush the chunks, then save the state they end at (a resume starts there)."""
        self.writer.flush()
        guard = self.guard.state() if self.guard is not None else \
            np.full(len(EnergyGuard.FIELDS), np.nan)
        self.writer.checkpoint(self.model.state(), stage=self.position[0],
                               done=self.position[1], energy_guard=guard, wall=self.wall(),
                               compile=self.compile_s)
        self.frames_buffered, self.last_flush = 0, wallclock.perf_counter()

    def wall(self):
        return self.wall_before + wallclock.perf_counter() - self.started

    def run(self):
        scene, model, writer, sched = self.scene, self.model, self.writer, self.schedule
        self.started = wallclock.perf_counter()
        first_stage, done = self.position
        if writer.resumed is None:
            self.record(sched.time(self.stages[0], 0))
        for index in range(first_stage, len(self.stages)):
            stage = self.stages[index]
            still = stage.still
            if not still and model.y_origin is None:
                model.y_origin = surface_origin(model.grains.y, model.fixed, scene)
                writer.write_meta(y_origin=model.y_origin)
            fluid = model.fluid_block(still)
            turb = model.turb if model.blocks.at(stage).turbulence else None
            coupled = None  # the fluid column's coupling.TwoWay in a two-way stage
            if model.blocks.at(stage).two_way:
                model.start_two_way()
                coupled = model.two_way
            if index != first_stage or writer.resumed is None:
                done = 0
                if model.tally is not None:
                    model.tally[:] = 0
                self.guard = EnergyGuard(model, stage.t_start) if still or not scene.flow_on \
                    else None
            # no steps: the stage's kernel compiled or loaded from the cache, timed apart,
            # so that a first run's speed is the stepping's
            clock = wallclock.perf_counter()
            model.advance(0, sched.time(stage, done), fluid, turb,
                          None if coupled is None else coupled.block)
            compiled = wallclock.perf_counter() - clock
            self.compile_s += compiled
            stage_clock, stage_from = wallclock.perf_counter(), done
            for chunk in sched.chunks(stage, done):
                if coupled is None:
                    status, ran, culprit, value = model.advance(
                        chunk, sched.time(stage, done), fluid, turb)
                else:
                    status, ran, culprit, value = coupled.advance(
                        model, chunk, sched.time(stage, done), fluid, turb)
                done += ran
                self.position = (index, done)
                if self.bar is not None:
                    self.bar.update(ran)
                t = sched.time(stage, done)
                if status == kernel.OK:
                    culprit = model.non_finite()
                    if culprit is not None:
                        status, value = kernel.NAN, np.nan
                if status == kernel.OK and self.guard is not None:
                    gain = self.guard.gain(t)
                    if gain > 0.0:
                        status, culprit, value = kernel.ENERGY, -1, gain
                self.record(t)
                if status != kernel.OK:
                    msg = _blow_up_message(scene, t, status, culprit, value)
                    self._close("blown-up", error=msg)
                    raise BlowUpError(msg)
                if self.interrupts.caught:
                    self.checkpoint()
                    self._close("interrupted")
                    raise InterruptedRun(f"interrupted at t = {t:.6g} s; continue with "
                                         f"bedload run --resume {writer.dir}")
            self._time_stage(stage.name, done - stage_from, wallclock.perf_counter() - stage_clock,
                             compiled)
            if still:
                writer.write_meta(packing=packing_record(scene.time.packing,
                                                         model.energy_columns(0.0)))
        stepping = self.wall() - self.compile_s
        if model.two_way is not None:
            writer.write_meta(two_way=model.two_way.record())
        self._close("finished", rebuilds=model.rebuilds,
                    ns_per_particle_step=1e9 * stepping / max(1, model.steps * model.n))

    def _time_stage(self, name, steps, wall, compiled):
        """Wall time of a stage's steps in this process, frames and chunks included, and
        apart from it the time its kernel took to compile or load."""
        stages = dict(self.writer.meta.get("stages", {}))
        stages[name] = dict(steps=steps, wall_s=wall, compile_s=compiled, ns_per_particle_step=(
            1e9 * wall / (steps * self.model.n) if steps else None))
        caps = self.model.caps_record()
        if caps is not None:
            stages[name]["caps"] = caps
        self.writer.write_meta(stages=stages)

    def _close(self, status, **extra):
        if self.bar is not None:
            self.bar.close()
        self.writer.close(status, steps=self.model.steps, wall_time_s=self.wall(),
                          compile_s=self.compile_s, **extra)


class _Interrupts:
    """Turns Ctrl-C, SIGTERM (a batch scheduler's notice) and SIGHUP (a closed terminal)
    into a flag the driver checks between frames, so the state it checkpoints is whole."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __enter__(self):
        self.caught = False
        self._previous = {}
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._catch) for s in self.SIGNALS}
        return self

    def _catch(self, signum, frame):
        self.caught = True

    def __exit__(self, *exc):
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        return False


def _progress_bar(total_steps, wanted):
    if not wanted or not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    # delay: a run shorter than a few seconds shows no bar at all
    return tqdm(total=total_steps, unit="step", unit_scale=True, leave=False, delay=3.0)
