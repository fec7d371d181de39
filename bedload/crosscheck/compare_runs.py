"""`bedload compare RUN RUN [RUN ...]`: runs already on disk (written by `bedload run` in
any code) of one scene, analysed by the shared analysis (bedload.analysis) and each
compared with the first RUN, the reference.

It lives beside the suites because it judges as the sheared suite does
(bedload.crosscheck.sheared), with the same tolerances and the same `judge`:

- q* by the flux and by the seam crossings agree where |q - q_ref| is within K = 3
  combined errors (each a batch-averaged jackknife error; tolerance sheared.q_star) plus
  the bounds of the rows of the engines' equivalence tables that are not exact for the
  scene and differ between the two codes, each bound a fraction of q*;
- the profiles n(y), u_p(y), the mean and spread of the drag (Figs. 5, 6, 9, 10) and,
  where both runs count collisions alike, the collision frequency and free path
  (Fig. 11) are compared bin by bin with the combined errors
  (bedload.analysis.compare.compare_profiles), the rows' fractions added to every bin's
  error; a profile agrees where chi2/ndof stays below 1 + 3 sqrt(2/ndof), three standard
  deviations above its mean for two samples of one law (sheared.profile). A bin's own
  |z| is in bins.csv; judged one by one, the 60 bins of a profile would miss K about
  once in six comparisons of two samples of one law;
- the packing record: meta.json's `packing` (the bed's state when the flow started),
  the time to rest, the decay of the kinetic energy, and the coordination number and
  solid fraction of the packed bed, as the packing suite reads them
  (bedload.crosscheck.packing). A packing's path is chaotic, so those are shown; the
  solid fraction is judged where both beds were at rest when the flow started: two
  hexagonal beds of one scene differ only by their elastic compression
  (packing.solid_fraction).

Rows whose bound the sheared suite measures from native runs of two laws (spring_caps,
no_tension, inertia) have none here unless the user gives it (`--row-bound ROW=FRACTION`);
such a row is named as unbounded, and a difference it might explain reads "differ".

Runs of different scenes are refused (SceneMismatch) unless every differing key is
allowed; the seed never counts: two seeds are two samples of one scene, and the code is
not a scene key at all (meta.json names it).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.compare import compare_profiles, compare_scalars, summarize
from ..analysis.pipeline import Analysis, analyze
from ..engines import ENGINES, NATIVE, engine_module, equivalence
from ..errors import AnalysisError, BedloadError, RunDirError
from ..formats import COMPARE_SCHEMA as SCHEMA
from ..results import META, SCENE, Result, atomic_write, atomic_write_json, open_result
from ..scene import Scene
from . import packing
from .output import _clean
from .sheared import PROFILES, TRANSPORT, chi2_bound, scene_bounds
from .tolerances import judge, load, not_exact

Q_TOLERANCE = "sheared.q_star"
PROFILE_TOLERANCE = "sheared.profile"
PACKING_TOLERANCE = "packing.solid_fraction"
COLLISIONS = ("collision_frequency", "free_path_over_d")
# scene keys that do not make two scenes different: two seeds are two samples of one scene
EXCUSED = {"run.seed": "two seeds are two samples of one scene"}
# the packing record: (key, label, unit); only the solid fraction is judged
PACKING = (("at_rest", "bed at rest when the flow started", ""),
           ("vmax_final", "top speed of a loose grain when the flow started", "m/s"),
           ("ke_final", "kinetic energy when the flow started", "J"),
           ("time_to_rest", "time to rest (from the start of the packing)", "s"),
           ("ke_decay", f"kinetic energy down to {packing.DECAY:g} of its peak", "s"),
           ("coordination", "mean coordination number of the packed bed", ""),
           ("solid_fraction", "solid fraction of the packed bed", ""))
VERDICTS = ("agree", "differ", "shown")  # shown: a measured value, no verdict
COLUMNS = ("run", "code", "reference", "reference_code", "group", "quantity", "value",
           "value_err", "reference_value", "reference_err", "diff", "err", "measure",
           "statistic", "limit", "rows", "unbounded_rows", "verdict", "note")


class SceneMismatch(BedloadError):
    """The runs are of different scenes and not every differing key is allowed."""


@dataclass
class ComparedRun:
    """One run directory given to compare, read and analysed."""

    label: str  # as the user gave it
    result: Result
    scene: Scene
    engine: str
    route: str | None
    analysis: Analysis | None = None
    packing: dict = field(default_factory=dict)

    @property
    def code(self) -> str:
        """The code as the rows see it: LIGGGHTS' plain deck is a code of its own."""
        return self.engine if self.route in (None, "fix") else f"{self.engine}:{self.route}"


# -- reading ----------------------------------------------------------------------------
NOT_FINISHED = {"interrupted": "continue it with bedload run --resume {dir}",
                "running": "still running, or killed: bedload run --resume {dir} continues "
                           "a native run",
                "blown-up": "it blew up: meta.json's `error` says where",
                "failed": "its engine failed: meta.json's `error` says how"}


def open_run(path) -> ComparedRun:
    """A finished run directory with a sheared flow, or a one-line BedloadError. Links
    are not followed: the run directory and its meta.json and scene.toml must be its
    own."""
    path = Path(path)
    if path.is_symlink():
        raise RunDirError(f"{path} is a symbolic link; give the run directory itself")
    if not path.is_dir():
        raise RunDirError(f"{path}: no such run directory")
    for name in (META, SCENE):
        if (path / name).is_symlink():
            raise RunDirError(f"{path / name} is a symbolic link, not the run's own file")
    result = open_result(path)
    status = result.meta.get("status")
    if status != "finished":
        hint = NOT_FINISHED.get(status, "only a finished run is compared")
        raise RunDirError(f"{path} is not a finished run (status {status!r}): "
                          + hint.format(dir=path))
    if not (path / SCENE).is_file():
        raise RunDirError(f"{path} has no {SCENE}: not a run directory of bedload run")
    scene = result.scene
    if not scene.flow_on:
        raise AnalysisError(f"{path} is a run without a sheared flow: the bed-load "
                            f"analysis has nothing to compare")
    route = result.meta.get("route")
    return ComparedRun(str(path), result, scene, result.meta.get("engine", "?"),
                       route if isinstance(route, str) else None)


# -- scenes -----------------------------------------------------------------------------
def scene_keys(scene: Scene) -> dict:
    """{dotted key: value} of the resolved scene; the explicit bodies are one key."""
    out = {}
    for section, table in scene.to_dict().items():
        if section == "body":
            out["body"] = table
        else:
            out.update({f"{section}.{k}": v for k, v in table.items()})
    return out


def differing_keys(scenes: list) -> dict:
    """{key: [value in each scene, None where absent]} of the keys whose values are not
    all equal, the EXCUSED keys left out."""
    tables = [scene_keys(s) for s in scenes]
    keys = dict.fromkeys(k for t in tables for k in t)
    out = {}
    for k in keys:
        values = [t.get(k) for t in tables]
        if k not in EXCUSED and any(v != values[0] for v in values[1:]):
            out[k] = values
    return out


def _shown(value) -> str:
    return "absent" if value is None else "bodies" if isinstance(value, list) else repr(value)


def check_scenes(runs: list, allowed=()) -> dict:
    """The differing keys of the runs' scenes ({key: values}), all allowed; otherwise a
    SceneMismatch naming them. An allowed key that is no scene key is refused (a typo
    would otherwise allow nothing)."""
    valid = set(scene_keys(Scene())) | {"body"}
    for k in allowed:
        if k not in valid:
            near = difflib.get_close_matches(k, sorted(valid), n=1)
            raise BedloadError(f"--allow-different {k}: not a scene key"
                               + (f" (did you mean '{near[0]}'?)" if near else ""))
    differ = differing_keys([r.scene for r in runs])
    refused = [k for k in differ if k not in allowed]
    if refused:
        shown = "; ".join(f"{k}: " + ", ".join(f"{_shown(v)} in {r.label}"
                                               for v, r in zip(differ[k], runs))
                          for k in refused[:4])
        more = f"; and {len(refused) - 4} more" if len(refused) > 4 else ""
        raise SceneMismatch(f"the runs are of different scenes ({shown}{more}); compare "
                            f"them anyway with --allow-different {' '.join(refused)}")
    return differ


# -- the rows of the law ----------------------------------------------------------------
def law_rows(run: ComparedRun, tolerance_rows, given: dict) -> tuple[dict, dict]:
    """The rows (of `tolerance_rows`) of the run's code that are not exact for its scene:
    ({row: equivalence entry}, {row: the fraction of q* it may change, None where no
    bound is known}). The native model is the model: no rows."""
    if run.engine == NATIVE:
        return {}, {}
    if run.engine not in ENGINES:
        raise RunDirError(f"{run.label}: meta.json names the engine {run.engine!r}, not one "
                          f"of {', '.join(ENGINES)}: its law's rows are unknown")
    routed = run.route and "route" in engine_module(run.engine).OPTIONS
    options = {"route": run.route} if routed else {}
    table = equivalence(run.engine, run.scene, **options)
    computed = scene_bounds(run.scene)
    entries, fractions = {}, {}
    for r in not_exact(table, tolerance_rows):
        row = r["row"]
        entries[row] = dict(treatment=r["treatment"], how=r["how"])
        fractions[row] = given.get(row, computed.get(row))
    return entries, fractions


def pair_rows(run: ComparedRun, ref: ComparedRun, tolerance_rows, given: dict) -> tuple[dict, dict]:
    """The rows by which the two codes' laws may differ and their bounds: each code's
    own (one run's code against the model, then the model against the other's, so the
    bounds add). None: two runs of one code integrate one law."""
    if run.code == ref.code:
        return {}, {}
    table, fractions = {}, {}
    for r in (run, ref):
        entries, own = law_rows(r, tolerance_rows, given)
        for row, f in own.items():
            table.setdefault(row, entries[row])
            known = fractions.get(row, 0.0)
            fractions[row] = None if f is None or known is None else known + f
    return table, fractions


# -- the comparison ---------------------------------------------------------------------
@dataclass
class Comparison:
    runs: list
    differing: dict  # allowed differing keys: {key: values}
    records: list  # COLUMNS
    bins: pd.DataFrame  # every bin compared, with `run`
    warnings: list
    tolerances: dict  # the tolerances used: {name: (value, reason)}
    row_bounds: dict  # given by the user
    pair_rows: dict = field(default_factory=dict)  # run label -> {row: fraction or None}

    @property
    def counts(self) -> dict:
        return {v: sum(r["verdict"] == v for r in self.records) for v in VERDICTS}

    @property
    def agree(self) -> bool:
        return self.counts["differ"] == 0


def _verdict(status: str) -> str:
    return "agree" if status == "pass" else "differ"


def _rows_note(fractions: dict) -> tuple[str, str, str]:
    """(rows with a bound, rows without, their note) of a pair's rows."""
    bounded = {r: f for r, f in fractions.items() if f is not None}
    unbounded = [r for r, f in fractions.items() if f is None]
    note = ", ".join(f"{r} {f:.3g}" for r, f in bounded.items())
    if unbounded:
        note += ("; " if note else "") + (f"no bound for {', '.join(unbounded)} (measured "
                                          f"by native runs of two laws: --row-bound)")
    return ";".join(bounded), ";".join(unbounded), note


def _transport(run, ref, tol, table, fractions, base) -> list:
    out = []
    rows, unbounded, note = _rows_note(fractions)
    for key, label in TRANSPORT:
        t, r = run.analysis.transport, ref.analysis.transport
        z = compare_scalars(t[key], t[f"{key}_err"], r[key], r[f"{key}_err"])
        record = dict(base, group="transport", quantity=label, value=t[key],
                      value_err=t[f"{key}_err"], reference_value=r[key],
                      reference_err=r[f"{key}_err"], diff=z["diff"], err=z["err"],
                      measure="|z|", note=note)
        if not z["err"] > 0:  # nothing fluctuated (no motion at all): equal or not
            out.append(dict(record, statistic=abs(z["diff"]), limit=0.0, rows="",
                            unbounded_rows="", verdict="agree" if z["diff"] == 0 else "differ",
                            note="no statistical error"))
            continue
        case = {row: (f or 0.0) * abs(r[key]) / z["err"] for row, f in fractions.items()}
        v = judge(tol, t[key], r[key], table or None, norm=z["err"], case_bounds=case)
        out.append(dict(record, statistic=v["error"], limit=v["tolerance"],
                        rows=rows, unbounded_rows=unbounded, verdict=_verdict(v["status"])))
    return out


def sampled(analysis: Analysis) -> pd.DataFrame:
    """The profile bins that every batch of the analysis saw a grain in. A bin only some
    batches saw (the top of the flow, reached now and then) has an error from the spread
    of a handful of batch values, too few to trust: there two samples of one law differ
    by many such errors (9 at y/d = 19 in two seeds of a 3-layer bed)."""
    seen = (analysis.sums["count"] > 0).all(axis=0)
    return analysis.profiles[seen].reset_index(drop=True)


def _profiles(run, ref, tol, table, fractions, base) -> tuple[list, pd.DataFrame]:
    rows, unbounded, note = _rows_note(fractions)
    relative = sum(f for f in fractions.values() if f is not None)
    bins = compare_profiles(sampled(run.analysis), sampled(ref.analysis),
                            list(PROFILES + COLLISIONS), relative=relative)
    same_count = run.analysis.collision_method == ref.analysis.collision_method
    out = []
    for s in summarize(bins).itertuples():
        group = "collisions" if s.quantity in COLLISIONS else "profile"
        record = dict(base, group=group, quantity=f"{s.quantity}(y)", diff=s.mean_diff,
                      measure="chi2/ndof", statistic=s.chi2_ndof, rows=rows,
                      unbounded_rows=unbounded,
                      note=f"{s.ndof} of {s.bins} bins; max |z| {s.max_abs_z:.2g} at y/d = "
                           f"{s.y_max_z:g}" + (f"; rows {note}" if note else ""))
        if not s.ndof:
            out.append(dict(record, verdict="shown", note="no bin both runs hold with an "
                                                          "error"))
        elif group == "collisions" and not same_count:
            out.append(dict(record, limit=chi2_bound(s.ndof), verdict="shown",
                            note=f"counted differently ({run.analysis.collision_method} "
                                 f"against {ref.analysis.collision_method}: "
                                 f"docs/analysis.md, Collisions); " + record["note"]))
        else:
            v = judge(tol, s.chi2_ndof, chi2_bound(s.ndof), table or None,
                      case_bounds=dict.fromkeys(fractions, 0.0))
            out.append(dict(record, limit=chi2_bound(s.ndof), verdict=_verdict(v["status"])))
    return out, bins.assign(run=run.label)


def packing_record(result: Result, scene: Scene) -> dict:
    """The packing stage as its results hold it (empty for a scene without one): the
    state when the flow started (meta.json's `packing`) and, as the packing suite reads
    them, the time to rest, the decay time and the packed bed's coordination and solid
    fraction (bedload.crosscheck.packing)."""
    if scene.explicit or scene.time.packing <= 0:
        return {}
    out = {}
    meta = result.meta.get("packing")
    if isinstance(meta, dict):
        out["at_rest"] = meta.get("at_rest") if isinstance(meta.get("at_rest"), bool) else None
        for key in ("vmax_final", "ke_final"):
            value = meta.get(key)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            out[key] = float(value) if ok else math.nan
    f, e = result.frames, result.energy
    if not len(f) or not len(e):
        return out
    # the frame that ends the packing is the last at t <= 0 (to round-off of the step)
    times = np.unique(f["t"].to_numpy())
    before = times[times <= 0.5 * scene.time.dt]
    if not before.size:
        return out
    packed = f[f["t"] == before[-1]]
    stage = e[e["t"] <= before[-1]]
    t_rest = packing.time_to_rest(stage, scene.output.every) + scene.time.packing
    out.update(time_to_rest=t_rest if t_rest <= scene.time.packing + 0.5 * scene.time.dt
               else math.nan,
               ke_decay=packing.decay_time(stage) + scene.time.packing if len(stage) else
               math.nan,
               coordination=float(packed.loc[~packed["fixed"], "ncontact"].mean()),
               solid_fraction=packing.solid_fraction(packed, scene)
               if packed["fixed"].any() else math.nan)
    return out


def _packing(run, ref, tol, base) -> list:
    out = []
    a, b = run.packing, ref.packing
    for key, label, unit in PACKING:
        if key not in a and key not in b:
            continue
        va, vb = a.get(key), b.get(key)
        record = dict(base, group="packing", quantity=label + (f" ({unit})" if unit else ""),
                      value=va, reference_value=vb, verdict="shown", rows="",
                      unbounded_rows="", note="")
        if key == "at_rest":
            out.append(record)
            continue
        va, vb = (math.nan if v is None else float(v) for v in (va, vb))
        record.update(value=va, reference_value=vb, diff=va - vb)
        if key == "time_to_rest" and not (math.isfinite(va) and math.isfinite(vb)):
            record["note"] = "nan: not at rest when the packing ended"
        if key == "solid_fraction" and a.get("at_rest") and b.get("at_rest") \
                and math.isfinite(va) and math.isfinite(vb):
            scale = packing.compression(ref.scene) * packing.hexagonal_fraction(ref.scene)
            v = judge(tol, va, vb, None, scale=scale)
            record.update(measure="|diff|", statistic=v["error"], limit=v["tolerance"],
                          verdict=_verdict(v["status"]),
                          note="two hexagonal beds differ by their elastic compression")
        elif key == "solid_fraction":
            record["note"] = "not judged: a bed was not at rest when the flow started"
        out.append(record)
    return out


def compare(paths, allowed=(), t_from: float | None = None,
            row_bounds: dict | None = None) -> Comparison:
    """Read, check and analyse the runs at `paths` and compare each with the first."""
    given = dict(row_bounds or {})
    tolerances = load()
    tq, tp, ts = (tolerances[n] for n in (Q_TOLERANCE, PROFILE_TOLERANCE, PACKING_TOLERANCE))
    for row in given:
        if row not in tq.rows:
            raise BedloadError(f"--row-bound {row}: not a row the comparison of q* names "
                               f"(rows: {', '.join(tq.rows)})")
    paths = [str(p) for p in paths]
    if len(paths) < 2:
        raise BedloadError(f"compare needs two runs or more, got {len(paths)}")
    twice = sorted({p for p in paths if paths.count(p) > 1})
    if twice:
        raise BedloadError(f"{twice[0]} is given twice")
    runs = [open_run(p) for p in paths]
    differing = check_scenes(runs, allowed)
    warnings = [f"scene key {k} differs (allowed): " + ", ".join(
        f"{_shown(v)} in {r.label}" for v, r in zip(values, runs))
        for k, values in differing.items()]
    for r in runs:
        r.analysis = analyze(r.result, t_from=t_from)
        r.packing = packing_record(r.result, r.scene)
        t = r.analysis.transport
        if not t["stationary"]:
            warnings.append(f"{r.label}: its window is not stationary (the halves' q* differ "
                            f"by {t['drift_z']:.2g} errors): choose a later --from or a "
                            f"longer run")
        if r.packing.get("at_rest") is False:
            warnings.append(f"{r.label}: the bed was not at rest when the flow started "
                            f"(a longer time.packing)")
    ref = runs[0]
    records, bins, rows = [], [], {}
    for run in runs[1:]:
        table, fractions = rows[run.label] = pair_rows(run, ref, tq.rows, given)
        base = dict.fromkeys(COLUMNS, math.nan) | dict(
            run=run.label, code=run.code, reference=ref.label, reference_code=ref.code)
        records += _transport(run, ref, tq, table, fractions, base)
        profile_records, profile_bins = _profiles(run, ref, tp, table, fractions, base)
        records += profile_records
        bins.append(profile_bins)
        records += _packing(run, ref, ts, base)
    used = {n: dict(value=t.value, reason=t.reason) for n, t in
            ((Q_TOLERANCE, tq), (PROFILE_TOLERANCE, tp), (PACKING_TOLERANCE, ts))}
    return Comparison(runs, differing, records, pd.concat(bins, ignore_index=True),
                      warnings, used, given, {k: f for k, (_, f) in rows.items()})


# -- output -----------------------------------------------------------------------------
def summary(c: Comparison, figures: list) -> dict:
    """comparison.json (schema SCHEMA)."""
    runs = []
    for r in c.runs:
        t = r.analysis.transport
        runs.append(dict(run=r.label, dir=str(r.result.dir.resolve()), code=r.code,
                         engine=r.engine, route=r.route, seed=r.scene.run.seed,
                         scene_hash=r.scene.hash,
                         engine_version=r.result.meta.get("engine_version"),
                         t_from=t["t_from"], t_to=t["t_to"], q_star=t["q_star"],
                         q_star_err=t["q_star_err"], q_star_crossings=t["q_star_crossings"],
                         q_star_crossings_err=t["q_star_crossings_err"],
                         stationary=t["stationary"],
                         collisions=r.analysis.collision_method, packing=r.packing))
    return _clean(dict(
        schema=SCHEMA, reference=c.runs[0].label, k=c.tolerances[Q_TOLERANCE]["value"],
        agree=c.agree, counts=c.counts, runs=runs,
        differing_keys={k: [_shown(v) for v in values] for k, values in c.differing.items()},
        excused_keys=EXCUSED, row_bounds_given=c.row_bounds, pair_rows=c.pair_rows,
        warnings=c.warnings,
        records=c.records, tolerances=c.tolerances, figures=figures))


def _csv(path: Path, table: pd.DataFrame):
    text = table.to_csv(index=False, float_format="%.10g").encode()
    atomic_write(path, lambda fh: fh.write(text))


def _folder(path: Path) -> Path:
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        raise BedloadError(f"--out {path}: a symbolic link or a file; give a folder of its "
                           f"own")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BedloadError(f"cannot create {path}: {exc.strerror}") from None
    return path


def write(c: Comparison, out, figures: bool = True) -> list[Path]:
    """comparison.csv, bins.csv, figures/ and comparison.json (last: its presence says
    the rest is whole) in `out`; returns the paths written."""
    out = _folder(Path(out))
    _csv(out / "comparison.csv", pd.DataFrame(c.records, columns=COLUMNS))
    _csv(out / "bins.csv", c.bins)
    paths = [out / "comparison.csv", out / "bins.csv"]
    drawn = []
    if figures:
        from . import compare_figures
        drawn = compare_figures.draw(c, _folder(out / "figures"))
        paths += drawn
    atomic_write_json(out / "comparison.json",
                      summary(c, [str(p.relative_to(out)) for p in drawn]))
    return paths + [out / "comparison.json"]


def _number(x) -> str:
    if isinstance(x, bool) or x is None:
        return {True: "yes", False: "no", None: "?"}[x]
    return "nan" if math.isnan(x) else f"{x:.4g}"


def lines(c: Comparison) -> list[str]:
    """What `bedload compare` prints: one line per quantity compared, then the totals."""
    out = [f"reference: {c.runs[0].label} ({c.runs[0].code})"]
    for run in c.runs[1:]:
        note = _rows_note(c.pair_rows[run.label])[2]
        out.append(f"{run.label} ({run.code}): "
                   + (f"the laws' rows allow (fractions of q*): {note}" if note else
                      "the same law as the reference"))
    for r in c.records:
        parts = []
        if r["group"] == "transport":
            parts.append(f"{_number(r['value'])} +- {_number(r['value_err'])} against "
                         f"{_number(r['reference_value'])} +- {_number(r['reference_err'])}")
        elif r["group"] == "packing":
            parts.append(f"{_number(r['value'])} against {_number(r['reference_value'])}")
        if isinstance(r["measure"], str):
            parts.append(f"{r['measure']} {_number(r['statistic'])} (limit "
                         f"{_number(r['limit'])})")
        out.append(f"{r['run']} ({r['code']}) {r['quantity']}: {'; '.join(parts)}: "
                   f"{r['verdict']}"
                   + (f" [{r['note']}]" if r["verdict"] != "agree" and r["note"] else ""))
    out += [f"warning: {w}" for w in c.warnings]
    n = c.counts
    k = c.tolerances[Q_TOLERANCE]["value"]
    out.append(f"{n['agree']} agree, {n['differ']} differ, {n['shown']} shown (q* within "
               f"{k:g} combined errors plus the rows' bounds; a profile's chi2/ndof below "
               f"1 + 3 sqrt(2/ndof)): {'AGREE' if c.agree else 'DIFFER'}")
    return out


def parse_bounds(items) -> dict:
    """--row-bound ROW=FRACTION items as {row: fraction}."""
    out = {}
    for item in items or ():
        row, sep, value = item.partition("=")
        try:
            fraction = float(value)
        except ValueError:
            fraction = math.nan
        if not sep or not math.isfinite(fraction) or fraction < 0:
            raise BedloadError(f"--row-bound {item}: give ROW=FRACTION, a fraction of q* >= 0")
        out[row.strip()] = fraction
    return out


def main(args) -> int:
    """`bedload compare`: exit 0 where every judged quantity agrees, 1 where one differs
    (2, a BedloadError, for runs that cannot be compared)."""
    c = compare(args.runs, allowed=args.allow_different or (), t_from=args.t_from,
                row_bounds=parse_bounds(args.row_bound))
    write(c, args.out, figures=not args.no_figures)
    for line in lines(c):
        print(line)
    print(f"-> {args.out}")
    return 0 if c.agree else 1
