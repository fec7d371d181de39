"""Data files that ship inside the package (the top-level reference/ and templates/ of a
checkout are linked into it as bedload/reference and bedload/templates), found through
importlib.resources, so a wheel, an editable install and a checkout find them alike.

    reference/scenes/*.toml               the paper's five cases and the verification scenes
    reference/transport_formulas.csv      empirical bed-load formulas (bedload.analysis.formulas)
    reference/claims.csv                  the paper's claims (bedload.analysis.claims)
    reference/crosscheck_tolerances.toml  the tolerances of `bedload crosscheck`, with reasons
    reference/crosscheck_allowed_failures.toml  the cross-check runs that may fail, with reasons
    reference/measured/*.csv              measured profiles (Frey 2014; README.md there)
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from .errors import SceneError

REFERENCE = files("bedload") / "reference"
SCENES = REFERENCE / "scenes"
CROSSCHECK_TOLERANCES = "crosscheck_tolerances.toml"
CROSSCHECK_ALLOWED_FAILURES = "crosscheck_allowed_failures.toml"


def scene_names() -> list[str]:
    """The shipped scenes, by name (file name without .toml)."""
    return sorted(p.name[:-5] for p in SCENES.iterdir() if p.name.endswith(".toml"))


def scene_path(name: str):
    """The shipped scene `name` ("paper_tau0.50", with or without .toml)."""
    stem = name.removesuffix(".toml")
    if stem not in scene_names():
        raise SceneError(f"no shipped scene '{stem}' (shipped: {', '.join(scene_names())})")
    return SCENES / f"{stem}.toml"


def resolve_scene(argument) -> Path:
    """A scene argument of the CLI: a file that exists, or else the shipped scene of that
    file name, so `reference/scenes/paper_tau0.50.toml` works from any directory."""
    path = Path(argument)
    stem = path.name.removesuffix(".toml")
    if path.is_file() or stem not in scene_names():
        return path  # load_scene says so if it is missing
    return Path(str(scene_path(stem)))


def crosscheck_tolerances():
    """The tolerances of `bedload crosscheck`, each with its reason (bedload.crosscheck)."""
    return REFERENCE / CROSSCHECK_TOLERANCES


def crosscheck_allowed_failures():
    """The cross-check runs whose failure does not fail their suite, each with its reason
    (bedload.crosscheck.evidence.allowed_failures)."""
    return REFERENCE / CROSSCHECK_ALLOWED_FAILURES


def transport_formulas_file():
    """reference/transport_formulas.csv: empirical bed-load formulas with their sources."""
    return REFERENCE / "transport_formulas.csv"


def claims_file():
    """reference/claims.csv: the paper's checkable sentences as records."""
    return REFERENCE / "claims.csv"


def measured_names() -> list[str]:
    """The shipped measured profiles, by name ("frey2014_exp6")."""
    folder = REFERENCE / "measured"
    return sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".csv"))


def measured_file(name: str):
    """reference/measured/<name>.csv: a measured profile (z_over_d, phi, u_p_m_per_s)."""
    stem = name.removesuffix(".csv")
    if stem not in measured_names():
        raise SceneError(f"no shipped data set '{stem}' (shipped: "
                         f"{', '.join(measured_names())})")
    return REFERENCE / "measured" / f"{stem}.csv"
