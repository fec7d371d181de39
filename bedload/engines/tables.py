"""What the engines' equivalence tables share: the rows a scene's own options decide,
and the table as text."""

from __future__ import annotations

import math
import textwrap

from ..placement import initial_bodies
from ..scene import Scene
from ..stability import restitution

FLUID_ROWS = ("added_mass", "buoyancy", "drag_law", "log_law_flow", "turbulence")


def resolved_table(base: dict, scene: Scene | None) -> dict:
    """A copy of an engine's equivalence table, with the rows the scene decides filled in."""
    table = {k: dict(v) for k, v in base.items()}
    if scene is not None:
        resolve_rows(table, scene)
    return table


def resolve_rows(table: dict, scene: Scene):
    """Rows of an equivalence table that the scene's own options decide (both engines)."""
    c = scene.contact
    if c.normal_rule == "clip":
        table["no_tension"] = dict(treatment="exact", how=table["no_tension"]["how"]
                                   + "; this scene uses that rule")
    else:
        m_pair = 0.5 * scene.mass
        zeta = c.eta_n / (2.0 * math.sqrt(m_pair * c.kn))
        table["no_tension"]["how"] += (
            f"; this scene: pair restitution {restitution(zeta, 'clip'):.5f} against the "
            f"paper's {restitution(zeta, 'paper'):.5f}")
    if scene.cap_n is None and scene.cap_s is None:
        table["spring_caps"] = dict(treatment="exact", how="the scene has no caps "
                                    "(en_max = es_max = inf)")
    else:
        notes = []
        if scene.cap_n is not None:
            notes.append(f"en_max binds beyond an overlap of "
                         f"{c.en_max / c.kn / scene.particles.diameter:.3g} d")
        if scene.cap_s is not None and scene.friction_on:
            notes.append(f"es_max only where mu e_n > es_max, e_n > {c.es_max / c.mu:.3g} N")
        table["spring_caps"]["how"] += "; this scene: " + ", ".join(notes or ["inactive"])
    unused = []
    if not scene.fluid_on:
        unused += [(r, "fluid.enabled = false") for r in FLUID_ROWS]
    elif not scene.turbulence_on:
        unused.append(("turbulence", "turbulence.enabled = false"))
    if not scene.friction_on:
        unused += [("slip_rule", "contact.mu = 0"), ("tangential_spring", "contact.mu = 0")]
    if not initial_bodies(scene).fixed.any():
        unused.append(("fixed_row", "no fixed grain"))
    for row, why in unused:
        table[row] = dict(treatment="unused", how=f"not rendered: {why}")
    if scene.fluid_on and scene.fluid.coupling == "two-way":
        table["log_law_flow"] = dict(
            treatment="absent", how="the scene's two-way fluid column (fluid.coupling = "
            "\"two-way\") is not rendered: the engine's input carries the one-way log law "
            "only, so a two-way scene is refused in one line (docs/coupling.md, \"Not done "
            "yet\")")


def explain(table: dict, title: str, columns: int = 100) -> str:
    """The equivalence table of one engine as aligned text, `how` wrapped to `columns`."""
    width = max(len(k) for k in table)
    indent = " " * (width + 16)
    lines = [f"{title}: how each element of the model is treated", ""]
    for element, row in table.items():
        lines.append(textwrap.fill(row["how"], columns, initial_indent=indent,
                                   subsequent_indent=indent))
        lines[-1] = f"{element:<{width}}  {row['treatment']:<12}  " + lines[-1][width + 16:]
    return "\n".join(lines)
