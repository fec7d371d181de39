"""Contact loads of a result: what the bed puts on its fixed row (once
packed in still water, the fixed row carries the submerged weight of the loose grains)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..results import Result


def load_on_fixed_row(result: Result) -> pd.Series:
    """Downward force (N) of the contacts on the fixed grains, per saved frame (index t).
    (fx, fy) of a contact is the force that j exerts on i: on a fixed i it is (fx, fy),
    on a fixed j it is -(fx, fy). Needs output.contacts; pairs of two fixed grains carry
    no motion and are never listed."""
    contacts = result.contacts
    if contacts.empty:
        return pd.Series(dtype=float, name="load")
    f = result.frames
    fixed_ids = f.loc[f["fixed"], "id"].unique()
    i_fixed = contacts["i"].isin(fixed_ids).to_numpy()
    j_fixed = contacts["j"].isin(fixed_ids).to_numpy()
    down = np.where(i_fixed, -contacts["fy"], np.where(j_fixed, contacts["fy"], 0.0))
    return contacts.assign(load=down).groupby("t")["load"].sum()
