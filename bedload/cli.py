"""The `bedload` command. Anything a user can get wrong ends as one line on stderr and a
non-zero exit code, never a traceback."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .errors import BedloadError

DESCRIPTION = ("The bed-load DEM of Gotoh & Sakai (2000): run a scene natively or in YADE "
               "and LIGGGHTS, check its time step, and read every code's results alike.")


def _scene(path):
    from .data import resolve_scene
    from .scene import load_scene
    return load_scene(resolve_scene(path))


def cmd_run(args):
    from .engines import run
    if args.resume:
        out = Path(args.resume)
        scene = _scene(out / "scene.toml")
    elif args.scene:
        scene = _scene(args.scene)
        out = Path(args.out or Path("runs") / Path(args.scene).stem)
    else:
        raise BedloadError("run needs a SCENE (or --resume RUN_DIR)")
    # only the options given: the engine refuses one it does not have
    options = {k: v for k, v in dict(resume=bool(args.resume) or None, threads=args.threads,
                                     mpi=args.mpi, timeout=args.timeout,
                                     route=args.route).items() if v is not None}
    result = run(scene, engine=args.engine, out=out, force=args.force,
                 overwrite=args.overwrite, progress=True, **options)
    for fmt in args.export or []:
        _export(result, fmt)
    meta = result.meta
    print(f"{meta['engine']}: {meta['steps']} steps in {meta['wall_time_s']:.1f} s -> {out}")
    return 0


def cmd_check(args):
    import pandas as pd

    from .stability import describe, stability, verdict
    scene = _scene(args.scene)
    table = stability(scene)
    with pd.option_context("display.width", 200, "display.float_format", "{:.4g}".format):
        print(table.to_string(index=False))
    ok, worst = verdict(scene)
    limit = f"dt = {scene.time.dt:g} s against {describe(worst)}"
    if ok:
        print(f"stable: {limit}")
        return 0
    sys.stdout.flush()  # the table first, then the verdict, on a terminal or a pipe
    print(f"bedload: unstable: {limit}", file=sys.stderr)
    return 1


def cmd_generate(args):
    from . import engines
    if args.explain:
        options = {"route": args.route} if args.route else {}
        print(engines.explain(args.engine, _scene(args.scene) if args.scene else None,
                              **options))
        return 0
    if not args.out:
        raise BedloadError("generate needs --out DIR (or --explain)")
    scene = _scene(args.scene)
    scene.check_runnable()  # an input that would run the scene as something else
    for path in engines.generate(scene, args.engine, Path(args.out)):
        print(path)
    return 0


def cmd_export(args):
    from .results import open_result
    result = open_result(args.run_dir)
    for fmt in args.format:
        _export(result, fmt)
    return 0


def _export(result, fmt):
    from . import export
    path = export.write(result, fmt)
    print(f"exported {fmt}: {path}")


def cmd_keys(args):
    from .keys import reference
    print(reference(args.section), end="")
    return 0


def cmd_bench(args):
    from .bench import main
    return main(args)


def cmd_warmup(args):
    from .warmup import main
    return main(args)


def cmd_crosscheck(args):
    from .crosscheck.runner import main
    return main(args)


def cmd_demo(args):
    from .demo import demo
    for path in demo(Path(args.out), duration=args.duration, overwrite=args.overwrite):
        print(path)
    return 0


def cmd_report(args):
    from .report.build import build_report
    print(build_report(args.dirs, args.out))
    return 0


def cmd_validate(args):
    from .campaign.stages import validate
    out = args.out or ("runs/validation-quick" if args.quick else "runs/validation")
    print(validate(out, campaign=args.campaign, quick=args.quick, only=args.only,
                   progress=lambda line: print(line, file=sys.stderr)))
    return 0


def cmd_analyze(args):
    from .analysis.pipeline import analyze_dir
    from .errors import AnalysisError
    from .results import open_result
    scene = open_result(args.run_dir).scene
    if not scene.flow_on:
        # no flow: no transport, and its statistics have nothing to fluctuate (NaN)
        why = "no fluid" if not scene.fluid_on else "still water (u* = 0)"
        raise AnalysisError(f"{args.run_dir} is a run without a sheared flow ({why}): the "
                            f"bed-load analysis has nothing to measure")
    return analyze_dir(args.run_dir, out=args.out, t_from=args.t_from,
                       figures=not args.no_figures)


def cmd_compare_data(args):
    from .analysis.measured import main
    return main(args)


def cmd_compare(args):
    from .crosscheck.compare_runs import main
    return main(args)


def cmd_sweep(args):
    from .sweep import main
    return main(args)


def parser():
    from .engines import EXTERNAL, NAMES, NATIVE

    p = argparse.ArgumentParser(prog="bedload", description=DESCRIPTION)
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scene with an engine into a run directory")
    r.add_argument("scene", nargs="?", help="scene TOML file")
    r.add_argument("--resume", metavar="RUN_DIR",
                   help="continue a stopped native run from its last checkpoint")
    r.add_argument("--engine", default=NATIVE, choices=NAMES)
    r.add_argument("--out", help="run directory (default runs/<scene name>)")
    r.add_argument("--force", action="store_true", help="run even if dt is past dt_crit")
    r.add_argument("--overwrite", action="store_true", help="replace results already there")
    r.add_argument("--threads", type=int, help="OpenMP threads (native, yade)")
    r.add_argument("--mpi", type=int, help="MPI ranks (liggghts)")
    r.add_argument("--timeout", type=float, help="time limit of an engine run, s (yade, liggghts)")
    r.add_argument("--route", choices=("fix", "deck"),
                   help="liggghts: the compiled fluid fix (default) or the stock deck")
    r.add_argument("--export", action="append", choices=("lammps", "vtk"),
                   help="also write a LAMMPS dump (OVITO) or VTK files (ParaView)")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("check", help="stability table; exit 1 where dt is past the limit")
    c.add_argument("scene")
    c.set_defaults(func=cmd_check)

    g = sub.add_parser("generate", help="write the YADE script or LIGGGHTS deck only")
    g.add_argument("scene", nargs="?")
    g.add_argument("--engine", required=True, choices=EXTERNAL)
    g.add_argument("--out", help="directory for the generated input")
    g.add_argument("--route", choices=("fix", "deck"),
                   help="liggghts --explain: the table of the fix route (default) or the deck")
    g.add_argument("--explain", action="store_true",
                   help="print how the engine treats each element of the model")
    g.set_defaults(func=cmd_generate)

    e = sub.add_parser("export", help="write a finished run as LAMMPS dump or VTK")
    e.add_argument("run_dir")
    e.add_argument("--format", action="append", required=True, choices=("lammps", "vtk"))
    e.set_defaults(func=cmd_export)

    k = sub.add_parser("keys", help="the scene key reference (type, default, unit, range)")
    k.add_argument("section", nargs="?", help="one section (e.g. fluid, body)")
    k.set_defaults(func=cmd_keys)

    b = sub.add_parser("bench", help="speed and memory of the native model on named cases")
    b.add_argument("--quick", action="store_true", help="fewer steps and smaller beds")
    b.add_argument("--case", action="append", help="run only this case (repeatable)")
    b.add_argument("--json", action="store_true", help="records as JSON (for the report)")
    b.add_argument("--engines", action="store_true",
                   help="also YADE and LIGGGHTS on the same scenes, in alternation")
    b.add_argument("--rounds", type=int, default=2,
                   help="runs of each case in alternation, the fastest kept (default 2)")
    b.set_defaults(func=cmd_bench)

    w = sub.add_parser("warmup", help="compile the native kernels into the on-disk cache")
    w.add_argument("--workers", type=int, default=2, help="compiling processes")
    w.set_defaults(func=cmd_warmup)

    d = sub.add_parser("demo", help="a short paper case end to end, with figures")
    d.add_argument("--out", default="demo")
    d.add_argument("--duration", type=float, default=1.0, help="s of sheared flow")
    d.add_argument("--overwrite", action="store_true", default=True, help=argparse.SUPPRESS)
    d.set_defaults(func=cmd_demo)

    # -- the validation report (bedload.report) -----------------------------------------
    rp = sub.add_parser("report", help="the validation report: one self-contained HTML page "
                                       "of what runs, analyses, cross-checks and bench wrote")
    rp.add_argument("dirs", nargs="*", default=["."], metavar="DIRS",
                    help="directories searched for inputs (default: here), or bench JSON files")
    rp.add_argument("--out", default="report.html", help="the HTML file to write")
    rp.set_defaults(func=cmd_report)
    v = sub.add_parser("validate", help="run the validation campaign, then write its report")
    v.add_argument("--quick", action="store_true", help="the short campaign (its [quick] tables)")
    v.add_argument("--campaign", metavar="FILE", help="campaign file (default: the shipped "
                                                      "validation/campaign.toml)")
    v.add_argument("--out", help="output directory (default runs/validation, or "
                                 "runs/validation-quick with --quick)")
    v.add_argument("--only", action="append", metavar="STAGE",
                   help="run only this stage (repeatable), keeping the others' outputs")
    v.set_defaults(func=cmd_validate)
    x = sub.add_parser("crosscheck", help="the same setups in native, YADE and LIGGGHTS, "
                       "against exact results and each other; exit 1 outside a tolerance")
    x.add_argument("targets", nargs="*", metavar="SUITE|SCENE",
                   help="suites (name or number) or scenes of a suite (--list); default all")
    x.add_argument("--engines", default=",".join(NAMES),
                   help="codes to run, comma-separated (native always runs: the reference)")
    x.add_argument("--quick", action="store_true", help="the short configuration (CI)")
    x.add_argument("--out", default="crosscheck", help="directory for summary.json, tables, "
                   "figures and runs")
    x.add_argument("--list", action="store_true", help="list the suites and their scenes")
    x.add_argument("--scene", metavar="FILE", help="build every suite from this scene (a "
                   "TOML file, as bedload run takes) in place of the paper's; a suite it "
                   "makes meaningless is skipped with the reason")
    x.add_argument("--mutants", nargs="*", metavar="MUTANT", default=None,
                   help="run the quick suites with deliberately wrong inputs given to each "
                   "engine (all mutants, or those named); exit 1 if one survives")
    x.set_defaults(func=cmd_crosscheck)

    # -- analysis (bedload.analysis) and the sweep of the paper's cases (bedload.sweep) --
    a = sub.add_parser("analyze", help="the paper's figures 2-11, q* and claims of a run")
    a.add_argument("run_dir")
    a.add_argument("--out", help="output directory (default RUN_DIR/analysis)")
    a.add_argument("--from", dest="t_from", type=float,
                   help="start of the averaging window, s (default: after the spin-up)")
    a.add_argument("--no-figures", action="store_true", help="tables only")
    a.set_defaults(func=cmd_analyze)

    cp = sub.add_parser("compare", help="runs already made (any codes, seeds) of one scene, "
                        "compared by the shared analysis; exit 1 where they differ")
    cp.add_argument("runs", nargs="+", metavar="RUN",
                    help="run directories; the first is the reference")
    cp.add_argument("--out", default="comparison", help="directory for comparison.csv, "
                    "bins.csv, comparison.json and figures/ (default comparison)")
    cp.add_argument("--allow-different", nargs="+", metavar="KEY",
                    help="compare runs whose scenes differ in these keys (every one)")
    cp.add_argument("--row-bound", action="append", metavar="ROW=FRACTION",
                    help="the fraction of q* a row of the engines' law may change, where "
                    "no bound follows from the scene (repeatable)")
    cp.add_argument("--from", dest="t_from", type=float,
                    help="start of every run's averaging window, s (default: after the "
                    "spin-up)")
    cp.add_argument("--no-figures", action="store_true", help="tables only")
    cp.set_defaults(func=cmd_compare)

    md = sub.add_parser("compare-data", help="a bed run's phi(z) and u_p(z) against measured "
                        "profiles (reference/measured/): Q*, the moving layer, RMS, figure")
    md.add_argument("run_dir", metavar="RUN")
    md.add_argument("data", metavar="DATA.csv", help="columns z_over_d, phi, u_p_m_per_s "
                    "(or the name of a shipped data set, e.g. frey2014_exp6)")
    md.add_argument("--out", help="output directory (default RUN/measured/<data name>)")
    md.add_argument("--channel-width", type=float, metavar="M",
                    help="the channel's width W, m, that turns the grains into a volume "
                    "fraction (default the scene's fluid.channel_width, else Frey's 6.5e-3)")
    md.add_argument("--from", dest="t_from", type=float,
                    help="start of the averaging window, s (default: after the spin-up)")
    md.add_argument("--data-diameter", type=float, metavar="M",
                    help="the data's grain diameter for its Q* (default Frey's 6e-3)")
    md.add_argument("--data-density-ratio", type=float, metavar="S",
                    help="the data's rho_p / rho for its Q* (default 2.5)")
    md.add_argument("--data-slope", type=float, metavar="RAD",
                    help="the data's slope angle for its Q*, rad (default 0.1)")
    md.add_argument("--no-figures", action="store_true", help="tables only")
    md.set_defaults(func=cmd_compare_data)

    s = sub.add_parser("sweep", help="the paper's five cases, seeds and engines, analysed")
    s.add_argument("--cases", nargs="+", help="shipped scenes (default: the five paper cases)")
    s.add_argument("--seeds", type=int, default=2, help="seeds 1..N per case")
    s.add_argument("--engines", default=NATIVE, help=f"comma-separated: {','.join(NAMES)}")
    s.add_argument("--duration", type=float, help="s of sheared flow (default: the scene's)")
    s.add_argument("--packing", type=float,
                   help="s of packing (default: the scene's; shorter for a quick sweep)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="another scene key for every run (repeatable)")
    s.add_argument("--from", dest="t_from", type=float, help="start of each analysis, s")
    s.add_argument("--jobs", type=int, default=1, help="local processes")
    s.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler")
    s.add_argument("--out", default="sweep", help="output directory (continued if there)")
    s.set_defaults(func=cmd_sweep)
    return p


def printable(text: str) -> str:
    """text with every control character but the newline escaped: a name or value taken
    from a scene or a run directory cannot move the cursor or clear the terminal."""
    return "".join(c if c == "\n" or c.isprintable() else ascii(c)[1:-1] for c in text)


def _error(message: str):
    print(f"bedload: error: {printable(message)}", file=sys.stderr)


def main(argv=None):
    args = parser().parse_args(argv)
    if args.command == "generate" and not args.explain and not args.scene:
        _error("generate needs a SCENE (or --explain)")
        return 2
    # numbers the engines and the sweep would take on trust: "timed out after -1 s"
    for name, low in (("timeout", 0.0), ("duration", 0.0), ("packing", None),
                      ("t_from", None)):
        value = getattr(args, name, None)
        if value is None:
            continue
        ok = math.isfinite(value) and (value > low if low is not None else
                                       name == "t_from" or value >= 0)
        if not ok:
            bound = {"timeout": " > 0", "duration": " > 0", "packing": " >= 0"}.get(name, "")
            _error(f"--{name.replace('t_', '')} {value:g}: must be a finite number{bound}")
            return 2
    for name in ("threads", "mpi", "jobs", "seeds", "workers"):
        value = getattr(args, name, None)
        if value is not None and value < 1:
            _error(f"--{name} {value}: must be 1 or more")
            return 2
    try:
        return args.func(args)
    except BedloadError as exc:
        _error(str(exc))
        return exc.exit_code
    except KeyboardInterrupt:
        print("bedload: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        _error("out of memory (bedload check estimates what a scene needs)")
        return 2
    except OSError as exc:
        # the file system refused (full, read-only, gone): the user's to fix, in one line
        where = f" {exc.filename}" if exc.filename else ""
        _error(f"cannot access{where}: {exc.strerror or exc}")
        return 2
    except BrokenPipeError:  # `bedload ... | head`: the reader left; not an error of ours
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
