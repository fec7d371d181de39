"""Wrong model-form bands (bedload.analysis.sensitivity.model_form_band) that the band's
tests must catch: each takes a sensitivity table and returns a band of its columns."""

from __future__ import annotations

from bedload.analysis.sensitivity import BASE, model_form_band


def paper_row_alone(table):
    """Mutant: the band of the paper's q* alone."""
    band = model_form_band(table)
    paper = table[table["variant"] == BASE].set_index("shields")["q_star"]
    return band.assign(q_min=band["shields"].map(paper), q_max=band["shields"].map(paper))


def statistical_error(table):
    """Mutant: the paper's q* +- its statistical error taken for the band."""
    band = model_form_band(table)
    paper = table[table["variant"] == BASE].set_index("shields")
    q, err = band["shields"].map(paper["q_star"]), band["shields"].map(paper["q_star_err"])
    return band.assign(q_min=q - err, q_max=q + err)


MUTANTS = (paper_row_alone, statistical_error)
