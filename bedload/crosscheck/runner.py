"""The suite registry and one cross-check run: every selected suite in every code, then
summary.json, the CSV tables, the figures and the printed table (bedload.crosscheck.output).

A suite is a module of this package with NUMBER, NAME, TITLE, `cases(quick, base)` (the
names of its scenes for the setup `base`, None the paper's: selectable on the command
line), `run(ctx, cases)` (its scenes derived from `ctx.base`, bedload.crosscheck.setup)
and, optionally, `skip(base)`: why a user's scene makes the suite meaningless ("" where
it does not); adding one is writing the module and naming it in SUITE_MODULES.
"""

from __future__ import annotations

import importlib
import time
from pathlib import Path

from .._version import __version__
from ..engines import NAMES, NATIVE
from ..errors import BedloadError
from ..interrupts import TermAsInterrupt
from . import mutants, output, setup
from .context import Context, require_native
from .tolerances import load

SUITE_MODULES = ("impacts", "packing", "contact_forces", "sheared", "stiffness", "forcing")


def suites() -> dict:
    """{name: module} in the order of their numbers."""
    modules = [importlib.import_module(f"{__package__}.{m}") for m in SUITE_MODULES]
    return {m.NAME: m for m in sorted(modules, key=lambda m: m.NUMBER)}


def skip_reason(module, base) -> str:
    """Why the setup `base` makes the suite meaningless; "" for the paper's, and where
    it does not."""
    if base is None or not hasattr(module, "skip"):
        return ""
    return module.skip(base)


def suite_cases(module, quick: bool, base=None) -> list:
    """The suite's scenes for the setup (none where the setup skips it)."""
    return [] if skip_reason(module, base) else module.cases(quick, base)


def select(names, quick: bool, base=None) -> dict:
    """{suite name: None (every case) or [case names]} for the command line's SUITE|SCENE
    words: a suite's name or number, or the name of one of its scenes (for the setup
    `base`, None the paper's)."""
    registry = suites()
    if not names:
        return {name: None for name in registry}
    chosen: dict = {}
    for word in names:
        key = word.replace("-", "_")
        by_number = {str(m.NUMBER): n for n, m in registry.items()}
        if key in registry or word in by_number:
            chosen[registry[key].NAME if key in registry else by_number[word]] = None
            continue
        owners = [n for n, m in registry.items() if word in suite_cases(m, quick, base)]
        if not owners:
            known = ", ".join(f"{n} ({m.NUMBER})" for n, m in registry.items())
            raise BedloadError(f"'{word}' is neither a suite ({known}) nor one of their "
                               f"scenes (bedload crosscheck --list)")
        if chosen.get(owners[0], []) is not None:
            chosen.setdefault(owners[0], []).append(word)
    return {n: chosen[n] for n in registry if n in chosen}


def crosscheck(names=(), codes=NAMES, quick: bool = False, out="crosscheck", mutant=None,
               mutant_engine: str = "", scene=None, scene_file=None) -> dict:
    """Run the selected suites; writes out/summary.json (bedload.crosscheck.output) and
    returns it. `mutant` (bedload.crosscheck.mutants) gives `mutant_engine` its wrong
    scenes. `scene`: the Scene every suite builds its scenes from in place of the
    paper's (`scene_file` names it in the summary); a suite it makes meaningless is
    skipped with the reason (summary["skipped"]), and a skip is not a pass."""
    chosen = select(names, quick, scene)
    ctx = Context(out=Path(out), codes=require_native(codes), quick=quick,
                  tolerances=load(), mutant=mutant, mutant_engine=mutant_engine,
                  base=scene, setup=setup.describe(scene, scene_file))
    ctx.out.mkdir(parents=True, exist_ok=True)
    registry = suites()
    started = time.perf_counter()
    timings = {}
    for name, case_names in chosen.items():
        reason = skip_reason(registry[name], scene)
        if reason:
            ctx.skipped[name] = reason
            continue
        ctx.suite = name
        t0 = time.perf_counter()
        registry[name].run(ctx, case_names)
        timings[name] = time.perf_counter() - t0
    summary = output.summary(ctx, registry, timings, time.perf_counter() - started,
                             version=__version__)
    output.write(ctx, summary)
    return summary


def main(args) -> int:
    """`bedload crosscheck`: 0 when every comparison is within its tolerance, 1 if not."""
    base = setup.load(args.scene) if getattr(args, "scene", None) else None
    if args.list:
        for name, module in suites().items():
            print(f"{module.NUMBER} {name}: {module.TITLE}")
            reason = skip_reason(module, base)
            if reason:
                print(f"    skipped for this scene: {reason}")
            for case in suite_cases(module, args.quick, base):
                print(f"    {case}")
        return 0
    codes = args.engines.split(",")
    with TermAsInterrupt():
        if args.mutants is not None:
            return run_mutants(args.mutants, codes, args.out, base, args.scene)
        summary = crosscheck(args.targets, codes, args.quick, args.out, scene=base,
                             scene_file=args.scene)
    print(output.table(summary))
    return 0 if summary["passed"] else 1


def run_mutants(names, codes, out, scene=None, scene_file=None) -> int:
    """`bedload crosscheck --mutants [NAME ...]`: the quick suites with each mutant in each
    engine (of the setup `scene`, None the paper's); 0 when every mutant is killed, 1 if
    one survives."""
    unknown = [n for n in names if n not in mutants.BY_NAME]
    if unknown:
        raise BedloadError(f"unknown mutant {unknown[0]!r} (choose from "
                           f"{', '.join(mutants.BY_NAME)})")
    engines = [c for c in require_native(codes) if c != NATIVE]
    if not engines:
        raise BedloadError("--mutants needs an engine to give the wrong inputs to (--engines)")

    def run_suites(suites, engine, mutant, where):
        return crosscheck(suites, (NATIVE, engine), quick=True, out=where, mutant=mutant,
                          mutant_engine=engine, scene=scene, scene_file=scene_file)

    result = mutants.run(names, engines, out, run_suites)
    print(mutants.table(result))
    return 0 if result["survived"] == 0 else 1
