"""What was run: the scenes with their hash and key parameters, the runs with
their code, version and wall time, the beds they packed (bed.json of their analyses),
their solid fraction against height (bed.csv), the sweeps (sweep.json) and the
cross-checks' runs (summary.json), the campaign's stages, the machine and the commit."""

from __future__ import annotations

from ..cases import case_of, groups, label, shown, variant_of
from ..figures import embed, panels
from ..page import Cell, Missing, Section, Table, Text, num, pm
from ..provenance import machine, source

ANCHOR = "runs"
TITLE = "What was run"
LEGEND_LINES = 12  # beds the legend names one by one; more are named by preparation
KEY_PARAMETERS = (("tau*", lambda s: s.fluid.shields if s.fluid_on else "-"),
                  ("dt (s)", lambda s: s.time.dt), ("kn (N/m)", lambda s: s.contact.kn),
                  ("normal rule", lambda s: s.contact.normal_rule),
                  ("inertia", lambda s: s.particles.inertia),
                  ("bed", lambda s: s.bed.preparation if not s.explicit else "bodies"),
                  ("packing (s)", lambda s: s.time.packing if not s.explicit else "-"),
                  ("duration (s)", lambda s: s.time.duration),
                  ("grains", lambda s: s.n_particles), ("seed", lambda s: s.run.seed))


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "The scenes (scene.toml of every run directory and the campaign's "
                      "scenes/), the runs (meta.json), the beds they packed (bed.json and "
                      "bed.csv of their analyses), the sweeps (sweep.json), the runs of "
                      "each cross-check by suite and code (its summary.json), the campaign's "
                      "stages (campaign.json), the machine and the commit.")
    scene_rows = _scenes(inputs)
    if scene_rows:
        section.add(Table(["scene", "hash", "case", "variant", *[k for k, _ in KEY_PARAMETERS],
                           "run by"], scene_rows, "Scenes"))
    if inputs.runs:
        section.add(Table(["run directory", "code", "version", "status", "steps", "wall (s)",
                           "of it compiling (s)", "ns per particle-step"],
                          [[shown(r.dir, inputs.roots), r.code, r.meta.get("engine_version") or "",
                            _status(r.meta), r.meta.get("steps", ""),
                            num(r.meta.get("wall_time_s"), 3), num(r.meta.get("compile_s"), 3),
                            num(r.meta.get("ns_per_particle_step"), 3)] for r in inputs.runs],
                          "Runs"))
    else:
        section.add(Missing("run directories (meta.json and scene.toml)",
                            "bedload run SCENE --out DIR  (or bedload validate)"))
    beds = [r for r in inputs.runs if r.analysis is not None and r.analysis.bed is not None]
    if beds:
        section.add(_beds(beds, inputs.roots))
    section.add(_bed_profiles(inputs.runs))
    if inputs.sweeps:
        section.add(_sweeps(inputs))
    for xc in inputs.crosschecks:
        section.add(_crosscheck_runs(xc, inputs.roots))
    for where, record in inputs.campaigns:
        section.add(*_campaign(where, record, inputs.roots))
    if not inputs.campaigns:
        section.add(Missing("a campaign record (campaign.json: stages, machine, commit)",
                            "bedload validate [--quick]"))
    section.add(_provenance("this report was built", machine(), source()))
    return section


def _scenes(inputs) -> list:
    rows = []
    for scene_hash, runs in groups(inputs.runs, lambda r: r.scene.hash).items():
        scene = runs[0].scene
        rows.append([label(runs[0].dir), scene_hash, case_of(scene),
                     variant_of(scene) or "Table 1", *[num(f(scene)) for _, f in KEY_PARAMETERS],
                     ", ".join(sorted({r.code for r in runs}))])
    run_hashes = {r.scene.hash for r in inputs.runs}
    for name, scene in sorted(inputs.scenes.items()):
        if scene.hash not in run_hashes:
            rows.append([name, scene.hash, case_of(scene), variant_of(scene) or "Table 1",
                         *[num(f(scene)) for _, f in KEY_PARAMETERS], "(checked, not run)"])
    return rows


def _beds(runs, roots) -> Table:
    """The packed bed of each analysed run (docs/analysis.md, "The packed bed")."""
    rows = []
    for r in runs:
        b = r.analysis.bed
        rest = b.get("rest_time_s")
        rows.append([shown(r.dir, roots), b["preparation"], num(b.get("packing_s")),
                     num(rest, 3) if rest is not None else "-", b["n_loose"],
                     num(b["psi6_mean"], 3), num(b["crystalline_fraction"], 3),
                     num(b["coordination"], 3), num(b["solid_fraction_bulk"], 3),
                     num(b["roughness_d"], 3), pm(b["exposure_mean"], b["exposure_std"])])
    return Table(["run directory", "preparation", "packing (s)", "at rest after (s)",
                  "loose grains", "mean |psi_6|", "crystalline share", "contacts a grain",
                  "bulk solid fraction", "roughness (d)", "surface exposure (mean ± sd)"],
                 rows, "Packed beds at t = 0 (bed.json): order, contacts, solid fraction, "
                 "surface")


def _bed_profiles(runs):
    """The solid fraction of each analysed run's packed bed against height (bed.csv),
    one line a run, coloured by its preparation."""
    drawn = [r for r in runs if r.analysis is not None and r.analysis.bed_profile is not None
             and "solid_fraction" in r.analysis.bed_profile]
    if not drawn:
        return Missing("the solid fraction of the packed beds against height (bed.csv of "
                       "analysed runs)", "bedload analyze RUN_DIR  (or bedload sweep --out DIR)")
    fig, (ax,) = panels(1, width=5.0, height=4.4)
    preparations = list(dict.fromkeys(_preparation(r) for r in drawn))
    each = len(drawn) <= LEGEND_LINES
    for r in drawn:
        p, k = r.analysis.bed_profile, preparations.index(_preparation(r))
        ax.plot(p["solid_fraction"], p["y_over_d"], lw=0.9, color=f"C{k % 10}",
                label=f"{_preparation(r)}, {label(r.dir)}" if each else None)
    if not each:  # a campaign's hundreds of runs: a legend line a preparation
        for k, preparation in enumerate(preparations):
            n = sum(_preparation(r) == preparation for r in drawn)
            ax.plot([], [], color=f"C{k % 10}",
                    label=f"{preparation} ({n} run{'' if n == 1 else 's'})")
    ax.set(xlim=(0.0, 1.0), xlabel="solid fraction", ylabel="y/d",
           title="The packed beds at t = 0")
    ax.legend(fontsize=6)
    return embed(fig, "Solid fraction of each packed bed against height (bed.csv: the area of "
                      "the disks, the fixed row included, in horizontal slabs over the slab's "
                      "area; docs/analysis.md, \"The packed bed\"), a line a run, coloured by "
                      "its preparation")


def _preparation(run) -> str:
    """The bed's preparation as bed.json names it ("explicit" for placed bodies)."""
    return "explicit" if run.scene.explicit else run.scene.bed.preparation


def _sweeps(inputs) -> Table:
    rows = []
    for where, record in inputs.sweeps:
        statuses = [r.get("status", "?") for r in record.get("runs", {}).values()]
        rows.append([shown(where, inputs.roots), ", ".join(record.get("cases", [])),
                     record.get("seeds", ""), ", ".join(record.get("engines", [])),
                     num(record.get("duration")) or "the scene's",
                     num(record.get("packing")) or "the scene's",
                     ", ".join(f"{k} = {v}" for k, v in record.get("settings", {}).items()),
                     ", ".join(f"{statuses.count(s)} {s}" for s in dict.fromkeys(statuses)),
                     num(record.get("wall_time_s"), 3)])
    return Table(["sweep", "cases", "seeds", "engines", "duration (s)", "packing (s)",
                  "settings", "runs", "wall (s)"], rows, "Sweeps (bedload sweep)")


def _crosscheck_runs(xc, roots) -> Table:
    runs = xc.summary.get("runs", [])
    rows = []
    for (suite, code), of_code in groups(runs, lambda r: (r.get("suite"), r.get("code"))).items():
        statuses = [r.get("status", "?") for r in of_code]
        rows.append([suite, code, len(of_code),
                     ", ".join(f"{statuses.count(s)} {s}" for s in dict.fromkeys(statuses)),
                     num(sum(r.get("wall_s") or 0.0 for r in of_code), 3)])
    return Table(["suite", "code", "runs", "how they ended", "wall (s)"], rows,
                 f"Runs of the cross-check {shown(xc.dir, roots)} (its runs/, listed in "
                 f"summary.json)")


def _status(meta: dict) -> Cell:
    status = meta.get("status", "?")
    css = {"finished": "pass", "blown-up": "fail", "failed": "fail"}.get(status, "warn")
    return Cell(status + (" (forced past dt_crit)" if meta.get("forced") else ""), css)


def _campaign(where, record, roots) -> list:
    rows = [[s.get("name", "?"), Cell(s.get("status", "?"), {"done": "pass", "failed": "fail"}
                                      .get(s.get("status"), "warn")),
             num(s.get("wall_s"), 3), s.get("command", ""), s.get("reason", "")]
            for s in record.get("stages", [])]
    rows.append(["all", "", num(record.get("wall_s"), 3), "", ""])
    caption = (f"Campaign {shown(where, roots)} ({'quick' if record.get('quick') else 'full'}"
               f", {record.get('campaign', '?')}, started {record.get('started', '?')})")
    return [Table(["stage", "status", "wall (s)", "command", "note"], rows, caption),
            _provenance("the campaign ran", record.get("machine", {}), record.get("source", {}))]


def _provenance(what: str, host: dict, src: dict) -> Text:
    commit = src.get("commit")
    code = (f"commit {commit}{' with local changes' if src.get('dirty') else ''}"
            if commit else f"bedload {src.get('version', '?')} (no git checkout)")
    return Text(f"Where {what}: {host.get('cpu')}, {host.get('cores')} cores, "
                f"{host.get('memory_gb')} GB, {host.get('system')}; Python {host.get('python')},"
                f" numpy {host.get('numpy')}, numba {host.get('numba')}; {code}.")
