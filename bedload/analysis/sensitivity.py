"""The model-form uncertainty of q*: how far q* of a case moves over the modelling
choices the paper leaves open (docs/analysis.md, "The model-form band").

A sensitivity table has a row per variant, engine and case, in the columns of the
campaign's sensitivity.csv (bedload.campaign.summary): `variant` (BASE for the paper's
case itself), `engine`, `shields` and `q_star`, the seeds' mean q*.
"""

from __future__ import annotations

import pandas as pd

BASE = "paper"  # the variant that is the paper's case (the sensitivity stage's "paper")
# variants that change the model rather than a choice the paper leaves open: two-way
# coupling in place of its one-way log law, as the report names it (the keys a variant
# changes) and as sensitivity.csv does (the campaign's variant's folder). They stand in
# the sensitivity table beside the others, but the band of the paper's model is not
# taken over them.
OTHER_MODEL = ("fluid.coupling = two-way", "two-way-coupling")
BAND_COLUMNS = ("engine", "shields", "q_min", "q_max", "variants", "lowest", "highest")


def model_form_band(table: pd.DataFrame) -> pd.DataFrame:
    """The model-form band of q* of each engine and tau*: the smallest and the largest q*
    among the paper's case and all its variants but those of OTHER_MODEL (`q_min`,
    `q_max`), how many variants it spans (`variants`, the paper's case not counted) and
    which give its ends (`lowest`, `highest`). A case has a band where both the paper's
    case and a variant of it have a q*; the statistical errors are not in it (they stand
    beside it)."""
    rows = []
    other = table["variant"].map(lambda v: any(part.strip() in OTHER_MODEL
                                               for part in str(v).split(","))).astype(bool)
    measured = table.loc[~other].dropna(subset=["q_star"])
    for (engine, shields), case in measured.groupby(["engine", "shields"], sort=True):
        variants = case.loc[case["variant"] != BASE, "variant"]
        if variants.empty or len(variants) == len(case):
            continue
        low, high = case.loc[case["q_star"].idxmin()], case.loc[case["q_star"].idxmax()]
        rows.append(dict(engine=engine, shields=shields, q_min=low["q_star"],
                         q_max=high["q_star"], variants=variants.nunique(),
                         lowest=low["variant"], highest=high["variant"]))
    return pd.DataFrame(rows, columns=list(BAND_COLUMNS))
