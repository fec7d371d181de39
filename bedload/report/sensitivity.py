"""The sensitivity of q* as the report finds it: of every tau*, code and setting in which
the paper's case and a variant of it were run alike (the sensitivity stage's sweeps),
the seeds' mean q* of each, in the columns of the campaign's sensitivity.csv; and the
model-form band of q* (bedload.analysis.sensitivity) that every table of q* shows beside
it."""

from __future__ import annotations

import pandas as pd

from ..analysis.sensitivity import BASE, model_form_band
from ..analysis.stats import seed_mean
from .cases import case_of, groups, in_words, setting, variant_of
from .page import num

COLUMNS = ("variant", "engine", "case", "shields", "setting", "seeds", "q_star", "q_star_err")


def table(runs) -> pd.DataFrame:
    """A row per variant (BASE for the paper's case) of each tau*, code and setting in
    which the analysed bed runs among `runs` (transport.json) hold the paper's case and a
    variant, in first-seen order."""
    rows = []
    analysed = [r for r in runs if not r.scene.explicit and r.analysis and r.analysis.transport]
    for (tau, code, key), group in groups(analysed, lambda r: (r.scene.fluid.shields, r.code,
                                                               setting(r.scene))).items():
        variants = groups(group, lambda r: variant_of(r.scene))
        if "" not in variants or len(variants) < 2:
            continue
        for variant, of_variant in variants.items():
            mean, err, _ = seed_mean([r.analysis.transport["q_star"] for r in of_variant],
                                     [r.analysis.transport["q_star_err"] for r in of_variant])
            rows.append(dict(variant=variant or BASE, engine=code,
                             case=case_of(of_variant[0].scene), shields=tau,
                             setting=in_words(key), seeds=len(of_variant), q_star=mean,
                             q_star_err=err))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def bands(runs) -> pd.DataFrame:
    """The model-form band of q* of each code and tau* that the analysed runs give: the
    one source of every table's band."""
    return model_form_band(table(runs))


def band_text(found: pd.DataFrame, code: str, tau: float) -> str:
    """The band of `code` at `tau` in words, 'q_min .. q_max (n variants)'; 'not run'
    where no variant of that case was run alike."""
    band = found[(found["engine"] == code) & (found["shields"] == tau)]
    if band.empty:
        return "not run"
    b = band.iloc[0]
    return (f"{num(b['q_min'])} .. {num(b['q_max'])} ({b['variants']} variant"
            f"{'' if b['variants'] == 1 else 's'})")
