"""What YADE and LIGGGHTS share: the numbers a scene renders to, the templates, the
subprocess runner and the reader of their output (docs/engines.md).

Both engines write LAMMPS-style dump files (one for frames, one for contacts) with
the same column names, so one reader turns either into the Result format of
bedload.results. The engine modules (yade.py, liggghts.py) only say how to render
their input, how to start the engine and how it names its columns.
"""

from __future__ import annotations

import functools
import io
import math
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import jinja2
import numpy as np

from .._version import __version__
from ..build import initial_bodies, surface_origin
from ..errors import BedloadError, BlowUpError, EngineError, RunDirError
from ..constants import A2, A3, NEZU_U, SKIN, TURBULENT_SIGMAS
from ..flow import FlowTable
from ..results import (FLUSH_FRAMES, ResultWriter, atomic_write, energy_columns, open_result,
                       packing_record)
from ..scene import Scene
from ..stability import require_stable, restitution

FRAMES_DUMP = "frames.dump"
CONTACTS_DUMP = "contacts.dump"
ORIGIN_FILE = "y_origin.txt"
FLOW_FILE = "flow_table.txt"
LOG_TAIL = 20  # lines of the engine's log quoted in an error
HEADROOM = 10.0  # d above the highest start position (plus the water depth) kept free
# default time limit: a start-up allowance plus, per step, a fixed cost (LIGGGHTS parses
# its atom-style formulas every step, YADE runs Python every step) and a cost per
# particle, each about ten times the slowest measured (docs/engines.md)
TIMEOUT_BASE = 120.0  # s
TIMEOUT_PER_STEP = 3e-3  # s
TIMEOUT_PER_UPDATE = 2e-5  # s per particle-step
ORIGIN_TOLERANCE = 1e-9  # m: the engine's flow origin against build.surface_origin
# LAMMPS (and so LIGGGHTS) keeps a periodic image count in 10 bits a dimension of a 32-bit
# integer: ix runs from -512 to 511 and wraps around past either end
IMAGE_PERIOD = 1024


# -- the numbers a scene renders to ---------------------------------------------------
@dataclass
class Plan:
    """Everything both templates need, derived once from the scene (SI units)."""

    scene: Scene
    d: float
    width: float
    bodies: list  # dicts: id, x (in [0, width)), ix (periodic image), y, vx, vy, omega, fixed
    y_lo: float  # lowest and highest elevation of the engine's domain
    y_hi: float
    density: float  # sigma + C_M rho: the translational inertia of eq. 1 as a density
    g_eff: float  # gravity that, acting on that inertia, gives the submerged weight (eq. 2)
    n_pack: int  # steps of the packing stage (0: none)
    n_shear: int  # steps of the sheared run
    every: int  # steps between saved frames
    drag_quad: float  # 1/2 rho A2 d^2 C_Dinf: the quadratic drag coefficient (eqs. 1, 4)
    drag_lin: float  # 1/2 rho A2 d^2 24 nu / d: the Stokes part (eq. 4)
    flow: FlowTable | None  # the sheared flow felt by a grain (bedload.flow)
    y_origin: float | None  # fixed flow origin of explicit scenes; None: after packing
    blocks: dict  # which blocks of the templates the scene needs, by name

    @property
    def n_total(self) -> int:
        return self.n_pack + self.n_shear


def plan(scene: Scene) -> Plan:
    b = initial_bodies(scene)
    d, width = scene.particles.diameter, scene.width
    image = np.floor_divide(b.x, width)
    bodies = [dict(id=k, x=float(b.x[k] - image[k] * width), ix=int(image[k]), y=float(b.y[k]),
                   vx=float(b.vx[k]), vy=float(b.vy[k]), omega=float(b.omega[k]),
                   fixed=bool(b.fixed[k])) for k in range(len(b))]
    dt = scene.time.dt
    n_pack = round(scene.time.packing / dt) if not scene.explicit else 0
    n_shear = round(scene.time.duration / dt)
    fl = scene.fluid
    sigma = scene.particles.density
    rho = fl.density if scene.fluid_on else 0.0
    c_m = fl.added_mass if scene.fluid_on else 0.0
    density = sigma + c_m * rho
    g_eff = scene.run.gravity * (sigma - rho) / density
    # the engines' domain in y: a bed keeps the water depth free above its top grain; free
    # bodies get the distance the fastest could cover, falling or carried by turbulence
    span = (n_pack + n_shear) * dt
    if scene.explicit:
        speed = max(abs(o["vy"]) for o in bodies) + TURBULENT_SIGMAS * NEZU_U * (
            scene.shear_velocity if scene.turbulence_on else 0.0)
        below = above = speed * span + 0.5 * g_eff * span**2
    else:
        below, above = 0.0, fl.depth
    y_lo = float(b.y.min()) - d - below
    y_hi = float(b.y.max()) + above + HEADROOM * d
    area = 0.5 * fl.density * A2 * d * d
    blocks = dict(
        fixed=bool(b.fixed.any()), packing=n_pack > 0,
        gravity=scene.run.gravity > 0, fluid=scene.fluid_on, added_mass=scene.fluid_on,
        turbulence=scene.turbulence_on, friction=scene.friction_on,
        origin=scene.fluid_on and not scene.explicit, contacts=scene.output.contacts)
    return Plan(scene=scene, d=d, width=width, bodies=bodies, y_lo=y_lo, y_hi=y_hi,
                density=density, g_eff=g_eff, n_pack=n_pack, n_shear=n_shear,
                every=max(1, round(scene.output.every / dt)),
                drag_quad=area * fl.cd_inf, drag_lin=area * 24.0 * fl.viscosity / d,
                flow=FlowTable(scene) if scene.fluid_on else None,
                y_origin=fl.origin if scene.explicit else None, blocks=blocks)


# -- templates --------------------------------------------------------------------------
def _number(value) -> str:
    """A float as the shortest text that reads back to the same double."""
    return repr(float(value))


def environment() -> jinja2.Environment:
    """Templates ship inside the package (bedload/templates, a link to the top-level
    templates/ in a checkout), so a wheel and an editable install both find them."""
    env = jinja2.Environment(loader=jinja2.PackageLoader("bedload", "templates"),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True)
    env.filters["num"] = _number
    env.filters["g10"] = lambda value: f"{float(value):.10g}"
    return env


def header(engine: str, scene: Scene) -> str:
    """The comment lines every generated file starts with (templates/common/header.j2)."""
    return environment().get_template("common/header.j2").render(
        version=__version__, scene_hash=scene.hash, engine=engine)


def render(engine: str, files: dict, context: dict, out_dir) -> list[Path]:
    """Render templates/<engine>/<template> to out_dir/<name> for each name: template."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise EngineError(f"cannot create {out_dir}: {exc.strerror}") from None
    env = environment()
    scene = context["plan"].scene
    context = dict(context, version=__version__, scene_hash=scene.hash, engine=engine)
    paths = []
    for name, template in files.items():
        path = out_dir / name
        write_input(path, env.get_template(f"{engine}/{template}").render(**context))
        paths.append(path)
    return paths


def write_flow_table(p: Plan, out_dir, engine: str) -> Path:
    """The flow table beside the generated input (YADE's script and LIGGGHTS' fluid fix
    interpolate it): numbers, not text, written by numpy at full precision."""
    table = np.column_stack([p.flow.y, p.flow.table])
    path = Path(out_dir) / FLOW_FILE
    columns = ("# columns: flow elevation (m), U_e (m/s), s_u phi, s_v phi (m/s), gamma, "
               "sqrt(1 - gamma^2), renewal time (s)")
    text = io.StringIO()
    np.savetxt(text, table, fmt="%.17g", header=header(engine, p.scene) + columns, comments="")
    write_input(path, text.getvalue())
    return path


def write_input(path: Path, text: str):
    """An input file of the engine, written atomically: a link planted under its name in
    a run directory is replaced, never written through."""
    try:
        atomic_write(Path(path), lambda fh: fh.write(text.encode()))
    except RunDirError as exc:
        raise EngineError(str(exc)) from None


# -- running ----------------------------------------------------------------------------
def require(path_or_name: str, package: str, what: str) -> str:
    """The full path of an executable, or an EngineError naming the Debian package."""
    found = shutil.which(path_or_name)
    if found is None:
        raise EngineError(f"{what} not found ('{path_or_name}'); install the Debian package "
                          f"'{package}' (apt-get install {package})")
    return found


def log_tail(path: Path, lines: int = LOG_TAIL) -> str:
    try:
        text = path.read_text(errors="replace").rstrip().splitlines()
    except OSError:
        return "(no log)"
    return "\n".join(text[-lines:]) or "(empty log)"


# OpenMPI, which LIGGGHTS links, would open TCP listeners on every interface: the byte
# transfer layer between ranks, the daemon's out-of-band channel and PMIx's tool port. A
# run is on one machine, so ranks talk through shared memory and PMIx on loopback. The
# out-of-band channel of OpenMPI 4 binds every interface whatever its settings say (a
# socket scan of a run showed it): hence the run's own network namespace (isolated).
MPI_ENVIRONMENT = {
    "OMPI_MCA_btl": "self,vader",
    "OMPI_MCA_btl_tcp_if_include": "lo",
    "OMPI_MCA_oob_tcp_if_include": "lo",
    "PMIX_MCA_ptl_tcp_if_include": "lo",
    "PMIX_MCA_ptl_tcp_remote_connections": "0",
}


ISOLATE = Path(__file__).with_name("isolate.py")


@functools.lru_cache(maxsize=1)
def network_namespace() -> str | None:
    """None where an engine can be started in a network namespace of its own
    (bedload/engines/isolate.py); else why not. Asked once per process."""
    try:
        done = subprocess.run([sys.executable, "-I", str(ISOLATE), shutil.which("true")
                               or "/bin/true"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return str(exc)
    return None if done.returncode == 0 else (done.stderr.strip() or f"exit {done.returncode}")


def isolated(argv: list) -> tuple[list, str]:
    """argv started in its own network namespace where the system allows one, and what
    the run's network is (meta.json's `network`)."""
    why = network_namespace()
    if why is None:
        return [sys.executable, "-I", str(ISOLATE)] + list(argv), "none (loopback only)"
    return list(argv), f"shared with the machine ({why}); MPI kept on loopback"


def engine_environment(**extra) -> dict:
    """The environment of an engine's process: this one's, with MPI kept on the machine
    and the engine's own settings (extra)."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("OMPI_MCA_btl", "OMPI_MCA_oob", "PMIX_MCA_ptl"))}
    env.update(MPI_ENVIRONMENT)
    env.update(extra)
    return env


def default_timeout(p: Plan) -> float:
    return TIMEOUT_BASE + (TIMEOUT_PER_STEP + TIMEOUT_PER_UPDATE * len(p.bodies)) * p.n_total


def execute(argv: list, cwd: Path, log: Path, timeout: float, env: dict, name: str,
            package: str) -> float:
    """Run argv in cwd with stdout and stderr into log; returns the wall time. A
    non-zero exit or the time limit is an EngineError quoting the log's tail. The engine
    gets its own process group so that a time-out ends mpirun's ranks as well."""
    start = wallclock.perf_counter()
    log.unlink(missing_ok=True)  # a link planted under the log's name goes, not its target
    with open(log, "xb") as out:
        try:
            proc = subprocess.Popen(argv, cwd=cwd, stdout=out, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, env=env, start_new_session=True)
        except OSError as exc:
            raise EngineError(f"{name} could not start ({argv[0]}: {exc.strerror}); "
                              f"install the Debian package '{package}'") from None
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            raise EngineError(f"{name} timed out after {timeout:g} s (log {log}):\n"
                              f"{log_tail(log)}") from None
        except BaseException:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            raise
    if code != 0:
        raise EngineError(f"{name} failed with exit code {code} (log {log}):\n{log_tail(log)}")
    return wallclock.perf_counter() - start


# -- reading ----------------------------------------------------------------------------
def snapshots(path: Path, rename: dict):
    """The snapshots of a LAMMPS-style dump (atoms or local entries), one at a time, as
    (timestep, {column: array}); column names go through `rename`, then lose a c_/f_/v_
    prefix. A snapshot written twice in a row (a stage boundary) is given once."""
    try:
        fh = open(path)
    except OSError as exc:
        raise EngineError(f"engine output {path} cannot be read: {exc.strerror}") from None
    last = None
    with fh:
        lines = iter(fh)
        try:
            for line in lines:
                if not line.startswith("ITEM: TIMESTEP"):
                    raise ValueError(f"expected 'ITEM: TIMESTEP', read {line[:40]!r}")
                step = int(_next(lines))
                _next(lines)
                count = int(_next(lines))
                line = _next(lines)
                while not line.startswith(("ITEM: ATOMS", "ITEM: ENTRIES")):
                    line = _next(lines)
                names = [_column(n, rename) for n in line.split()[2:]]
                rows = [_next(lines).split() for _ in range(count)]
                data = np.array(rows, dtype=float).reshape(count, len(names))
                if step != last:
                    yield step, {n: data[:, c] for c, n in enumerate(names)}
                last = step
        except ValueError as exc:
            raise EngineError(f"engine output {path} is unreadable: {exc}") from None


def _next(lines) -> str:
    try:
        return next(lines)
    except StopIteration:
        raise ValueError("the last snapshot is cut short") from None


def _column(name: str, rename: dict) -> str:
    name = rename.get(name, name)
    return name[2:] if name[:2] in ("c_", "f_", "v_") else name


@dataclass
class Reader:
    """Turns the dumps of one run into frames, contacts and energy (bedload.results)."""

    plan: Plan
    inertia: float  # the rotational inertia the engine integrates (for the energy)
    # the last frame's image counts as dumped, and the wraps of each since the first
    last_image: np.ndarray | None = field(default=None, init=False)
    wraps: np.ndarray | None = field(default=None, init=False)

    def images(self, ix: np.ndarray) -> np.ndarray:
        """Image counts continued past the engine's wrap-around (IMAGE_PERIOD): a grain
        crosses far fewer than IMAGE_PERIOD / 2 seams between two frames, so a larger
        jump is a wrap. Frames come in order, once (collect)."""
        ix = ix.astype(np.int64)
        if self.last_image is None:
            self.wraps = np.zeros_like(ix)
        else:
            self.wraps -= np.rint((ix - self.last_image) / IMAGE_PERIOD).astype(np.int64)
        self.last_image = ix
        return ix + IMAGE_PERIOD * self.wraps

    def frames(self, snapshot: dict, t: float) -> dict:
        p = self.plan
        order = np.argsort(snapshot["id"])
        col = {k: v[order] for k, v in snapshot.items()}
        n = len(p.bodies)
        ids = col["id"].astype(np.int64) - 1  # dumps count from 1, results from 0
        if not np.array_equal(ids, np.arange(n)):
            raise EngineError(f"frame at t = {t:g} s holds {ids.size} of {n} particles")
        x = col["x"] - p.width * np.floor(col["x"] / p.width)
        cols = dict(t=np.full(n, t), id=ids, x=x,
                    x_unwrapped=col["x"] + self.images(col["ix"]) * p.width,
                    y=col["y"], vx=col["vx"], vy=col["vy"], omega=col["omegaz"],
                    fixed=np.array([o["fixed"] for o in p.bodies]),
                    ncontact=col["ncontact"].astype(np.int64), touched=col["touched"] > 0)
        if p.blocks["fluid"]:
            cols.update(fdx=col["fdx"], fdy=col["fdy"])
        return cols

    def contacts(self, entries: dict, frame: dict, t: float) -> dict:
        """Contact forces (fx, fy: on i, by j) with fn, fs split as the native model
        does: n from i to j, t = (-n_y, n_x), force on i = -fn n - fs t."""
        i = entries["i"].astype(np.int64) - 1
        j = entries["j"].astype(np.int64) - 1
        fx, fy = entries["fx"], entries["fy"]
        dx = frame["x"][j] - frame["x"][i]
        dx -= self.plan.width * np.round(dx / self.plan.width)
        dy = frame["y"][j] - frame["y"][i]
        dist = np.hypot(dx, dy)
        nx, ny = dx / dist, dy / dist
        nan = np.full(i.size, np.nan)  # the engines' springs have no caps to report
        return dict(t=np.full(i.size, t), i=i, j=j, fn=-(fx * nx + fy * ny),
                    fs=fx * ny - fy * nx, fx=fx, fy=fy, overlap=self.plan.d - dist,
                    e_n=nan, e_s=nan)

    def energy(self, frame: dict, t: float) -> dict:
        return energy_columns(t, frame["vx"], frame["vy"], frame["omega"], frame["fixed"],
                              self.plan.density * A3 * self.plan.d ** 3, self.inertia)


def read_origin(p: Plan, work: Path, packed: dict) -> float:
    """The flow origin: fixed for explicit scenes; for a bed, bedload.build.surface_origin
    of the packed frame, checked against the value the engine used for its drag."""
    if p.y_origin is not None:
        return p.y_origin
    ours = surface_origin(packed["y"], packed["fixed"], p.scene)
    if not p.blocks["origin"]:
        return ours
    try:
        theirs = float((work / ORIGIN_FILE).read_text().split()[-1])
    except (OSError, ValueError, IndexError):
        raise EngineError(f"the engine wrote no flow origin ({work / ORIGIN_FILE})") from None
    if abs(theirs - ours) > ORIGIN_TOLERANCE:
        raise EngineError(f"the engine's flow origin {theirs!r} m differs from the packed "
                          f"bed's surface {ours!r} m (bedload.build.surface_origin)")
    return theirs


def collect(p: Plan, reader: Reader, work: Path, writer: ResultWriter, rename: dict) -> dict:
    """Read the dumps into the writer, frame by frame, flushing a chunk every
    FLUSH_FRAMES frames; returns meta updates (flow origin, packing state)."""
    expected = frame_steps(p)
    contacts = snapshots(work / CONTACTS_DUMP, rename) if p.blocks["contacts"] else None
    meta, count = {}, 0
    for step, snap in snapshots(work / FRAMES_DUMP, rename):
        if count >= len(expected) or step != expected[count]:
            raise EngineError(f"engine output {work / FRAMES_DUMP} holds a frame at step "
                              f"{step} where the schedule has "
                              f"{expected[count] if count < len(expected) else 'none'}")
        t = frame_time(p, step)
        frame = reader.frames(snap, t)
        energy = reader.energy(frame, t)
        state = ("x", "y", "vx", "vy", "omega") + (("fdx", "fdy") if "fdx" in frame else ())
        if not all(np.isfinite(frame[k]).all() for k in state) or \
                not all(np.isfinite(v).all() for v in energy.values()):
            raise BlowUpError(f"the engine's state is not finite at t = {t:.6g} s; "
                              f"reduce time.dt (bedload check)")
        writer.add("frames", frame)
        writer.add("energy", energy)
        if contacts is not None:
            writer.add("contacts", reader.contacts(_entries_at(contacts, step), frame, t))
        if step == p.n_pack:
            meta.update(_packed(p, reader, work, frame))
        count += 1
        if count % FLUSH_FRAMES == 0:
            writer.flush()
    if count != len(expected):
        raise EngineError(f"engine output {work / FRAMES_DUMP} holds {count} frames, the "
                          f"schedule {len(expected)}")
    return meta


def _entries_at(contacts, step: int) -> dict:
    for at, entries in contacts:
        if at == step:
            return entries
        raise EngineError(f"the contact output has step {at} where the frames have {step}")
    raise EngineError(f"the contact output ends before step {step}")


def _packed(p: Plan, reader: Reader, work: Path, frame: dict) -> dict:
    """Meta of the frame that ends the packing (or starts an explicit scene)."""
    meta = dict(y_origin=read_origin(p, work, frame))
    if p.n_pack:
        meta["packing"] = packing_record(p.scene.time.packing, reader.energy(frame, 0.0))
    return meta


def frame_time(p: Plan, step: int) -> float:
    """Time of the state after `step` steps, computed as the native model does: from the
    start of its stage (t = 0 at the start of the sheared run)."""
    dt = p.scene.time.dt
    if p.n_pack and step <= p.n_pack:
        return -p.scene.time.packing + step * dt
    return (step - p.n_pack) * dt


def frame_steps(p: Plan) -> list[int]:
    """Steps at which frames are saved, as the native model saves them: every
    `output.every` from the start of each stage, and at the end of each stage."""
    steps = []
    for start, n in ((0, p.n_pack), (p.n_pack, p.n_shear)):
        steps += [start + k for k in range(0, n, p.every)] + [start + n]
    return sorted(set(steps))


# -- one engine run ---------------------------------------------------------------------
def run_engine(module, scene: Scene, out, force=False, overwrite=False, parallel: int = 1,
               timeout: float | None = None, **options):
    """Render `scene` for the engine `module` into `out`, run it there on `parallel`
    threads or ranks, read its output into the Result format; returns the Result.
    `options`: the engine's own (LIGGGHTS: route), passed to its command and arguments
    and recorded in meta.json."""
    forced = require_stable(scene, force)
    if parallel < 1:
        raise EngineError(f"{module.TITLE} needs at least 1 thread or rank, got {parallel}")
    if timeout is not None and not (isinstance(timeout, (int, float)) and math.isfinite(timeout)
                                    and timeout > 0):
        raise BedloadError(f"timeout = {timeout!r}: must be a finite number of seconds > 0")
    p = plan(scene)
    argv, env = module.command(parallel, **options)  # a missing engine fails before the dir
    argv, network = isolated(argv)
    limit = default_timeout(p) if timeout is None else float(timeout)
    meta = dict(engine=module.NAME, engine_version=None, dt=scene.time.dt,
                n_particles=len(p.bodies), steps=p.n_total, y_origin=p.y_origin,
                forced=forced, parallel=parallel, timeout_s=limit,
                command=argv, network=network, log=module.LOG, bedload_version=__version__,
                **options)
    writer = ResultWriter(out, scene, meta, overwrite=overwrite)
    work = writer.dir
    try:
        for stale in (FRAMES_DUMP, CONTACTS_DUMP, ORIGIN_FILE):
            (work / stale).unlink(missing_ok=True)
        inputs = module.render_inputs(p, work)
        writer.write_meta(inputs=[f.name for f in inputs])
        wall = execute(argv + module.arguments(inputs, **options), work, work / module.LOG,
                       limit, env, module.TITLE, module.PACKAGE)
        writer.write_meta(engine_version=module.version(work / module.LOG), wall_time_s=wall)
        updates = collect(p, Reader(p, module.inertia(p)), work, writer, module.RENAME)
    except BlowUpError as exc:
        writer.close("blown-up", error=str(exc))
        raise
    except EngineError as exc:
        writer.close("failed", error=str(exc))
        raise
    except BaseException:
        writer.close("interrupted")
        raise
    writer.close("finished", **updates,
                 ns_per_particle_step=1e9 * wall / max(1, p.n_total * len(p.bodies)))
    return open_result(work)


FLUID_ROWS = ("added_mass", "buoyancy", "drag_law", "log_law_flow", "turbulence")


def resolved_table(base: dict, scene: Scene | None) -> dict:
    """A copy of an engine's equivalence table, with the rows the scene decides filled in."""
    table = {k: dict(v) for k, v in base.items()}
    if scene is not None:
        resolve_rows(table, scene)
    return table


def resolve_rows(table: dict, scene: Scene):
    """Rows of an equivalence table that the scene's own options decide (both engines)."""
    c = scene.contact
    if c.normal_rule == "clip":
        table["no_tension"] = dict(treatment="exact", how=table["no_tension"]["how"]
                                   + "; this scene uses that rule")
    else:
        m_pair = 0.5 * scene.mass
        zeta = c.eta_n / (2.0 * math.sqrt(m_pair * c.kn))
        table["no_tension"]["how"] += (
            f"; this scene: pair restitution {restitution(zeta, 'clip'):.5f} against the "
            f"paper's {restitution(zeta, 'paper'):.5f}")
    if scene.cap_n is None and scene.cap_s is None:
        table["spring_caps"] = dict(treatment="exact", how="the scene has no caps "
                                    "(en_max = es_max = inf)")
    else:
        notes = []
        if scene.cap_n is not None:
            notes.append(f"en_max binds beyond an overlap of "
                         f"{c.en_max / c.kn / scene.particles.diameter:.3g} d")
        if scene.cap_s is not None and scene.friction_on:
            notes.append(f"es_max only where mu e_n > es_max, e_n > {c.es_max / c.mu:.3g} N")
        table["spring_caps"]["how"] += "; this scene: " + ", ".join(notes or ["inactive"])
    unused = []
    if not scene.fluid_on:
        unused += [(r, "fluid.enabled = false") for r in FLUID_ROWS]
    elif not scene.turbulence_on:
        unused.append(("turbulence", "turbulence.enabled = false"))
    if not scene.friction_on:
        unused += [("slip_rule", "contact.mu = 0"), ("tangential_spring", "contact.mu = 0")]
    if not initial_bodies(scene).fixed.any():
        unused.append(("fixed_row", "no fixed grain"))
    for row, why in unused:
        table[row] = dict(treatment="unused", how=f"not rendered: {why}")


def explain(table: dict, title: str, columns: int = 100) -> str:
    """The equivalence table of one engine as aligned text, `how` wrapped to `columns`."""
    width = max(len(k) for k in table)
    indent = " " * (width + 16)
    lines = [f"{title}: how each element of the model is treated", ""]
    for element, row in table.items():
        lines.append(textwrap.fill(row["how"], columns, initial_indent=indent,
                                   subsequent_indent=indent))
        lines[-1] = f"{element:<{width}}  {row['treatment']:<12}  " + lines[-1][width + 16:]
    return "\n".join(lines)
