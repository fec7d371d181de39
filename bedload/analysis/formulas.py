"""Empirical bed-load formulas q* = f(tau*), read from reference/transport_formulas.csv
(bedload.data.transport_formulas_file), each with its source. Forms (t = tau*; a,
tc = tau_c and p = exponent from the file; q* = 0 at and below tc):

    excess          a (t - tc)^p                      Meyer-Peter & Mueller, Wong & Parker,
                                                      Fernandez Luque & van Beek
    nielsen         a sqrt(t) (t - tc)                Nielsen
    power           a t^p                             Wilson
    ashida_michiue  a t^p (1 - tc/t)(1 - sqrt(tc/t))  Ashida & Michiue
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import data

FORMS = {
    "excess": lambda t, a, tc, p: a * np.maximum(t - tc, 0.0) ** p,
    "nielsen": lambda t, a, tc, p: a * np.sqrt(t) * np.maximum(t - tc, 0.0),
    "power": lambda t, a, tc, p: a * t**p,
    "ashida_michiue": lambda t, a, tc, p: a * t**p * np.maximum(1.0 - tc / t, 0.0)
    * np.maximum(1.0 - np.sqrt(tc / t), 0.0),
}


def table() -> pd.DataFrame:
    """The formulas: id, name, form, a, tau_c, exponent, source."""
    with data.transport_formulas_file().open() as fh:
        return pd.read_csv(fh)


def evaluate(shields) -> pd.DataFrame:
    """q* of every formula at the Shields numbers given: one column per formula id, one
    row per tau*."""
    t = np.atleast_1d(np.asarray(shields, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        columns = {row.id: np.where(t > 0, FORMS[row.form](t, row.a, row.tau_c,
                                                          row.exponent), 0.0)
                   for row in table().itertuples()}
    return pd.DataFrame(columns, index=pd.Index(t, name="shields"))


def median(shields: float) -> float:
    """The median of the formulas at one tau*: the reference the paper's claims on its
    transport rate are read against."""
    return float(np.median(evaluate(shields).to_numpy()[0]))
