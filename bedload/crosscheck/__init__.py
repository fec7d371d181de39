"""Cross-code verification (`bedload crosscheck`): the same setups in the native model,
YADE and LIGGGHTS, judged against exact results and against each other, every difference
inside a tolerance of reference/crosscheck_tolerances.toml or named by a row of the
engines' equivalence table. docs/crosscheck.md describes the suites and the output.

    from bedload.crosscheck import crosscheck, engine_equivalent
    summary = crosscheck(["impacts"], quick=True, out="xc")   # also writes xc/summary.json
"""

from .runner import crosscheck
from .variants import ENGINE_EQUIVALENT, engine_equivalent

__all__ = ["crosscheck", "engine_equivalent", "ENGINE_EQUIVALENT"]
