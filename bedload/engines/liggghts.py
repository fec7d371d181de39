"""LIGGGHTS (Debian package `liggghts`, 3.8.0): a generated input deck and data file.

Two routes (route="fix", the default, or "deck"), both decks always generated:
- fix: bedload-liggghts, LIGGGHTS with bedload's fixes compiled in
  (bedload.engines.fluidfix): bedload/fluid reads the flow table of
  bedload.flow.FlowTable and evaluates drag, flow and turbulence as the native model
  does; bedload/leapfrog starts each run as the native leapfrog. Deck in.bedload.liggghts.
- deck: stock `liggghts -in in.liggghts`. LIGGGHTS cannot interpolate a table in an
  atom-style variable, so each column of the flow table is fitted by a piecewise-linear
  function written as a sum of hinge terms, to a stated tolerance.
With --mpi N a deck runs under `mpirun -np N`.
"""

from __future__ import annotations

import os
import re
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..constants import A3, SKIN
from ..draws import seed_key
from ..errors import EngineError
from ..flow import GAMMA, RENEWAL, ROOT_1MG2, SU_PHI, SV_PHI, U_E
from . import fluidfix
from .common import run_engine
from .dumps import CONTACTS_DUMP, FRAMES_DUMP, ORIGIN_FILE
from .tables import resolved_table
from .plan import Plan, plan
from .process import engine_environment, log_tail, require
from .render import FLOW_FILE, header, render, write_flow_table, write_input

NAME = "liggghts"
TITLE = "LIGGGHTS"
PACKAGE = "liggghts"
LOG = "liggghts.log"
DECK = "in.liggghts"
FIX_DECK = "in.bedload.liggghts"
DATA = "bodies.data"
ROUTES = ("fix", "deck")
BINARY = "liggghts"
MPIRUN = "mpirun"
# dump column names -> the reader's (c_/f_/v_ prefixes are dropped by the reader)
RENAME = {"c_pairs[1]": "i", "c_pairs[2]": "j", "c_pairs[4]": "fx", "c_pairs[5]": "fy",
          "f_contacts[1]": "ncontact", "f_contacts[2]": "touched",
          "f_fluid[1]": "fdx", "f_fluid[2]": "fdy"}
# Tolerance of the flow fits: |fit - table| <= ATOL + RTOL |table| on the table's grid.
# Each hinge term costs LIGGGHTS about 2 us per step to parse plus its evaluation per
# grain, so the absolute part is set where it stops mattering: 1e-3 u* is the flow felt by
# a grain buried to within 0.1 d of the zero-velocity level.
RTOL = 1e-3
TURB_SAMPLING = 0.01  # of the shortest renewal time: how often the turbulence is updated
ATOL_VELOCITY = 1e-3  # of u*
ATOL_PLAIN = 1e-3  # gamma and sqrt(1 - gamma^2)
MAX_KNOTS = 400
SEED_FLOOR = 10000  # LIGGGHTS wants random seeds that are primes above this
NORMAL_RULE = "clip"  # limitForce: the total normal force clipped at zero (row no_tension)
VELOCITY_SHIFT = 0.5  # saved velocities are velocity Verlet's v(t) (row integrator)
PARALLEL = "mpi"  # the option that runs it on more than one core
# its own words for a diverged state (in libliggghts.so.3 of Debian's liggghts). LIGGGHTS
# drops an atom that leaves a fixed boundary and goes on (its default is thermo_modify
# lost ignore): the count in its thermo table is then the record (lost_atoms), and once
# every loose grain is gone its next run stops with "Atom types must start from 1", which
# alone says nothing; with `lost error` it stops with the message
DIVERGED = (re.compile(r"ERROR: Lost atoms[^\n]*"),
            re.compile(r"ERROR[^\n]*[Nn]eighbor list overflow[^\n]*"))

EQUIVALENCE = {
    "normal_spring": dict(
        treatment="approximated",
        how="total spring kn * overlap (hooke/stiffness); the paper's incremental spring "
            "integrates the same rate, so the two differ by the integration error of the "
            "increments and by the cap (below)"),
    "spring_caps": dict(
        treatment="absent",
        how="no cap on the normal (en_max) or tangential (es_max) spring; inactive while "
            "e_n < en_max and |e_s| < es_max"),
    "no_tension": dict(
        treatment="approximated",
        how="limitForce on: the total normal force (spring + dashpot) is clipped at zero; "
            "exact for contact.normal_rule = \"clip\", while the paper's rule lets it turn "
            "tensile (raises the restitution, bedload.stability.restitution)"),
    "tangential_spring": dict(
        treatment="approximated",
        how="tangential history: kt times the shear displacement, a 3-D vector projected "
            "into the contact's tangent plane every step and started at zero on a new "
            "contact; the native spring e_s is a scalar along t = (-n_y, n_x), which turns "
            "with the contact by construction, and starts from the part of the last step "
            "in contact: they differ by the projection's integration error and by each "
            "contact's first step"),
    "slip_rule": dict(
        treatment="approximated",
        how="tangential history: Coulomb limit mu |F_n| on kt * shear with F_n the total "
            "normal force (spring + dashpot), not the spring part e_n; the shear spring is "
            "rescaled to the limit and its dashpot is off while sliding, as eqs. 12-13"),
    "inertia": dict(
        treatment="approximated",
        how="nve/sphere uses 2/5 m r^2 of the data-file density sigma + C_M rho, i.e. "
            "(sigma + C_M rho) pi d^5/60, not the scene's (disk: sigma pi d^5/32, eq. 3); "
            "exact only for particles.inertia = \"sphere\" without fluid"),
    "added_mass": dict(
        treatment="exact",
        how="data-file density sigma + C_M rho, so the mass is rho (sigma/rho + C_M) A3 d^3 "
            "(eq. 1)"),
    "buoyancy": dict(
        treatment="exact",
        how="folded into fix gravity: g_eff = g (sigma - rho)/(sigma + C_M rho) on the "
            "added-mass inertia is the submerged weight (eq. 2)"),
    "drag_law": dict(
        treatment="exact",
        how="1/2 rho A2 d^2 (C_Dinf |u_r| + 24 nu/d) u_r (eqs. 1, 4) by fix bedload/fluid "
            "(compiled into bedload-liggghts) in post_force, where velocity Verlet holds the "
            "positions at t and the velocities at t - dt/2: the native kernel's point of "
            "the step and its operations"),
    "log_law_flow": dict(
        treatment="exact",
        how="the same tabulated U_e (bedload.flow.FlowTable, exposure over the frontal "
            "disk, the file flow_table.txt) with the native kernel's linear interpolation "
            "and clamping, at the positions of the step"),
    "turbulence": dict(
        treatment="exact",
        how="the same model (eqs. 14-18, exposure scaling, renewal time), renewal rule "
            "and normals: the native counter-based generator (draw k of grain i from "
            "run.seed, i, k), so the same numbers on any number of ranks; the clock "
            "(step - start) dt can differ from the native one in its last bit"),
    "periodicity": dict(
        treatment="exact",
        how="boundary p f f with the bed's width"),
    "planar_constraint": dict(
        treatment="exact",
        how="all centres at z = 0 and fix setforce NULL NULL 0: no z motion; in-plane "
            "forces give torque about z only"),
    "fixed_row": dict(
        treatment="exact",
        how="fix freeze on the fixed grains (type 2)"),
    "integrator": dict(
        treatment="approximated",
        how="velocity Verlet started as the leapfrog by fix bedload/leapfrog: each run "
            "begins at the half-step velocities and spins (the data file holds the "
            "scene's, at -dt/2; at the end of a run the fix moves them back by half a step "
            "of the last forces and torques) and the fix doubles the forces and torques of "
            "the run's setup, so the first half kick is a whole leapfrog kick: positions "
            "and spins follow the native leapfrog; saved velocities are at t, the native "
            "model's half a step earlier"),
    "contact_output": dict(
        treatment="exact",
        how="compute pair/gran/local: the total force on i; fn, fs split from the "
            "positions as the native model"),
}


# the rows of the plain deck (route "deck") that differ from the fix's
DECK_ROWS = {
    "integrator": dict(
        treatment="approximated",
        how="velocity Verlet started as the leapfrog for the translation: each run begins "
            "at the half-step velocities (the data file holds the scene's, at -dt/2; "
            "between runs velocity set moves them back by half a step of the last "
            "forces) and fix leapfrog (addforce of an atom-style variable) adds the "
            "setup's forces once more, so the positions follow the native leapfrog; a "
            "run's first spin kick is half a leapfrog kick (stock LIGGGHTS adds no torque "
            "per grain), exact while no torque acts at a run's start; saved velocities "
            "are at t, the native model's half a step earlier"),
    "drag_law": dict(
        treatment="exact",
        how="1/2 rho A2 d^2 (C_Dinf |u_r| + 24 nu/d) u_r (eqs. 1, 4) as atom-style "
            "variables and fix addforce, with the half-step velocity of velocity Verlet"),
    "log_law_flow": dict(
        treatment="approximated",
        how="U_e of bedload.flow.FlowTable as a piecewise-linear fit in the flow elevation "
            f"(relative tolerance {RTOL:g} plus {ATOL_VELOCITY:g} u*), stored by fix "
            "store/state at the end of a step for the next step's drag: sampled one dt "
            "late in position"),
    "turbulence": dict(
        treatment="approximated",
        how="the same model (eqs. 14-18, exposure scaling, renewal time) with s_u phi, "
            "s_v phi, gamma, sqrt(1-gamma^2) and the renewal time as piecewise-linear "
            "fits; u', v' and the draws kept in fix store/state and updated every "
            f"{TURB_SAMPLING:g} of the shortest renewal time, so a draw is renewed up to "
            "that late and u', v' follow the grain's elevation in those steps; normals from "
            "LIGGGHTS' per-process generator: statistically equal, not the native numbers, "
            "and they change with --mpi"),
}


OPTIONS = {"mpi": "MPI ranks (mpirun -np N, domain decomposition along the bed)",
           "timeout": "time limit in s (default: from the number of particle-steps)",
           "route": "fix (default: bedload-liggghts, the compiled fixes) or deck (stock "
                    "liggghts, the flow as fitted formulas)"}


def run(scene, out, force=False, overwrite=False, progress=False, mpi: int = 1,
        timeout: float | None = None, route: str = "fix"):
    """The LIGGGHTS engine's run (bedload.engines.run); LIGGGHTS writes its log. An
    unknown route is refused by `command`, before the run directory is made."""
    return run_engine(sys.modules[__name__], scene, out, force=force,
                             overwrite=overwrite, parallel=mpi, timeout=timeout, route=route)


def equivalence(scene=None, route: str = "fix") -> dict:
    """The equivalence table of `route`, resolved for `scene` where its options decide a
    row."""
    _check_route(route)
    base = EQUIVALENCE if route == "fix" else {**EQUIVALENCE, **DECK_ROWS}
    table = resolved_table(base, scene)
    if scene is not None:
        p = plan(scene)
        ratio = inertia(p) / scene.inertia
        table["inertia"] = dict(
            treatment="exact" if abs(ratio - 1.0) < 1e-12 else "approximated",
            how=table["inertia"]["how"] + f"; this scene: {ratio:.4g} times the scene's")
        if scene.fluid_on and route == "deck":
            fits = flow_fits(p)
            table["log_law_flow"]["how"] += (f"; this scene: {fits['ue'].knots} knots, max "
                                             f"error {fits['ue'].error:.3g} m/s")
            if scene.turbulence_on:
                table["turbulence"]["how"] += f"; this scene: every {turb_stride(p)} steps"
    return table


@dataclass
class Fit:
    """f(y) = start + sum_k c_k max(0, y - k): a piecewise-linear function through
    `knots` points, flat beyond both ends (as the table is clamped)."""

    start: float
    terms: list  # (c_k, knot_k)
    knots: int
    error: float  # largest deviation from the table on its grid


def fit_hinges(y: np.ndarray, f: np.ndarray, atol: float, rtol: float = RTOL) -> Fit:
    """Greedy piecewise-linear fit: add the table point where |fit - f| / (atol + rtol |f|)
    is largest until it is at most 1 everywhere."""
    idx = [0, len(y) - 1]
    bound = atol + rtol * np.abs(f)
    while True:
        approx = np.interp(y, y[idx], f[idx])
        excess = np.abs(approx - f) / bound
        worst = int(np.argmax(excess))
        if excess[worst] <= 1.0:
            break
        if len(idx) >= MAX_KNOTS:
            raise EngineError(f"the flow table needs more than {MAX_KNOTS} knots "
                                     f"for a LIGGGHTS fit")
        idx = sorted(idx + [worst])
    ky, kf = y[idx], f[idx]
    slopes = np.diff(kf) / np.diff(ky)
    changes = np.diff(np.concatenate([[0.0], slopes, [0.0]]))
    terms = [(float(c), float(k)) for c, k in zip(changes, ky) if c != 0.0]
    return Fit(float(kf[0]), terms, len(idx), float(np.abs(approx - f).max()))


def flow_fits(p: Plan) -> dict:
    """Fits of the flow table's columns, in the flow elevation y - y0; the renewal time
    in steps, capped beyond the run (an infinite time never renews)."""
    table, y = p.flow.table, p.flow.y
    u_scale = ATOL_VELOCITY * max(p.flow.u_star, 1e-12)
    fits = dict(ue=fit_hinges(y, table[:, U_E], u_scale))
    if p.blocks.turbulence:
        renewal = np.minimum(table[:, RENEWAL] / p.scene.time.dt, p.schedule.n_total + 1.0)
        fits.update(su=fit_hinges(y, table[:, SU_PHI], u_scale),
                    sv=fit_hinges(y, table[:, SV_PHI], u_scale),
                    gamma=fit_hinges(y, table[:, GAMMA], ATOL_PLAIN),
                    root=fit_hinges(y, table[:, ROOT_1MG2], ATOL_PLAIN),
                    renewal=fit_hinges(y, renewal, 1.0))
    return fits


def turb_stride(p: Plan) -> int:
    """Steps between updates of the turbulence: TURB_SAMPLING of the shortest renewal
    time in the table (a draw is held that long anyway)."""
    steps = TURB_SAMPLING * float(p.flow.table[:, RENEWAL].min()) / p.scene.time.dt
    return int(max(1.0, min(float(max(p.schedule.n_total, 1)), steps)))  # inf: still water


def prime_seed(seed: int) -> int:
    """The smallest prime above SEED_FLOOR + 1000 seed: one per run.seed (the scene caps
    seeds below 10^6, so none wraps), and within LIGGGHTS' 32-bit seeds."""
    n = SEED_FLOOR + 1000 * seed + 1
    while any(n % k == 0 for k in range(2, int(n ** 0.5) + 1)):
        n += 1
    return n


def _check_route(route: str):
    if route not in ROUTES:
        raise EngineError(f"liggghts route '{route}' is unknown (choose "
                                 f"{' or '.join(ROUTES)})")


def command(ranks: int, route: str = "fix"):
    """Argument vector and environment; an EngineError where LIGGGHTS (or mpirun, or for
    the fix route the launcher's build) is not available. stdbuf keeps messages of a
    failing rank from being lost in buffers."""
    _check_route(route)
    if route == "fix":
        argv = [str(fluidfix.launcher())]
    else:
        argv = [require(os.environ.get("BEDLOAD_LIGGGHTS", BINARY), PACKAGE, "LIGGGHTS")]
    stdbuf = shutil.which("stdbuf")
    if stdbuf:
        argv = [stdbuf, "-o0", "-e0"] + argv
    if ranks > 1:
        mpirun = require(MPIRUN, "openmpi-bin", "mpirun")
        flags = ["--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])
        argv = [mpirun, "-np", str(ranks)] + flags + argv
    return argv, engine_environment(OMP_NUM_THREADS="1")


def arguments(inputs: list[Path], route: str = "fix") -> list[str]:
    deck = FIX_DECK if route == "fix" else DECK
    return ["-in", deck, "-log", "none", "-echo", "screen"]


def render_inputs(p: Plan, out_dir) -> list[Path]:
    """The plain deck, the data file of the initial bodies, the deck of the fix route with
    the launcher's source and, with a fluid, the flow table the fix reads."""
    context = dict(plan=p, blocks=p.blocks, skin=SKIN, data_file=DATA,
                   frames_dump=FRAMES_DUMP, contacts_dump=CONTACTS_DUMP,
                   origin_file=ORIGIN_FILE, prime_seed=prime_seed(p.scene.run.seed),
                   fits=flow_fits(p) if p.flow is not None else {},
                   turb_stride=turb_stride(p) if p.blocks.turbulence else None,
                   flow_file=FLOW_FILE, plain_deck=DECK,
                   launcher_source=fluidfix.SOURCE,
                   turbulence_key=int(seed_key(p.scene.run.seed)))
    paths = render(NAME, {DECK: "in.liggghts.j2", DATA: "bodies.data.j2"},
                          dict(context, route="deck", deck=DECK), out_dir)
    paths += render(NAME, {FIX_DECK: "in.liggghts.j2"},
                           dict(context, route="fix", deck=FIX_DECK), out_dir)
    source = Path(out_dir) / fluidfix.SOURCE
    write_input(source, header(NAME, p.scene).replace("# ", "// ")
                       + fluidfix.source_text())
    paths.append(source)
    if p.flow is not None:
        paths.append(write_flow_table(p, out_dir, NAME))
    return paths


def version(log: Path) -> str:
    match = re.search(r"LIGGGHTS \(Version ([^,)]+)", log.read_text(errors="replace"))
    if match is None:
        raise EngineError(f"LIGGGHTS did not report its version in {log}:\n"
                                 f"{log_tail(log)}")
    return match.group(1)


def inertia(p: Plan) -> float:
    """nve/sphere's 2/5 m r^2 with the data-file density (sigma + C_M rho)."""
    return 0.4 * p.density * A3 * p.d ** 3 * (0.5 * p.d) ** 2


def divergence(log: str) -> str:
    """What LIGGGHTS' log says of a divergence: its message, or atoms lost from the box;
    "" where nothing."""
    for pattern in DIVERGED:
        match = pattern.search(log)
        if match:
            return match.group(0).strip()
    return lost_atoms(log)


def lost_atoms(text: str) -> str:
    """Atoms lost from the box in LIGGGHTS' thermo tables (columns Step, Atoms, ...): the
    first count is the deck's; a later smaller one means grains flew out of the domain."""
    original, lines = None, text.splitlines()
    for k, line in enumerate(lines):
        head = line.split()
        if len(head) < 2 or head[0] != "Step" or head[1] != "Atoms":
            continue
        for row in lines[k + 1:]:
            cells = row.split()
            if len(cells) < 2 or not (cells[0].isdigit() and cells[1].isdigit()):
                break
            step, atoms = int(cells[0]), int(cells[1])
            if original is None:
                original = atoms
            elif atoms < original:
                return (f"atoms lost from the box, {original} -> {atoms} at step {step} "
                        f"(thermo)")
    return ""
