"""Analyses of results; they know frames and contacts, never engines.

    from bedload.analysis import analyze, write
    a = analyze(bedload.open_result("runs/tau150"))      # after the spin-up (window.py)
    a.profiles, a.layers, a.collisions, a.segments, a.transport, a.claims
    write(a, "runs/tau150/analysis")                      # the files of `bedload analyze`

Modules, one job each: window (time window, spin-up), sampling (frames as arrays,
sums per bin), stats (batch means, jackknife), profiles (Figs. 5, 6, 9, 10), modes
(Figs. 4, 7), transport (Fig. 8), collisions (Fig. 11), formulas (empirical q*), claims
(the paper's sentences), compare (two results bin by bin), sensitivity (the model-form
band of q*), figures, pipeline (all of it for one result). Definitions: docs/analysis.md.
"""

from .pipeline import Analysis, analyze, write  # noqa: F401
