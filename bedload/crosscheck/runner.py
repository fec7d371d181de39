"""The suite registry and one cross-check run: every selected suite in every code, then
summary.json, the CSV tables, the figures and the printed table (bedload.crosscheck.output).

A suite is a module of this package with NUMBER, NAME, TITLE, `cases(quick)` (the names
of its scenes, selectable on the command line) and `run(ctx, cases)`; adding one is
writing the module and naming it in SUITE_MODULES.
"""

from __future__ import annotations

import importlib
import time
from pathlib import Path

from .._version import __version__
from ..errors import BedloadError
from . import mutants, output
from .context import Context, require_native
from .tolerances import load

SUITE_MODULES = ("impacts", "packing", "contact_forces", "sheared", "stiffness", "forcing")


def suites() -> dict:
    """{name: module} in the order of their numbers."""
    modules = [importlib.import_module(f"{__package__}.{m}") for m in SUITE_MODULES]
    return {m.NAME: m for m in sorted(modules, key=lambda m: m.NUMBER)}


def select(names, quick: bool) -> dict:
    """{suite name: None (every case) or [case names]} for the command line's SUITE|SCENE
    words: a suite's name or number, or the name of one of its scenes."""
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
        owners = [n for n, m in registry.items() if word in m.cases(quick)]
        if not owners:
            known = ", ".join(f"{n} ({m.NUMBER})" for n, m in registry.items())
            raise BedloadError(f"'{word}' is neither a suite ({known}) nor one of their "
                               f"scenes (bedload crosscheck --list)")
        if chosen.get(owners[0], []) is not None:
            chosen.setdefault(owners[0], []).append(word)
    return {n: chosen[n] for n in registry if n in chosen}


def crosscheck(names=(), codes=("native", "yade", "liggghts"), quick: bool = False,
               out="crosscheck", mutant=None, mutant_engine: str = "") -> dict:
    """Run the selected suites; writes out/summary.json (bedload.crosscheck.output) and
    returns it. `mutant` (bedload.crosscheck.mutants) gives `mutant_engine` its wrong
    scenes."""
    chosen = select(names, quick)
    ctx = Context(out=Path(out), codes=require_native(codes), quick=quick,
                  tolerances=load(), mutant=mutant, mutant_engine=mutant_engine)
    ctx.out.mkdir(parents=True, exist_ok=True)
    registry = suites()
    started = time.perf_counter()
    timings = {}
    for name, case_names in chosen.items():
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
    if args.list:
        for name, module in suites().items():
            print(f"{module.NUMBER} {name}: {module.TITLE}")
            for case in module.cases(args.quick):
                print(f"    {case}")
        return 0
    codes = args.engines.split(",")
    if args.mutants is not None:
        return run_mutants(args.mutants, codes, args.out)
    summary = crosscheck(args.targets, codes, args.quick, args.out)
    print(output.table(summary))
    return 0 if summary["passed"] else 1


def run_mutants(names, codes, out) -> int:
    """`bedload crosscheck --mutants [NAME ...]`: the quick suites with each mutant in each
    engine; 0 when every mutant is killed, 1 if one survives."""
    unknown = [n for n in names if n not in mutants.BY_NAME]
    if unknown:
        raise BedloadError(f"unknown mutant {unknown[0]!r} (choose from "
                           f"{', '.join(mutants.BY_NAME)})")
    engines = [c for c in require_native(codes) if c != "native"]
    if not engines:
        raise BedloadError("--mutants needs an engine to give the wrong inputs to (--engines)")

    def run_suites(suites, engine, mutant, where):
        return crosscheck(suites, ("native", engine), quick=True, out=where, mutant=mutant,
                          mutant_engine=engine)

    result = mutants.run(names, engines, out, run_suites)
    print(mutants.table(result))
    return 0 if result["survived"] == 0 else 1
