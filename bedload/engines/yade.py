"""YADE (Debian package `yade`, 2023.02a): a generated Python script run by Debian's
python3 with yade imported as a library.

The `yade` launcher is not used: it opens a Python prompt and an XMLRPC server on all
interfaces (docs/engines.md). Threads are OpenMP threads (OMP_NUM_THREADS).
"""

from __future__ import annotations

import glob
import os
import re
import sys
from pathlib import Path

from .. import draws
from ..constants import SKIN
from ..errors import EngineError
from ..stability import blow_up_bounds
from .common import run_engine
from .dumps import CONTACTS_DUMP, FRAMES_DUMP, ORIGIN_FILE
from .tables import resolved_table
from .plan import Plan
from .process import engine_environment, log_tail, require
from .render import FLOW_FILE, render, write_flow_table

NAME = "yade"
TITLE = "YADE"
PACKAGE = "yade"
LOG = "yade.log"
SCRIPT = "yade_script.py"
PYTHON = "/usr/bin/python3"  # Debian's interpreter: the one yade's library is built for
LIBRARY_GLOB = "/usr/lib/*/yade*/py"  # where the package installs yade's Python modules
RENAME = {}  # the script writes the column names the reader expects
NORMAL_RULE = "clip"  # the total normal force clipped at zero (row no_tension)
VELOCITY_SHIFT = 0.0  # saved velocities are the leapfrog's v(t - dt/2) (row integrator)
PARALLEL = "threads"  # the option that runs it on more than one core
# the script's own check (templates/yade/script.py.j2): a speed past the blow-up bound,
# or a non-finite one, stops it with this line
DIVERGED = re.compile(r"bedload-engine-blow-up: [^\n]*")

EQUIVALENCE = {
    "normal_spring": dict(
        treatment="approximated",
        how="total spring kn * overlap (Law2_ScGeom_ViscElPhys_Basic); the paper's "
            "incremental spring integrates the same rate, so the two differ by the "
            "integration error of the increments and by the cap (below)"),
    "spring_caps": dict(
        treatment="absent",
        how="no cap on the normal (en_max) or tangential (es_max) spring; inactive while "
            "e_n < en_max and |e_s| < es_max"),
    "no_tension": dict(
        treatment="approximated",
        how="the total normal force (spring + dashpot) is clipped at zero; exact for "
            "contact.normal_rule = \"clip\", while the paper's rule lets it turn tensile "
            "(raises the restitution, bedload.stability.restitution)"),
    "tangential_spring": dict(
        treatment="approximated",
        how="incremental shear force ks * (tangential displacement), a 3-D vector rotated "
            "with the contact every step and started at zero on a new contact; the "
            "native spring e_s is a scalar along t = (-n_y, n_x), which turns with the "
            "contact by construction, and starts from the part of the last step in "
            "contact: they differ by the rotation's integration error and by each "
            "contact's first step"),
    "slip_rule": dict(
        treatment="approximated",
        how="Coulomb limit tan(phi) |F_n| on the elastic shear force with F_n the total "
            "normal force (spring + dashpot), not the spring part e_n; the shear spring "
            "is rescaled to the limit and its dashpot is off while sliding, as eqs. 12-13"),
    "inertia": dict(
        treatment="exact",
        how="state.inertia set to the scene's (disk: sigma pi d^5/32, eq. 3; or sphere); "
            "spin only about z"),
    "added_mass": dict(
        treatment="exact",
        how="material density sigma + C_M rho, so the mass is rho (sigma/rho + C_M) A3 d^3 "
            "(eq. 1)"),
    "buoyancy": dict(
        treatment="exact",
        how="folded into gravity: g_eff = g (sigma - rho)/(sigma + C_M rho) on the "
            "added-mass inertia is the submerged weight (eq. 2)"),
    "drag_law": dict(
        treatment="exact",
        how="1/2 rho A2 d^2 (C_Dinf |u_r| + 24 nu/d) u_r (eqs. 1, 4) from a PyRunner "
            "between the contact loop and the integrator, from the first step on "
            "(initRun): positions at t, velocities at t - dt/2 and the operations of the "
            "native kernel"),
    "log_law_flow": dict(
        treatment="exact",
        how="the same tabulated U_e (bedload.flow.FlowTable, exposure over the frontal "
            "disk) with the native kernel's linear interpolation and clamping"),
    "turbulence": dict(
        treatment="exact",
        how="the same model (eqs. 14-18, exposure scaling, renewal time), renewal rule "
            "and normals: the native counter-based generator (draw k of grain i from "
            "run.seed, i, k) with the C library's log, cos and sin; the clock "
            "(step - start) dt can differ from the native one in its last bit"),
    "periodicity": dict(
        treatment="exact",
        how="periodic cell of the bed's width; the cell is periodic in y and z too, made "
            "tall enough that no grain meets a vertical image"),
    "planar_constraint": dict(
        treatment="exact",
        how="blockedDOFs 'zXY' on every loose sphere: no z motion, spin about z only"),
    "fixed_row": dict(
        treatment="exact",
        how="fixed=True bodies"),
    "integrator": dict(
        treatment="exact",
        how="NewtonIntegrator (damping 0): leapfrog as the native model; saved velocities "
            "at t - dt/2"),
    "contact_output": dict(
        treatment="approximated",
        how="fs is the elastic part of the shear force only (the law does not store its "
            "viscous part); fn is the total normal force"),
}


OPTIONS = {"threads": "OpenMP threads of YADE (OMP_NUM_THREADS)",
           "timeout": "time limit in s (default: from the number of particle-steps)"}


def run(scene, out, force=False, overwrite=False, progress=False, threads: int = 1,
        timeout: float | None = None):
    """The YADE engine's run (bedload.engines.run); YADE writes its log, no progress bar."""
    return run_engine(sys.modules[__name__], scene, out, force=force,
                             overwrite=overwrite, parallel=threads, timeout=timeout)


def equivalence(scene=None, **given) -> dict:
    """The equivalence table, resolved for `scene` where its options decide a row (YADE
    has no option that decides one)."""
    if given:
        raise EngineError(f"yade takes no option {', '.join(sorted(given))} for its "
                                 f"equivalence table")
    return resolved_table(EQUIVALENCE, scene)


def library_dirs() -> list[str]:
    return sorted(glob.glob(LIBRARY_GLOB))


def command(threads: int):
    """Argument vector and environment; an EngineError where yade is not installed."""
    python = require(os.environ.get("BEDLOAD_YADE_PYTHON", PYTHON), "python3",
                            "Debian's python3 (it runs YADE)")
    if not library_dirs():
        raise EngineError(f"YADE is not installed (no {LIBRARY_GLOB}); install the "
                                 f"Debian package '{PACKAGE}' (apt-get install {PACKAGE})")
    # -I: the run directory is not on sys.path (a module planted there would shadow one
    # the script imports), nor the user's site-packages or PYTHON* variables
    return [python, "-I", "-u"], engine_environment(OMP_NUM_THREADS=str(threads))


def arguments(inputs: list[Path]) -> list[str]:
    return [inputs[0].name]


def render_inputs(p: Plan, out_dir) -> list[Path]:
    """The script and, with a fluid, the flow table it interpolates."""
    context = dict(plan=p, blocks=p.blocks, skin=SKIN, frames_dump=FRAMES_DUMP,
                   contacts_dump=CONTACTS_DUMP, origin_file=ORIGIN_FILE,
                   flow_file=FLOW_FILE,
                   turbulence_key=int(draws.seed_key(p.scene.run.seed)),
                   draws=draws, speed2_limit=blow_up_bounds(p.scene).speed2)
    paths = render(NAME, {SCRIPT: "script.py.j2"}, context, out_dir)
    if p.flow is not None:
        paths.append(write_flow_table(p, out_dir, NAME))
    return paths


def version(log: Path) -> str:
    match = re.search(r"bedload-engine-version: yade (\S+) threads (\d+)",
                      log.read_text(errors="replace"))
    if match is None:
        raise EngineError(f"YADE did not report its version in {log}:\n"
                                 f"{log_tail(log)}")
    return f"yade {match.group(1)} ({match.group(2)} threads)"


def inertia(p: Plan) -> float:
    return p.scene.inertia


def divergence(log: str) -> str:
    """The line of YADE's log that says it diverged; "" where none."""
    match = DIVERGED.search(log)
    return match.group(0).strip() if match else ""
