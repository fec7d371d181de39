"""How the report groups runs: by the paper case (tau*) of their scene, by the variant
(the scene keys that differ from that paper case), by code, over seeds."""

from __future__ import annotations

from pathlib import Path

from ..scene import Scene

# keys that say how long, how often and with which seed a case ran, not which case
NOT_A_VARIANT = ("time.", "output.", "run.seed")


def flat(scene: Scene) -> dict:
    """The scene's keys as {"section.key": value} (explicit bodies left out)."""
    return {f"{section}.{key}": value for section, table in scene.to_dict().items()
            if section != "body" for key, value in table.items()}


def case_of(scene: Scene) -> str:
    if scene.explicit:
        return f"explicit, {len(scene.body)} bodies"
    return f"tau* = {scene.fluid.shields:g}"


def variant_of(scene: Scene) -> str:
    """The keys in which a bed scene differs from the paper's case at its tau* (the
    defaults of Table 1), e.g. 'fluid.origin_offset = 0.5'; '' for the paper's case."""
    if scene.explicit:
        return ""
    paper = flat(Scene().replace(**{"fluid.shields": scene.fluid.shields}))
    ours = flat(scene)
    return ", ".join(f"{k} = {ours[k]}" for k in sorted(ours)
                     if not k.startswith(NOT_A_VARIANT) and ours[k] != paper[k])


def shown(path: Path, roots) -> str:
    """A path as the reader gave it: relative to the root it was found under."""
    path = Path(path)
    for root in roots:
        try:
            rel = path.resolve().relative_to(Path(root).resolve())
        except ValueError:
            continue
        return str(Path(root) / rel)
    return str(path)


def setting(scene: Scene) -> tuple:
    """How finely and how long a scene runs: (time.dt, time.packing, time.duration). Runs
    of one case, variant and code in one setting are seeds of one another; the same case
    run longer (a sweep) and shorter (a sensitivity stage) is not pooled."""
    return (scene.time.dt, scene.time.packing, scene.time.duration)


def in_words(key: tuple) -> str:
    dt, packing, duration = key
    return f"{duration:g} s after {packing:g} s of packing, dt {dt:g} s"


def longest(runs) -> list:
    """Of runs of one case, variant and code, the seeds of the setting that averaged
    longest in all (their analyses' windows summed; their durations where none is
    analysed)."""
    sets = groups(runs, lambda r: setting(r.scene))
    return max(sets.values(), key=lambda g: sum(r.analysis.span if r.analysis
                                                else r.scene.time.duration for r in g))


def label(path: Path) -> str:
    """A run directory's short name: its folder and the one above (a sweep's
    paper_tau1.50/seed1, the campaign's sensitivity/paper)."""
    path = Path(path)
    return f"{path.parent.name}/{path.name}" if path.parent.name else path.name


def groups(runs, key):
    """{key(run): [runs]} in first-seen order."""
    out = {}
    for run in runs:
        out.setdefault(key(run), []).append(run)
    return out
