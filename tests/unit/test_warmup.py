"""`bedload warmup`'s scenes, read from the physics blocks each compiles (bedload.blocks):
no scene is there for nothing, and the shipped scenes need no kernel it leaves out. No
kernel is compiled here."""

from __future__ import annotations

from bedload import warmup
from bedload.blocks import kernels
from bedload.data import scene_names, scene_path
from bedload.scene import load_scene


def test_each_scene_compiles_a_kernel_no_earlier_one_does():
    seen = set()
    for changes in warmup.SCENES:
        own = set(kernels(warmup.scene(changes)))
        assert own - seen, warmup.name(changes)
        seen |= own


def test_the_shipped_scenes_need_no_other_kernel():
    compiled = {k for changes in warmup.SCENES for k in kernels(warmup.scene(changes))}
    for name in scene_names():
        assert set(kernels(load_scene(scene_path(name)))) <= compiled, name
