"""The verification verified: the quick suites run with deliberately wrong inputs given
to one engine (a mutant), each of which some test must fail (`bedload crosscheck
--mutants`).

A mutant changes the scene the engine is given and nothing else: the native model and
every closed form keep the right scene, as they would beside an engine whose input
generator had the mistake. Each mutant runs through the quick suites where its mistake
acts (Mutant.suites), and is killed when any comparison of those suites fails; the record
of each kill names the tests that failed. A mutant that survives is a hole in the
verification, and the command exits 1. Where an engine's input cannot carry the mistake
at all (Mutant.inapplicable), the mutant is not run in it and the output says why.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pandas as pd

from ..engines import liggghts
from ..errors import SceneError
from ..results import atomic_write_json
from ..scene import Scene
from ..stability import verdict


@dataclass(frozen=True)
class Mutant:
    name: str
    what: str
    suites: tuple  # the quick suites that see the mistake
    change: Callable[[Scene], Scene | None]  # the engine's wrong scene; None: not applicable
    force: bool = False  # run past the stability limit (the engine is given an unstable dt)
    # engines whose input cannot carry the mistake, with why: the mutant is not run there
    inapplicable: tuple = ()  # ((engine, why), ...)


def _where(condition, **changes):
    def change(scene: Scene):
        if not condition(scene):
            return None
        values = {k: v(scene) if callable(v) else v for k, v in changes.items()}
        return scene.replace(**values)
    return change


def _damping(scene: Scene):
    return scene.replace(**{"contact.eta_n": scene.contact.eta_n * math.sqrt(2.0),
                            "contact.eta_s": scene.contact.eta_s * math.sqrt(2.0)})


def _narrow(scene: Scene):
    if not scene.explicit:
        return None  # a bed fills its width: a narrower one is another bed
    try:
        return scene.replace(**{"domain.width": scene.width - scene.particles.diameter})
    except SceneError:
        return None


def _twice_stable(scene: Scene):
    _, worst = verdict(scene)
    if worst is None:
        return None
    return scene.replace(**{"time.dt": 2.0 * float(worst["dt_crit"])})


def _always(scene):
    return True


MUTANTS = (
    Mutant("kn-x1.3", "normal stiffness kn 1.3 times the scene's",
           ("impacts", "packing", "contact_forces"),
           _where(_always, **{"contact.kn": lambda s: 1.3 * s.contact.kn})),
    Mutant("inertia-swapped", "disk and sphere rotational inertia swapped",
           ("impacts", "packing"),
           _where(_always, **{"particles.inertia": lambda s: "sphere"
                              if s.particles.inertia == "disk" else "disk"}),
           inapplicable=((liggghts.NAME, "LIGGGHTS' input has no rotational inertia: it spins "
                          "2/5 m r^2 of its data file's density whatever the scene says "
                          "(row inertia), so the swap leaves its input unchanged"),)),
    Mutant("damping-sqrt2", "the dashpots eta_n, eta_s mapped with a factor sqrt(2)",
           ("impacts", "packing"), _damping),
    Mutant("drag-10pc", "the drag coefficient C_D 10 % high (C_Dinf and the Stokes part)",
           ("forcing", "sheared"),
           _where(lambda s: s.fluid_on, **{"fluid.cd_inf": lambda s: 1.1 * s.fluid.cd_inf,
                                           "fluid.viscosity": lambda s: 1.1 * s.fluid.viscosity})),
    Mutant("turbulence-off", "the turbulence switched off", ("forcing", "sheared"),
           _where(lambda s: s.turbulence_on, **{"turbulence.enabled": False})),
    Mutant("width-short", "the periodic width one grain short", ("forcing",), _narrow),
    Mutant("dt-twice-stable", "a time step twice the stable one", ("packing",),
           _twice_stable, force=True),
    Mutant("friction-halved", "the friction coefficient mu halved",
           ("impacts", "packing"),
           _where(lambda s: s.friction_on, **{"contact.mu": lambda s: 0.5 * s.contact.mu})),
)
BY_NAME = {m.name: m for m in MUTANTS}


def mutate(mutant: Mutant | None, engine: str, code: str, scene: Scene) -> tuple[Scene, bool]:
    """(the scene `code` is given, whether it runs forced) under `mutant` in `engine`."""
    if mutant is None or code != engine:
        return scene, False
    wrong = mutant.change(scene)
    return (scene, False) if wrong is None else (wrong, mutant.force)


def run(names, engines, out, run_suites) -> dict:
    """Each mutant of `names` (all where empty) in each engine: run_suites(suites,
    engine, mutant, out) returns a cross-check summary; a mutant is killed where it did
    not pass. Writes out/mutants.json and mutants.csv; returns the summary."""
    rows, skipped = [], []
    for name in names or BY_NAME:
        mutant = BY_NAME[name]
        for engine in engines:
            why = dict(mutant.inapplicable).get(engine)
            if why:
                skipped.append(dict(mutant=name, engine=engine, why=why))
                continue
            start = time.perf_counter()
            where = Path(out) / f"{name}-{engine}"
            summary = run_suites(mutant.suites, engine, mutant, where)
            why = unchanged(summary)
            if why:  # the setup (a user's scene) gives the mistake nothing to act on
                skipped.append(dict(mutant=name, engine=engine, why=why))
                continue
            failed = [r for r in summary["records"] if r["status"] == "fail"]
            killers = sorted({f"{r['suite']}/{r['test']}: {r['quantity']}" for r in failed})
            rows.append(dict(mutant=name, what=mutant.what, engine=engine,
                             suites=list(mutant.suites), killed=not summary["passed"],
                             killed_by=killers, failed_records=len(failed),
                             wall_s=time.perf_counter() - start,
                             out=str(where.relative_to(out))))
    result = dict(mutants=rows, killed=sum(r["killed"] for r in rows),
                  survived=sum(not r["killed"] for r in rows), not_applicable=skipped)
    Path(out).mkdir(parents=True, exist_ok=True)
    atomic_write_json(Path(out) / "mutants.json", result)
    pd.DataFrame([dict(r, suites=";".join(r["suites"]), killed_by=" | ".join(r["killed_by"]))
                  for r in rows]).to_csv(Path(out) / "mutants.csv", index=False)
    return result


def unchanged(summary: dict) -> str:
    """Why a mutant's run tested nothing ("" where it did): the setup skipped every suite
    it runs, or none of their scenes carries the mistake (a friction mutant on a scene
    without friction)."""
    if summary.get("skipped") and not summary.get("suites"):
        return "the setup skips its suites: " + "; ".join(
            f"{n}: {s['reason']}" for n, s in summary.get("skipped", {}).items())
    if summary.get("mutated_runs") == 0:
        return "none of the setup's scenes in its suites carries the mistake"
    return ""


def table(result: dict) -> str:
    lines = [f"{'mutant':<18}{'engine':<10}{'killed':<8}by"]
    for r in result["mutants"]:
        by = r["killed_by"][:3] + ([f"... {len(r['killed_by']) - 3} more"]
                                   if len(r["killed_by"]) > 3 else [])
        lines.append(f"{r['mutant']:<18}{r['engine']:<10}{'yes' if r['killed'] else 'NO':<8}"
                     + "; ".join(by))
    for r in result["not_applicable"]:
        lines.append(f"{r['mutant']:<18}{r['engine']:<10}{'n/a':<8}{r['why']}")
    lines.append(f"mutation score: {result['killed']} killed, {result['survived']} survived")
    return "\n".join(lines)
