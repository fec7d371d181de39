"""How a cross-check run ended, from its own record (docs/crosscheck.md, "How a run
ended: evidence, not absence").

classify(outcome) gives (kind, evidence):
    finished   the run finished with every frame it was due, no bound crossed;
    blew-up    its record shows a divergence: the native model's diagnosis (BlowUpError),
               a non-finite engine state read from its dumps, a bound of
               bedload.stability.blow_up_bounds (speed, overlap, floor) crossed in the
               frames it saved, or the engine's own message in its log (LIGGGHTS: atoms
               lost from the box, its neighbour-list overflow; YADE: the script's own
               speed check);
    timed-out  an engine ran past its time limit: says nothing of the step;
    refused    the stability check refused the step (the run was not forced);
    failed     anything else: a crash with no sign of divergence, missing or short frames.
A crash is never a blow-up for want of a better explanation: that is what let a broken
run count as agreement where the check predicts instability. The frames are not held to
an energy bound: near a step's limit the energy of the leapfrog's half-step velocities
swings far above the state's own (a stable ring of grains at 0.9 dt_crit, sampled at
its frames, rises past the native guard's slack many times over), so such a bound would
call stable runs blown up; the native model's guard, which sees every step, is its
evidence.

allowed_failures() reads reference/crosscheck_allowed_failures.toml: the (suite, scene,
code) whose failed run does not fail its suite, each with its reason; allowed_failure()
gives the reason of one run, "" where it is not listed.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import numpy as np

from ..data import crosscheck_allowed_failures
from ..engines import EXTERNAL, engine_module
from ..schedule import schedule
from ..stability import blow_up_bounds

KINDS = ("finished", "blew-up", "failed", "timed-out", "refused")
TIMEOUT = re.compile(r"\btimed out after\b")


def classify(outcome) -> tuple[str, str]:
    """(kind, evidence) of a bedload.crosscheck.context.Outcome; kind one of KINDS."""
    status, error = outcome.status, outcome.error or ""
    if status == "refused":
        return "refused", error
    if status == "blown-up":
        # BlowUpError: the native kernel's or its energy guard's diagnosis, or a
        # non-finite value read from an engine's dump
        return "blew-up", error
    if status == "failed" and TIMEOUT.search(error):
        # stopped from outside: whatever its state then, the step is not decided
        return "timed-out", error
    if status in ("finished", "failed"):
        found = engine_log(outcome)
        if found:
            return "blew-up", found
        crossed = frames_evidence(outcome.scene, outcome.result)
        if crossed:
            return "blew-up", crossed
        if status == "failed":
            return "failed", error
        short = missing_frames(outcome.scene, outcome.result)
        if short:
            return "failed", short
        return "finished", ""
    return "failed", f"{status}: {error}" if error else status


# -- the engine's log ---------------------------------------------------------------------
def engine_log(outcome) -> str:
    """The engine's own record of a divergence in its log, quoted; "" where none."""
    if outcome.code not in EXTERNAL or outcome.run_dir is None:
        return ""
    path = Path(outcome.run_dir) / engine_module(outcome.code).LOG
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return ""
    return log_evidence(outcome.code, text)


def log_evidence(code: str, text: str) -> str:
    """What `text`, the log of engine `code`, says of a divergence (the engine module's
    `divergence`), quoted; "" where nothing."""
    found = engine_module(code).divergence(text)
    return f"{code} log: {found[:200]}" if found else ""


# -- the frames ---------------------------------------------------------------------------
def frames_evidence(scene, result) -> str:
    """The first blow-up bound the saved frames cross; "" where none (or no frames)."""
    if result is None or scene is None:
        return ""
    try:
        frames = result.frames
    except Exception:  # a run that stopped before its first chunk: nothing to judge
        return ""
    if frames is None or not len(frames):
        return ""
    cols = [c for c in ("x", "y", "vx", "vy", "omega") if c in frames]
    bad = ~np.isfinite(frames[cols].to_numpy(float)).all(axis=1)
    if bad.any():
        return f"a non-finite state in the frames at t = {frames['t'][bad].iloc[0]:.6g} s"
    bounds = blow_up_bounds(scene)
    fixed = frames["fixed"].astype(bool) if "fixed" in frames else \
        np.zeros(len(frames), bool)
    loose = frames[~fixed]
    # frames give y from the flow origin: the floor from the fixed row as they show it
    floor = float(frames.loc[fixed, "y"].min()) - scene.particles.diameter \
        if fixed.any() else -math.inf
    speed2 = loose["vx"] ** 2 + loose["vy"] ** 2
    if len(loose) and float(speed2.max()) > bounds.speed2:
        at = loose.loc[speed2.idxmax()]
        return (f"speed {math.sqrt(float(speed2.max())):.3g} m/s at t = {at['t']:.6g} s "
                f"beyond the blow-up bound {math.sqrt(bounds.speed2):.3g} m/s")
    if len(loose) and float(loose["y"].min()) < floor:
        at = loose.loc[loose["y"].idxmin()]
        return (f"grain {int(at['id'])} at y = {at['y']:.3g} m below the fixed row "
                f"(t = {at['t']:.6g} s)")
    contacts = _contacts(result)
    if contacts is not None and len(contacts):
        deepest = float(contacts["overlap"].max())
        if deepest > bounds.overlap:
            at = contacts.loc[contacts["overlap"].idxmax()]
            return (f"overlap {deepest:.3g} m at t = {at['t']:.6g} s beyond the blow-up "
                    f"bound {bounds.overlap:.3g} m")
    return ""


def _contacts(result):
    try:
        return result.contacts
    except Exception:
        return None


def expected_frames(scene) -> int:
    """How many frames a run of `scene` saves (bedload.schedule)."""
    return len(schedule(scene).frame_steps())


def missing_frames(scene, result) -> str:
    """Why a finished run's frames fall short of its schedule; "" where they do not."""
    if result is None:
        return "no result"
    try:
        frames = result.frames
    except Exception as exc:
        return f"its frames cannot be read: {exc}"
    due = expected_frames(scene)
    n = scene.n_particles
    times = frames.groupby("t").size() if len(frames) else frames
    if len(times) < due:
        return f"{len(times)} frames of the {due} due"
    short = times[times != n]
    if len(short):
        return f"the frame at t = {short.index[0]:.6g} s holds {int(short.iloc[0])} of {n} " \
               f"particles"
    return ""


# -- the allowed list ---------------------------------------------------------------------
def allowed_failures(path=None) -> list[dict]:
    """reference/crosscheck_allowed_failures.toml as [{suite, scene, code, reason}]: the
    runs that may fail without failing their suite. Every entry needs all four."""
    source = crosscheck_allowed_failures() if path is None else Path(path)
    data = tomllib.loads(source.read_text())
    entries = []
    for k, entry in enumerate(data.get("allowed", [])):
        missing = [f for f in ("suite", "scene", "code", "reason") if not entry.get(f)]
        if missing:
            from .tolerances import ToleranceError
            raise ToleranceError(f"{source}: allowed failure {k + 1} lacks "
                                 f"{', '.join(missing)}")
        entries.append({f: str(entry[f]) for f in ("suite", "scene", "code", "reason")})
    return entries


def allowed_failure(suite: str, scene: str, code: str, entries=None) -> str:
    """The reason the run (suite, scene, code) may fail; "" where it may not. entries:
    allowed_failures() when not given."""
    for e in allowed_failures() if entries is None else entries:
        if (e["suite"], e["scene"], e["code"]) == (suite, scene, code):
            return e["reason"]
    return ""
