"""Performance: the nanoseconds per particle-step of each code on the same
scenes, measured in one `bedload bench --json` run, and where the campaign's time went
(its stages, and the runs by code)."""

from __future__ import annotations

from ...engines import NATIVE
from ..cases import groups
from ..figures import embed, panels, rank, style
from ..page import Missing, Section, Table, num

ANCHOR = "performance"
TITLE = "Performance"


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "Speed of each code on the same scenes from one bench run (bench.json "
                      "of `bedload bench --json`, each case run in alternation, the fastest "
                      "of its rounds kept), and the wall time of the campaign's stages and of "
                      "the runs by code.")
    if inputs.bench:
        section.add(*_bench(inputs.bench))
    else:
        section.add(Missing("speed records (bench.json)",
                            "bedload bench --json --engines > bench.json"))
    stages = [(s["name"], s.get("wall_s")) for _, record in inputs.campaigns
              for s in record.get("stages", []) if s.get("wall_s")]
    by_code = {code: sum(r.meta.get("wall_time_s") or 0.0 for r in runs)
               for code, runs in groups(inputs.runs, lambda r: r.code).items()}
    for xc in inputs.crosschecks:
        for code, runs in groups(xc.summary.get("runs", []), lambda r: r.get("code")).items():
            key = f"{code} (crosscheck)"
            by_code[key] = by_code.get(key, 0.0) + sum(r.get("wall_s") or 0.0 for r in runs)
    if stages or by_code:
        section.add(_time_spent(stages, by_code))
    else:
        section.add(Missing("the wall times of a campaign (campaign.json) or of runs",
                            "bedload validate [--quick]"))
    return section


def _bench(records) -> list:
    by_case = groups(records, lambda r: (r["case"], r["n"]))
    native = {key: min((r["ns_per_particle_step"] for r in rs if r["code"] == NATIVE
                        and r["threads"] == 1), default=None) for key, rs in by_case.items()}
    rows = [[r["case"], r["n"], r["code"], r["threads"], r["steps"], num(r["wall_s"], 3),
             num(r["ns_per_particle_step"], 3),
             num(r["ns_per_particle_step"] / native[(r["case"], r["n"])], 3)
             if native[(r["case"], r["n"])] else "", num(r["peak_rss_mb"], 3)]
            for r in records]
    timed = [(k, rs) for k, rs in by_case.items()
             if any(r["ns_per_particle_step"] == r["ns_per_particle_step"] for r in rs)]
    fig, (ax,) = panels(1, width=max(5.0, 0.9 * len(timed) + 2.0), height=3.6)
    labels = [f"{case}\n({n})" for (case, n), _ in timed]
    variants = sorted({(r["code"], r["threads"]) for _, rs in timed for r in rs},
                      key=lambda v: (rank(v[0]), v[1]))
    width = 0.8 / max(len(variants), 1)
    for k, (code, threads) in enumerate(variants):
        xs, ys = [], []
        for i, (_, rs) in enumerate(timed):
            for r in rs:
                if (r["code"], r["threads"]) == (code, threads):
                    xs.append(i + (k - (len(variants) - 1) / 2) * width)
                    ys.append(r["ns_per_particle_step"])
        ax.bar(xs, ys, width, color=style(code)["color"], alpha=1.0 if threads == 1 else 0.55,
               label=f"{code}, {threads} thread{'s' if threads > 1 else ''}")
    ax.set_xticks(range(len(labels)), labels, fontsize=7)
    ax.set(yscale="log", ylabel="ns per particle-step")
    ax.legend(fontsize=7)
    return [embed(fig, "ns per particle-step of each code on the bench's cases (grains in "
                       "brackets)"),
            Table(["case", "grains", "code", "threads", "steps", "wall (s)",
                   "ns per particle-step", "x native", "peak MB"], rows, "Bench records")]


def _time_spent(stages, by_code):
    items = [(f"stage: {name}", wall) for name, wall in stages] + \
        [(f"runs: {code}", wall) for code, wall in by_code.items()]
    fig, (ax,) = panels(1, width=6.0, height=0.35 * len(items) + 1.2)
    ax.barh([label for label, _ in items], [wall for _, wall in items], color="tab:purple")
    ax.set(xlabel="wall time (s)")
    ax.invert_yaxis()
    return embed(fig, "Where the time went: the campaign's stages, and the runs found, "
                      "summed by code")
