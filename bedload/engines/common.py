"""What YADE and LIGGGHTS share: the numbers a scene renders to, the templates, the
subprocess runner and the reader of their output (DESIGN.md 5).

Both engines write LAMMPS-style dump files (one for frames, one for contacts) with
the same column names, so one reader turns either into the Result format of
bedload.results. The engine modules (yade.py, liggghts.py) only say how to render
their input, how to start the engine and how it names its columns.
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import jinja2
import numpy as np

from .. import __version__
from ..build import initial_bodies, surface_origin
from ..errors import BlowUpError, EngineError, UnstableError
from ..flow import FlowTable
from ..results import ResultWriter, open_result
from ..scene import A2, A3, Scene
from ..stability import restitution, verdict

FRAMES_DUMP = "frames.dump"
CONTACTS_DUMP = "contacts.dump"
ORIGIN_FILE = "y_origin.txt"
LOG_TAIL = 20  # lines of the engine's log quoted in an error
SKIN = 0.3  # d: neighbour skin of both engines, as the native model's
HEADROOM = 10.0  # d above the highest start position (plus the water depth) kept free
# default time limit: a start-up allowance plus, per step, a fixed cost (LIGGGHTS parses
# its atom-style formulas every step, YADE runs Python every step) and a cost per
# particle, each about ten times the slowest measured (ENGINES.md, docs/engines.md)
TIMEOUT_BASE = 120.0  # s
TIMEOUT_PER_STEP = 3e-3  # s
TIMEOUT_PER_UPDATE = 2e-5  # s per particle-step
ORIGIN_TOLERANCE = 1e-9  # m: the engine's flow origin against build.surface_origin
REST_SPEED = 1e-3  # m/s: the bed is at rest when no grain moves faster (as native)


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
    flow: FlowTable | None  # the sheared flow felt by a grain (DESIGN.md 4.5, 4.6)
    y_origin: float | None  # fixed flow origin of explicit scenes; None: after packing
    blocks: dict = field(default_factory=dict)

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
    # the free height: water depth above a bed, or how far the fastest grain can fly
    v_max = max((abs(o["vy"]) for o in bodies), default=0.0)
    reach = fl.depth if scene.fluid_on else v_max * (n_pack + n_shear) * dt
    y_lo = float(b.y.min()) - d
    y_hi = float(b.y.max()) + reach + HEADROOM * d
    area = 0.5 * fl.density * A2 * d * d
    blocks = dict(
        fixed=bool(b.fixed.any()), bed=not scene.explicit, packing=n_pack > 0,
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
        path.write_text(env.get_template(f"{engine}/{template}").render(**context))
        paths.append(path)
    return paths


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


def default_timeout(p: Plan) -> float:
    return TIMEOUT_BASE + (TIMEOUT_PER_STEP + TIMEOUT_PER_UPDATE * len(p.bodies)) * p.n_total


def execute(argv: list, cwd: Path, log: Path, timeout: float, env: dict, name: str,
            package: str) -> float:
    """Run argv in cwd with stdout and stderr into log; returns the wall time. A
    non-zero exit or the time limit is an EngineError quoting the log's tail. The engine
    gets its own process group so that a time-out ends mpirun's ranks as well."""
    start = wallclock.perf_counter()
    with open(log, "wb") as out:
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
def read_dump(path: Path, rename: dict) -> list[tuple[int, dict]]:
    """The snapshots of a LAMMPS-style dump (atoms or local entries) as (timestep,
    {column: array}); column names go through `rename`, then lose a c_/f_/v_ prefix."""
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise EngineError(f"engine output {path} cannot be read: {exc.strerror}") from None
    out, k = [], 0
    try:
        while k < len(lines):
            if not lines[k].startswith("ITEM: TIMESTEP"):
                raise ValueError(f"line {k + 1}: expected 'ITEM: TIMESTEP'")
            step = int(lines[k + 1])
            count = int(lines[k + 3])
            k += 4
            while not lines[k].startswith(("ITEM: ATOMS", "ITEM: ENTRIES")):
                k += 1
            names = [_column(n, rename) for n in lines[k].split()[2:]]
            rows = lines[k + 1:k + 1 + count]
            if len(rows) != count:
                raise ValueError(f"snapshot at step {step} is cut short")
            data = np.array([r.split() for r in rows], dtype=float).reshape(count, len(names))
            out.append((step, {n: data[:, c] for c, n in enumerate(names)}))
            k += 1 + count
    except (ValueError, IndexError) as exc:
        raise EngineError(f"engine output {path} is unreadable: {exc}") from None
    return out


def _column(name: str, rename: dict) -> str:
    name = rename.get(name, name)
    return name[2:] if name[:2] in ("c_", "f_", "v_") else name


@dataclass
class Reader:
    """Turns the dumps of one run into frames, contacts and energy (bedload.results)."""

    plan: Plan
    inertia: float  # the rotational inertia the engine integrates (for the energy)

    def frames(self, snapshot: dict, t: float) -> dict:
        p = self.plan
        order = np.argsort(snapshot["id"])
        col = {k: v[order] for k, v in snapshot.items()}
        n = len(p.bodies)
        ids = col["id"].astype(np.int64) - 1  # dumps count from 1, results from 0
        if not np.array_equal(ids, np.arange(n)):
            raise EngineError(f"frame at t = {t:g} s holds {ids.size} of {n} particles")
        x = col["x"] - p.width * np.floor(col["x"] / p.width)
        cols = dict(t=np.full(n, t), id=ids, x=x, x_unwrapped=col["x"] + col["ix"] * p.width,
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
        return dict(t=np.full(i.size, t), i=i, j=j, fn=-(fx * nx + fy * ny),
                    fs=fx * ny - fy * nx, fx=fx, fy=fy, overlap=self.plan.d - dist)

    def energy(self, frame: dict, t: float) -> dict:
        loose = ~frame["fixed"]
        v2 = frame["vx"][loose] ** 2 + frame["vy"][loose] ** 2
        mass = self.plan.density * A3 * self.plan.d ** 3
        ke = 0.5 * mass * v2.sum() + 0.5 * self.inertia * (frame["omega"][loose] ** 2).sum()
        return dict(t=np.array([t]), ke=np.array([ke]),
                    vmax=np.array([math.sqrt(v2.max(initial=0.0))]))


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
    """Read the dumps into the writer; returns meta updates (origin, packing state)."""
    dt = p.scene.time.dt
    snaps = read_dump(work / FRAMES_DUMP, rename)
    if not snaps:
        raise EngineError(f"engine output {work / FRAMES_DUMP} holds no frame")
    contacts = dict(read_dump(work / CONTACTS_DUMP, rename)) if p.blocks["contacts"] else {}
    frames, seen = [], set()
    for step, snap in snaps:
        if step in seen:  # a stage boundary can be written twice
            continue
        seen.add(step)
        frames.append((step, reader.frames(snap, (step - p.n_pack) * dt)))
    expected = frame_steps(p)
    got = [s for s, _ in frames]
    if got != expected:
        raise EngineError(f"engine output holds frames at steps {got[:3]}...{got[-3:]} "
                          f"({len(got)}), expected {expected[:3]}...{expected[-3:]} "
                          f"({len(expected)})")
    packed = dict(frames)[p.n_pack]
    meta = dict(y_origin=read_origin(p, work, packed))
    for step, frame in frames:
        t = frame["t"][0]
        if not all(np.isfinite(frame[k]).all() for k in ("x", "y", "vx", "vy", "omega")):
            raise BlowUpError(f"the engine's state is not finite at t = {t:.6g} s; "
                              f"reduce time.dt (bedload check)")
        writer.add("frames", frame)
        writer.add("energy", reader.energy(frame, t))
        if p.blocks["contacts"]:
            writer.add("contacts", reader.contacts(contacts.get(step, _no_contacts()), frame, t))
    if p.n_pack:
        e = reader.energy(packed, 0.0)
        meta["packing"] = dict(duration=p.scene.time.packing, ke_final=float(e["ke"][0]),
                               vmax_final=float(e["vmax"][0]),
                               at_rest=bool(e["vmax"][0] < REST_SPEED), rest_speed=REST_SPEED)
    return meta


def _no_contacts() -> dict:
    return {k: np.zeros(0) for k in ("i", "j", "fx", "fy")}


def frame_steps(p: Plan) -> list[int]:
    """Steps at which frames are saved, as the native model saves them: every
    `output.every` from the start of each stage, and at the end of each stage."""
    steps = []
    for start, n in ((0, p.n_pack), (p.n_pack, p.n_shear)):
        steps += [start + k for k in range(0, n, p.every)] + [start + n]
    return sorted(set(steps))


# -- one engine run ---------------------------------------------------------------------
def run_engine(module, scene: Scene, out, force=False, overwrite=False, mpi: int = 1,
               timeout: float | None = None):
    """Render `scene` for the engine `module` into `out`, run it there, read its output
    into the Result format; returns the Result (bedload.results)."""
    ok, worst = verdict(scene)
    if not ok and not force:
        raise UnstableError(
            f"time.dt = {scene.time.dt:g} s is past the critical step {worst['dt_crit']:.3g} s "
            f"of the {worst['kind']} mode; use a smaller time.dt or --force")
    if mpi < 1:
        raise EngineError(f"--mpi must be at least 1, got {mpi}")
    p = plan(scene)
    argv, env = module.command(mpi)  # a missing engine fails before the directory is made
    limit = default_timeout(p) if timeout is None else float(timeout)
    meta = dict(engine=module.NAME, engine_version=None, dt=scene.time.dt,
                n_particles=len(p.bodies), steps=p.n_total, y_origin=p.y_origin,
                forced=bool(force and not ok), parallel=mpi, timeout_s=limit,
                command=argv, log=module.LOG, bedload_version=__version__)
    writer = ResultWriter(out, scene, meta, overwrite=overwrite)
    work = writer.dir
    try:
        for stale in (FRAMES_DUMP, CONTACTS_DUMP, ORIGIN_FILE):
            (work / stale).unlink(missing_ok=True)
        inputs = module.render_inputs(p, work)
        writer.write_meta(inputs=[f.name for f in inputs])
        wall = execute(argv + module.arguments(inputs), work, work / module.LOG, limit, env,
                       module.TITLE, module.PACKAGE)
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
        unused.append(("slip_rule", "contact.mu = 0"))
    if not initial_bodies(scene).fixed.any():
        unused.append(("fixed_row", "no fixed grain"))
    for row, why in unused:
        table[row] = dict(treatment="unused", how=f"not rendered: {why}")


def explain(table: dict, title: str) -> str:
    """The equivalence table of one engine as aligned text."""
    width = max(len(k) for k in table)
    lines = [f"{title}: how each element of the model is treated", ""]
    for element, row in table.items():
        lines.append(f"{element:<{width}}  {row['treatment']:<12}  {row['how']}")
    return "\n".join(lines)
