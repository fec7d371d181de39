"""The transport rate (the paper's Fig. 8): q* of every analysed paper case
against tau*, from the flux and from the seam crossings (transport.json), beside the
empirical formulas (bedload.analysis.formulas); and its sensitivity to the modelling
choices the paper leaves open (the scene keys a variant changes: the spring caps, the
inertia, the flow origin offset, the exposure, the turbulence renewal time), each
against the paper's case at the same tau*, with its trend in tau* and the model-form band
of q* (the range of q* over the paper's case and its variants, beside q* in every table of
it); the threshold of motion on each bed (the threshold stage); and q* against the
periodic width and the bed's depth (the convergence stage, bedload.report.convergence). A
seed mean's error is the larger of the
runs' errors propagated and the seeds' spread over sqrt(n) (bedload.analysis.stats); beside
q* stands each window's stationarity test (transport.json's `stationary`, `drift_z`)."""

from __future__ import annotations

import math

import numpy as np

from ...analysis import formulas
from ...analysis.sensitivity import BASE
from ...analysis.stats import seed_mean
from .. import convergence, sensitivity
from ..cases import case_of, groups, in_words, longest, setting, variant_of
from ..figures import embed, panels, style
from ..page import Cell, Check, Missing, Section, Table, num, pm

ANCHOR = "transport"
TITLE = "Transport rate"
AGREE_SIGMAS = 2.0  # flux and crossings agree within this many combined errors


def _rate(runs, key="q_star"):
    mean, err, _ = seed_mean([r.analysis.transport[key] for r in runs],
                             [r.analysis.transport[f"{key}_err"] for r in runs])
    return mean, err


def _steady(runs) -> Cell:
    """The runs' stationarity tests: every window steady, or which were not (seed: the
    halves' difference in combined errors); a run analysed before the test has none."""
    tested = [r for r in runs if "stationary" in r.analysis.transport]
    if not tested:
        return Cell("not tested", "warn")
    drifting = [r for r in tested if not r.analysis.transport["stationary"]]
    if not drifting:
        return Cell(f"steady ({len(tested)} of {len(runs)})", "pass")
    return Cell("NOT STATIONARY: " + ", ".join(
        f"seed {r.scene.run.seed} (drift {num(r.analysis.transport['drift_z'], 2)})"
        for r in drifting) + f" of {len(runs)}", "fail")


def analysed(inputs):
    return [r for r in inputs.runs if not r.scene.explicit and r.analysis
            and r.analysis.transport]


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "q* = q / sqrt((s-1) g d^3) against tau*, from the flux and from the "
                      "grains crossing the periodic seam, seeds averaged, beside the empirical "
                      "formulas; then how q* moves with the keys a variant changes, against "
                      "the paper's case at the same tau*.")
    runs = analysed(inputs)
    found, bands = sensitivity.table(runs), sensitivity.bands(runs)
    if not runs:
        section.add(Missing("q* of the paper's cases (transport.json of analysed runs)",
                            "bedload sweep --out DIR  (or bedload analyze RUN_DIR)"))
    else:
        section.add(*_rate_figure([r for r in runs if not variant_of(r.scene)], bands))
    section.add(*_sensitivity(found, bands))
    section.add(*_threshold(inputs))
    section.add(*convergence.blocks(inputs))
    return section


def _rate_figure(runs, bands) -> list:
    """q* of each case and code: the figure from the setting that averaged longest, the
    table every setting, with the case's model-form band (`bands`)."""
    fig, (ax,) = panels(1, width=6.0, height=4.4)
    rows = []
    for (tau, code), of_code in groups(runs, lambda r: (r.scene.fluid.shields,
                                                        r.code)).items():
        drawn = longest(of_code)
        for key, group in groups(of_code, lambda r: setting(r.scene)).items():
            flux, crossings = _rate(group), _rate(group, "q_star_crossings")
            t = group[0].analysis.transport
            rows.append([f"{tau:g}", code, in_words(key), len(group), pm(*flux), _steady(group),
                         pm(*crossings), f"{num(t['t_from'])} .. {num(t['t_to'])}"
                         + (" (from the data)" if t.get("window_rule") == "data" else ""),
                         _agreement(flux, crossings),
                         sensitivity.band_text(bands, code, tau),
                         "yes" if key == setting(drawn[0].scene) else ""])
        flux, crossings = _rate(drawn), _rate(drawn, "q_star_crossings")
        st = style(code)
        band = bands[(bands["engine"] == code) & (bands["shields"] == tau)]
        if len(band) and band["q_max"].iloc[0] > 0:  # the model-form band, a bar behind
            ax.plot([tau, tau], [max(band["q_min"].iloc[0], 1e-4), band["q_max"].iloc[0]],
                    lw=6, alpha=0.25, color=st["color"], solid_capstyle="butt")
        ax.errorbar([tau], [flux[0]], yerr=[flux[1]], ls="none", ms=6, **st)
        ax.errorbar([tau], [crossings[0]], yerr=[crossings[1]], ls="none", ms=6, mfc="none",
                    **st)
    taus = np.geomspace(0.03, 6.0, 200)
    curves = formulas.evaluate(taus)
    table = formulas.table()
    for f in table.itertuples():
        ax.plot(taus, curves[f.id], lw=0.9, label=f.name)
    for code in dict.fromkeys(r.code for r in runs):
        ax.plot([], [], ls="none", label=f"{code}: flux (filled), crossings (open)",
                **style(code))
    measured = [float(v) for r in runs for v in (r.analysis.transport["q_star"],
                                                 r.analysis.transport["q_star_crossings"])
                if float(v) > 0]
    top = 3.0 * max(measured + [1.0])
    ax.set(xscale="log", yscale="log", xlabel="tau*", ylabel="q*",
           ylim=(max(1e-4, min(measured + [top]) / 30.0), top))
    ax.legend(fontsize=6)
    return [embed(fig, "Fig. 8: transport rate against tau*, with the empirical formulas; "
                       "the wide pale bar behind a point is its model-form band"),
            Table(["tau*", "code", "runs of", "seeds", "q* (flux)", "stationarity",
                   "q* (crossings)", "window (s)", "flux and crossings", "model-form band",
                   "in the figure"], rows,
                  "Transport rate of each case, code and setting; the figure shows the "
                  "setting that averaged longest; stationarity: the q* of each window's "
                  "halves differ by at most three combined errors; the model-form band: "
                  "the range of q* over the paper's case and its variants (the sensitivity "
                  "stage's sweeps), not run where no variant of the case was"),
            Table(["formula", "form", "a", "tau_c", "exponent", "source"],
                  [[f.name, f.form, num(f.a), num(f.tau_c), num(f.exponent), f.source]
                   for f in table.itertuples()],
                  "The empirical formulas (bedload.analysis.formulas: excess a (t - tc)^p, "
                  "nielsen a sqrt(t) (t - tc), power a t^p, ashida_michiue a t^p (1 - tc/t)"
                  " (1 - sqrt(tc/t)); t = tau*)")]


def _agreement(a, b) -> Cell:
    combined = math.hypot(a[1], b[1])
    if not combined > 0:
        return Cell("no error to judge", "warn")
    z = abs(a[0] - b[0]) / combined
    return Cell(f"agree (z = {z:.2f})" if z <= AGREE_SIGMAS else f"differ (z = {z:.2f})",
                "pass" if z <= AGREE_SIGMAS else "fail")


def _sensitivity(found, bands) -> list:
    """Each variant against the paper's case of the same tau*, code and setting (`found`,
    the sensitivity table); the relative change against tau* (its trend); and the
    model-form band of q* of each case (`bands`)."""
    if found.empty:
        return [Missing("q* of variants beside the paper's case at the same tau* (the spring "
                        "caps, the inertia, the flow origin offset, the exposure, the "
                        "turbulence renewal time)", "bedload validate --only sensitivity")]
    base = {(r.engine, r.shields, r.setting): (r.q_star, r.q_star_err)
            for r in found.itertuples() if r.variant == BASE}
    rows, changes = [], []
    for r in found[found["variant"] != BASE].itertuples():
        q, paper = (r.q_star, r.q_star_err), base[(r.engine, r.shields, r.setting)]
        change = (q[0] - paper[0], math.hypot(q[1], paper[1]))
        # relative to a q* that is not zero within two errors (tau* = 0.05)
        relative = change[0] / paper[0] if abs(paper[0]) > 2 * paper[1] else math.nan
        rows.append([r.case, r.engine, r.setting, r.variant, pm(*q), pm(*paper), pm(*change),
                     num(relative, 3)])
        changes.append(dict(tau=r.shields, variant=r.variant, base=paper, change=change))
    return [Table(["case", "code", "runs of", "variant", "q*", "q* of the paper's case",
                   "change", "relative change"], rows,
                  "Sensitivity of q*: each variant against the paper's case run alike"),
            *_trend(changes), _band(bands)]


def _trend(changes) -> list:
    drawn = [c for c in changes if abs(c["base"][0]) > 2 * c["base"][1]]
    if len({c["tau"] for c in drawn}) < 2:
        return []
    fig, (ax,) = panels(1, width=6.0, height=4.0)
    for variant, of_variant in groups(drawn, lambda c: c["variant"]).items():
        of_variant.sort(key=lambda c: c["tau"])
        ax.errorbar([c["tau"] for c in of_variant],
                    [c["change"][0] / c["base"][0] for c in of_variant],
                    yerr=[c["change"][1] / c["base"][0] for c in of_variant], capsize=3,
                    marker="o", ms=4, label=variant)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set(xscale="log", xlabel="tau*", ylabel="change of q*, relative to the paper's case",
           title="Model form: each choice against tau*")
    ax.legend(fontsize=6)
    return [embed(fig, "The relative change of q* under each modelling choice against "
                       "tau*, with its error (the seeds' errors of both sweeps combined)")]


def _band(bands) -> Table:
    """The model-form band of q* of each case: the range of q* over the paper's case and
    its variants (bedload.analysis.sensitivity)."""
    rows = [[f"{b.shields:g}", b.engine, sensitivity.band_text(bands, b.engine, b.shields),
             num(b.q_max - b.q_min, 3), b.lowest, b.highest] for b in bands.itertuples()]
    return Table(["tau*", "code", "model-form band of q*", "its width", "lowest q* from",
                  "highest q* from"], rows,
                 "The model-form uncertainty of q*: the smallest and largest q* of the "
                 "paper's case and its variants, and the runs that give them")


def _threshold(inputs) -> list:
    """q* against tau* near the threshold of motion on each bed (the threshold stage), and
    each bed's threshold (bedload.analysis.threshold) beside the Shields curve."""
    rates, found = inputs.threshold, inputs.thresholds
    if found is None or rates is None:
        return [Missing("q* against tau* from 0.02 to 0.3 on each bed, and its threshold of "
                        "motion", "bedload validate --only threshold")]
    fig, (ax,) = panels(1, width=6.0, height=4.0)
    for k, (bed, g) in enumerate(rates.groupby("bed", sort=False)):
        g = g.sort_values("shields")
        # q* <= 0 (nothing moved) is drawn at the axis' floor
        ax.errorbar(g["shields"], np.maximum(g["q_star"], 1e-5), yerr=g["q_star_err"],
                    marker="os^v"[k % 4], ms=4, capsize=3, label=bed)
    for row in found.itertuples():
        if math.isfinite(row.tau_c):
            ax.axvline(row.tau_c, color="0.4", lw=0.8, ls="--")
    q_ref = float(found["q_ref"].iloc[0])
    ax.axhline(q_ref, color="0.5", lw=0.8, ls=":", label=f"q* = {q_ref:g} (the reference)")
    ax.axvline(float(found["shields_curve"].iloc[0]), color="tab:red", lw=0.9,
               label="Shields curve (Soulsby & Whitehouse 1997)")
    ax.set(yscale="log", ylim=(1e-5, None), xlabel="tau*", ylabel="q*",
           title="The threshold of motion")
    ax.legend(fontsize=6)
    table = [[row.bed, pm(row.tau_c, row.err), f"{num(row.below, 3)} .. {num(row.above, 3)}",
              num(row.q_ref), num(row.d_star, 3), num(row.shields_curve, 3),
              num(row.tau_c / row.shields_curve, 3)] for row in found.itertuples()]
    points = [[r.bed, num(r.shields, 3), int(r.seeds), pm(r.q_star, r.q_star_err),
               _spin_up(r)] for r in rates.itertuples()]
    return [embed(fig, "q* against tau* on each bed near the threshold (seed means with "
                       "their errors; q* at or below zero drawn at 1e-5), the reference rate "
                       "and each bed's threshold (dashed)"),
            Table(["bed", "tau*_c (model)", "between tau*", "q* reference", "D*",
                   "tau*_c (Shields curve)", "model / curve"], table,
                  "The threshold of motion: the tau* at which q* reaches the reference "
                  "rate (bedload.analysis.threshold), its error from the seeds' errors, "
                  "against the Soulsby & Whitehouse (1997) fit of the Shields curve at D*"),
            Table(["bed", "tau*", "seeds", "q*", "spin-up (s)"], points,
                  "q* of each bed and tau* of the threshold stage, and the spin-up: from the "
                  "flow's start to the flux reaching half its stationary value (the window "
                  "rule's t_half), mean and spread over the seeds, where the bed moves")]


def _spin_up(row) -> str:
    mean, sd = getattr(row, "spin_up_s", math.nan), getattr(row, "spin_up_sd", math.nan)
    if not math.isfinite(mean):
        return "nothing moves"
    return f"{num(mean, 3)} (sd {num(sd, 2)})" if math.isfinite(sd) else num(mean, 3)


def checks(inputs) -> list:
    out = []
    runs = analysed(inputs)
    for (case, variant, code, key), group in groups(
            runs, lambda r: (case_of(r.scene), variant_of(r.scene), r.code,
                             setting(r.scene))).items():
        cell = _agreement(_rate(group), _rate(group, "q_star_crossings"))
        out.append(Check(f"q* from the flux against the seam crossings, {case}"
                         + (f", {variant}" if variant else "") + f", {key[2]:g} s runs",
                         "the same transport", f"{AGREE_SIGMAS:g} combined errors",
                         {code: cell.text}, cell.css == "pass" if cell.css != "warn" else None,
                         ANCHOR))
    return out
