"""The two laws a cross-check runs a scene under.

"model" is the scene as written: the paper's law (incremental springs with caps, the
"paper" no-tension rule, the disk inertia of eq. 3). "engine-equivalent" sets the keys
where YADE and LIGGGHTS cannot follow the model to what both engines do, so that the
three codes integrate one law and any difference left is numerical or a row of the
engines' equivalence table that the scene cannot switch (`bedload.engines.equivalence`):

    contact.normal_rule = "clip"    the engines' NORMAL_RULE: the total normal force clipped
                                    at zero (row no_tension)
    particles.inertia   = "sphere"  sigma pi d^5/60 (row inertia; LIGGGHTS adds C_M rho to
                                    the density of its rotation too, so with a fluid its
                                    spin inertia stays (sigma + C_M rho)/sigma times larger)
    contact.en_max      = inf       no cap on the normal spring (row spring_caps)
    contact.es_max      = inf       no cap on the tangential spring (row spring_caps)
"""

from __future__ import annotations

import math

from ..engines import EXTERNAL, engine_module
from ..scene import Scene


# the normal rule is the engines' own (every engine's: tests/unit/test_engine_facts.py)
ENGINE_EQUIVALENT = {"contact.normal_rule": engine_module(EXTERNAL[0]).NORMAL_RULE,
                     "particles.inertia": "sphere", "contact.en_max": math.inf,
                     "contact.es_max": math.inf}
VARIANTS = ("model", "engine-equivalent")


def engine_equivalent(scene: Scene) -> Scene:
    """`scene` with the engine-equivalent set of keys (ENGINE_EQUIVALENT)."""
    return scene.replace(**ENGINE_EQUIVALENT)


def variant(scene: Scene, name: str) -> Scene:
    """`scene` under the law `name` (one of VARIANTS)."""
    if name == "model":
        return scene
    if name == "engine-equivalent":
        return engine_equivalent(scene)
    raise ValueError(f"unknown variant {name!r} (one of {', '.join(VARIANTS)})")
