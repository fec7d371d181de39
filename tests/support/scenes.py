"""The tests' scenes: the paper's constants, an explicit-body scene with every optional
block off, the paper's bed, a small bed for the engine runs, and the shipped scenes,
found as users find them (`bedload.data`)."""

from __future__ import annotations

from bedload import Scene, load_scene
from bedload.data import scene_path

D = 0.005  # m, the paper's grain diameter (Table 1 scenes)
G = 9.81

# the small bed of the engine runs: quick, and packed through contacts by t = 0
SMALL_BED = {"bed.columns": 3, "bed.layers": 3, "time.dt": 2e-6, "time.packing": 0.02,
             "time.duration": 0.01, "output.every": 1e-3, "output.contacts": True}


def shipped(name: str) -> Scene:
    """A scene shipped with the package, by name ("paper_tau0.50")."""
    return load_scene(scene_path(name))


def _set(data: dict, dotted: str, value):
    section, _, key = dotted.partition(".")
    if not key:
        data[section] = value
        return
    data.setdefault(section, {})[key] = value


def explicit_scene(bodies, **dotted) -> Scene:
    """An explicit-body scene with every optional block off unless switched on:
    fluid and turbulence off, gravity 0, a 0.05 m periodic domain. `dotted` keys
    ("contact.eta_n": 8.0, ...) override the base before validation."""
    data = {
        "fluid": {"enabled": False},
        "turbulence": {"enabled": False},
        "run": {"gravity": 0.0},
        "domain": {"width": 0.05},
        "time": {"dt": 1e-7, "duration": 1e-4},
        "output": {"every": 1e-5},
        "body": [dict(b) for b in bodies],
    }
    for k, v in dotted.items():
        _set(data, k, v)
    return Scene.from_dict(data)


def paper_scene(**dotted) -> Scene:
    """The paper's bed (Table 1 constants, 5 columns, 14 loose layers, fixed row)."""
    scene = Scene()
    return scene.replace(**dotted) if dotted else scene


def small_bed(**dotted) -> Scene:
    return Scene().replace(**dict(SMALL_BED, **dotted))
