"""A scene's physics blocks (bedload.blocks), the one answer the native kernel's
specialisation, the engines' templates and `bedload warmup` read."""

from __future__ import annotations

import math

import bedload
from bedload.blocks import KERNEL, kernels, physics_blocks
from bedload.engines.plan import plan
from bedload.schedule import schedule
from support.scenes import explicit_scene


def test_the_paper_has_every_block_but_the_counts_and_packs_without_turbulence():
    scene = bedload.Scene()
    b = physics_blocks(scene)
    assert b.kernel() == tuple(k for k in KERNEL if k not in ("collisions", "two_way"))
    packing, sheared = schedule(scene).stages
    assert not b.at(packing).turbulence and b.at(sheared).turbulence
    assert kernels(scene) == [b.at(packing).kernel(), b.kernel()]
    assert b.fixed and b.packing and b.origin and not b.contacts


def test_a_block_the_scene_switches_off_is_off():
    no_friction = physics_blocks(bedload.Scene().replace(**{"contact.mu": 0.0}))
    assert not no_friction.friction and not no_friction.cap_s and no_friction.cap_n
    no_caps = physics_blocks(bedload.Scene().replace(**{"contact.en_max": math.inf,
                                                        "contact.es_max": math.inf}))
    assert not no_caps.caps
    dry = physics_blocks(bedload.Scene().replace(**{"fluid.enabled": False,
                                                    "turbulence.enabled": False}))
    assert not (dry.fluid or dry.added_mass or dry.turbulence or dry.origin)
    weightless = physics_blocks(explicit_scene([dict(x=0.01, y=0.01)],
                                               **{"run.gravity": 0.0}))
    assert not weightless.gravity


def test_bodies_have_no_packing_and_a_fixed_grain_only_where_one_is():
    loose = explicit_scene([dict(x=0.01, y=0.01), dict(x=0.02, y=0.01)])
    pinned = explicit_scene([dict(x=0.01, y=0.01), dict(x=0.02, y=0.01, fixed=True)])
    assert not physics_blocks(loose).packing and not physics_blocks(loose).fixed
    assert physics_blocks(pinned).fixed and not physics_blocks(pinned).origin


def test_the_engines_render_the_scenes_blocks():
    for scene in (bedload.Scene(), bedload.Scene().replace(**{"output.contacts": True})):
        assert plan(scene).blocks == physics_blocks(scene)
