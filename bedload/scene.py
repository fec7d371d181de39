"""The Scene: one frozen, validated description of a run (keys: docs/scene.md).

Defaults live in the dataclass fields below and nowhere else; `load_scene` fills
them, rejects unknown keys (suggesting the nearest valid one), wrong types and
out-of-range values, and `Scene.save` writes the resolved scene back as TOML.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import hashlib
import math
import os
import tomllib
import typing
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Union

import tomli_w

from .constants import (A2, A3, DEPOSITION_COLUMN, DEPOSITION_SETTLE, FIXED_HEIGHT_STEPS,
                        MAX_JITTER, OVERLAP_TOLERANCE)
from .errors import SceneError
from .geometry import close_pairs



def key(default, unit: str, doc: str, *, low=None, strict: bool = False, high=None,
        choices=None, infinite: bool = False):
    """A scene key: its default, unit, meaning and allowed values, declared once beside
    the field. Validation, `docs/scene.md` and `bedload keys` all read this metadata."""
    meta = dict(unit=unit, doc=doc, low=low, strict=strict, high=high, choices=choices,
                infinite=infinite)
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


POSITIVE = dict(low=0.0, strict=True)
NON_NEGATIVE = dict(low=0.0)
# Every number has a physical range, wide enough for any bed-load setup and narrow
# enough that no product of them (mass, stiffness, steps) overflows a double or an
# integer: a value outside is refused with the key's name, never carried into NaN.
LENGTH = 1.0e4  # m: the largest length or coordinate
SPEED = 1.0e3  # m/s
STIFFNESS = 1.0e15  # N/m
DAMPING = 1.0e12  # N s/m
FORCE = 1.0e15  # N
SECONDS = 1.0e6  # s: the longest stage, interval or renewal time
MAX_STEPS = 10**12  # steps of a run: far beyond any feasible run, far below 2^63
MAX_FRAMES = 10**7  # saved frames of a run (an engine lists their steps in memory)
# The largest seed every code takes as itself: the turbulence's key takes any integer
# modulo 2^64, LIGGGHTS' prime seeds one modulo 10^6 (bedload.engines.liggghts).
MAX_SEED = 999_999
# Memory of a run per grain: the model's state and the kernel's work arrays (389 bytes
# on one thread, 474 threaded: bedload bench, README "Speed"), the frame being written
# and its chunk's copy, and the start-up arrays, with room to spare.
BYTES_PER_GRAIN = 2000


@dataclass(frozen=True)
class Particles:
    """The grains: uniform spheres moving in the x-y plane (eqs. 1-3)."""
    diameter: float = key(0.005, "m", "grain diameter d", low=1.0e-6, high=1.0)
    density: float = key(2650.0, "kg/m3", "grain density sigma (up to 1e12: a tracer the "
                         "fluid cannot move)", low=1.0, high=1.0e12)
    inertia: str = key("disk", "", "rotational inertia: \"disk\" sigma pi d^5/32 (eq. 3), "
                       "\"sphere\" sigma pi d^5/60 (as the engines)", choices=("disk", "sphere"))


@dataclass(frozen=True)
class Bed:
    """The bed of a bed scene: a fixed row, then columns x layers - 1 loose grains."""
    preparation: str = key("lattice", "", "where the loose grains start: \"lattice\" rows "
                           "staggered by d/2 and jittered (packs hexagonally); \"deposition\" "
                           f"rained from random non-overlapping positions in a column "
                           f"{DEPOSITION_COLUMN:g} x layers d tall",
                           choices=("lattice", "deposition"))
    columns: int = key(5, "", "grains per layer; the domain is columns d wide (periodic in x)",
                       low=2, high=10**7)
    layers: int = key(14, "", "loose layers; the top one holds columns - 1 grains (a "
                      "deposition rains as many grains)", low=1, high=10**7)
    fixed_row: bool = key(True, "", "a fixed row of grains at the bottom (the rough bed)")
    fixed_heights: str = key("level", "", "the fixed row's centres: \"level\" all at d/2; "
                             "\"random\" each raised by a random multiple of "
                             f"d/{FIXED_HEIGHT_STEPS} from 0 to "
                             f"{FIXED_HEIGHT_STEPS - 1}/{FIXED_HEIGHT_STEPS} d (a bottom "
                             "that no lattice fits, as Frey's 2014 flume)",
                             choices=("level", "random"))
    jitter: float = key(0.05, "d", "initial random displacement of the loose grains",
                        low=0.0, high=MAX_JITTER)
    grains: int = key(0, "", "loose grains of a deposition; 0: columns x layers - 1 (a bed "
                      "given by its thickness in grains per diameter of length, as Frey's "
                      "2014 runs: round(thickness x columns))", low=0, high=10**8)


@dataclass(frozen=True)
class Domain:
    width: float = key(0.0, "m", "width of the periodic domain; 0: bed.columns d", low=0.0,
                       high=LENGTH)


@dataclass(frozen=True)
class Contact:
    """The spring-dashpot contact with capped springs and Coulomb slip (eqs. 5-13)."""
    kn: float = key(9.45e6, "N/m", "normal spring constant k_n (Table 1)", **POSITIVE,
                    high=STIFFNESS)
    ks: float = key(2.36e6, "N/m", "tangential spring constant k_s (Table 1)", **NON_NEGATIVE,
                    high=STIFFNESS)
    eta_n: float = key(0.4, "N s/m", "normal damping coefficient eta_n (Table 1)",
                       **NON_NEGATIVE, high=DAMPING)
    eta_s: float = key(0.2, "N s/m", "tangential damping coefficient eta_s (Table 1)",
                       **NON_NEGATIVE, high=DAMPING)
    mu: float = key(0.5, "", "coefficient of friction (Table 1); 0: no tangential spring; "
                    "large: no slip", **NON_NEGATIVE, high=1.0e12)
    en_max: float = key(750.0, "N", "cap of the normal spring force e_n (Table 1); inf: none",
                        **POSITIVE, high=FORCE, infinite=True)
    es_max: float = key(3.5, "N", "cap of the tangential spring force e_s (Table 1); inf: none",
                        **POSITIVE, high=FORCE, infinite=True)
    normal_rule: str = key("paper", "", "\"paper\": f_n = e_n + d_n may turn tensile at the end "
                           "of a contact; \"clip\": f_n = max(0, e_n + d_n), as the engines",
                           choices=("paper", "clip"))


@dataclass(frozen=True)
class Fluid:
    """The fluid: drag, buoyancy and added mass (eqs. 1, 2, 4) in a log-law flow (one-way
    coupling, the paper's), or in a 1-D fluid column over the bed that loses to the grains
    the momentum it gives them (two-way; docs/coupling.md: the native model only)."""
    enabled: bool = key(True, "", "fluid forces at all; false: no drag, buoyancy, added mass")
    density: float = key(1000.0, "kg/m3", "fluid density rho", low=0.1, high=1.0e5)
    viscosity: float = key(1.0e-6, "m2/s", "kinematic viscosity nu (eq. 4)", **NON_NEGATIVE,
                           high=10.0)
    depth: float = key(0.20, "m", "water depth h above the flow origin (two-way: or above "
                       "the bottom, fluid.depth_from)", **POSITIVE,
                       high=LENGTH)
    shields: float = key(0.5, "", "Shields number tau*: u* = sqrt(tau* (s-1) g d); 0: still "
                         "water", **NON_NEGATIVE, high=1.0e3)
    shear_velocity: float = key(0.0, "m/s", "u* given directly (instead of fluid.shields, e.g. "
                                "without gravity); 0: from fluid.shields", **NON_NEGATIVE,
                                high=SPEED)
    cd_inf: float = key(0.4, "", "drag coefficient C_Dinf at high Reynolds number (eq. 4)",
                        **NON_NEGATIVE, high=100.0)
    added_mass: float = key(0.5, "", "added-mass coefficient C_M (eq. 1)", **NON_NEGATIVE,
                            high=100.0)
    ks_over_d: float = key(1.0, "d", "roughness height k_s of the log law", low=1.0e-6,
                           high=1.0e3)
    origin_offset: float = key(0.0, "d", "shift of the flow origin from the packed surface "
                               "(bed scenes)", low=-1.0e3, high=1.0e3)
    origin: float = key(0.0, "m", "elevation of the flow origin (explicit-body scenes)",
                        low=-LENGTH, high=LENGTH)
    exposure: str = key("area", "", "where a grain samples the flow: \"area\" its exposed "
                        "frontal disk, \"centre\" its centre", choices=("area", "centre"))
    coupling: str = key("one-way", "", "\"one-way\": the log law, which never feels the grains "
                        "(the paper's model); \"two-way\": a 1-D fluid column from the fixed "
                        "row's centre plane (no slip) to fluid.depth above the packed surface, "
                        "which gives up the momentum the grains take (docs/coupling.md; the "
                        "native model only: YADE and LIGGGHTS refuse it)",
                        choices=("one-way", "two-way"))
    coupling_interval: float = key(1.0e-4, "s", "two-way: time between the column's implicit "
                                   "steps, over which the grains' impulse is accumulated",
                                   **POSITIVE, high=1.0)
    cell_size: float = key(0.1, "d", "two-way: height of the column's cells (d/10 to d/20 "
                           "resolve a grain)", low=1.0e-3, high=0.5)
    drive: str = key("shear", "", "what drives the flow: \"shear\" the stress rho u*^2 (u* "
                     "from fluid.shields or fluid.shear_velocity: the log law's, or at the "
                     "column's top); \"slope\" gravity g S along the flow, on the grains and "
                     "the water, with a free surface at fluid.depth (u* = sqrt(g h S), h the "
                     "depth above the flow origin); the native model only",
                     choices=("shear", "slope"))
    depth_from: str = key("origin", "", "where fluid.depth is measured from: "
                          "\"origin\" the flow origin (the packed surface shifted by "
                          "fluid.origin_offset); \"bottom\" the fixed row's centre plane (a "
                          "flume's flow height above its bottom; the two-way column's floor); "
                          "the native model only",
                          choices=("origin", "bottom"))
    channel_width: float = key(0.0, "m", "two-way: the distance between the side walls of a "
                               "one-grain-wide flume: the slab the fluid's solid fraction is "
                               "taken over, and the walls' friction on the fluid "
                               "(docs/coupling.md); 0: no side walls (a slab one diameter "
                               "thick, no friction)", low=0.0, high=LENGTH)
    slope: float = key(0.0, "", "with fluid.drive = \"slope\": S, the sine of the "
                       "bed's angle; 0: still water", low=0.0, high=1.0)


@dataclass(frozen=True)
class Turbulence:
    """Monte-Carlo turbulence after Nezu (eqs. 14-18)."""
    enabled: bool = key(True, "", "velocity fluctuations u', v' (needs fluid.enabled)")
    renewal_time: Union[str, float] = key(
        "eddy", "s", "how long a grain keeps its draw: seconds, or \"eddy\": the eddy "
        "lifetime kappa y / s_u(y) at its elevation", low=0.0, strict=True, high=SECONDS)
    renewal_scale: float = key(1.0, "", "factor on the renewal time (the sensitivity of a "
                               "result to it: halved, doubled)", low=1.0e-6, high=1.0e6)


@dataclass(frozen=True)
class Time:
    dt: float = key(1.0e-6, "s", "time step (Table 1 prints 2e-5 s, past the stability limit)",
                    low=1.0e-12, high=1.0)
    packing: float = key(0.3, "s", "settling in still water before the flow starts "
                         "(bed scenes; the paper: 0.1 s; a deposition is refused less than "
                         "its fall and settling need)", **NON_NEGATIVE, high=SECONDS)
    duration: float = key(10.0, "s", "sheared run after the packing", **NON_NEGATIVE,
                          high=SECONDS)


@dataclass(frozen=True)
class Output:
    every: float = key(1.0e-3, "s", "time between saved frames", **POSITIVE, high=SECONDS)
    contacts: bool = key(False, "", "save the contacts (forces, overlaps) at every frame")
    collisions: bool = key(False, "", "count the impacts each grain begins between frames "
                           "(native model: frames column `collisions`)")
    collision_gap: float = key(0.01, "d", "a contact is an impact where its grains had been "
                               "apart by more than this gap since their last contact (not "
                               "the ringing of a packed bed)", **NON_NEGATIVE, high=10.0)


@dataclass(frozen=True)
class Run:
    seed: int = key(1, "", "seed of the bed's start (lattice jitter, deposition draws) and "
                    "the turbulence (every code takes the same seed as itself in this range)",
                    **NON_NEGATIVE, high=MAX_SEED)
    gravity: float = key(9.81, "m/s2", "gravitational acceleration g; 0: none", **NON_NEGATIVE,
                         high=1.0e3)


@dataclass(frozen=True)
class Body:
    """A grain placed explicitly ([[body]]): a verification scene instead of a bed."""
    x: float = key(dataclasses.MISSING, "m", "centre, streamwise (wrapped into the periodic "
                   "domain)", low=-LENGTH, high=LENGTH)
    y: float = key(dataclasses.MISSING, "m", "centre, vertical", low=-LENGTH, high=LENGTH)
    vx: float = key(0.0, "m/s", "start velocity (the leapfrog's v(-dt/2))", low=-SPEED,
                    high=SPEED)
    vy: float = key(0.0, "m/s", "start velocity (the leapfrog's v(-dt/2))", low=-SPEED,
                    high=SPEED)
    omega: float = key(0.0, "1/s", "start spin", low=-1.0e6, high=1.0e6)
    fixed: bool = key(False, "", "never moves (like the bed's fixed row)")


SECTIONS = {
    "particles": Particles,
    "bed": Bed,
    "domain": Domain,
    "contact": Contact,
    "fluid": Fluid,
    "turbulence": Turbulence,
    "time": Time,
    "output": Output,
    "run": Run,
}


def _suggest(name: str, valid) -> str:
    near = difflib.get_close_matches(name, list(valid), n=1)
    return f" (did you mean '{near[0]}'?)" if near else ""


def _coerce(key: str, value, kind):
    """Check `value` against the field type `kind`; ints are accepted for floats."""
    if kind == Union[str, float]:  # a choice word or seconds (turbulence.renewal_time)
        if value == "eddy":
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise SceneError(f"scene key '{key}': must be \"eddy\" or seconds, got {value!r}")
    if kind is bool:
        ok = isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    else:
        ok = isinstance(value, kind)
    if not ok:
        raise SceneError(
            f"scene key '{key}': must be {kind.__name__}, got {type(value).__name__} {value!r}")
    return value


def _check_value(key: str, value, meta):
    if meta["choices"] and value not in meta["choices"]:
        raise SceneError(f"scene key '{key}': must be one of {', '.join(meta['choices'])}, "
                         f"got {value!r}")
    if isinstance(value, str):
        return
    if isinstance(value, float) and (math.isnan(value) or
                                     (math.isinf(value) and not meta["infinite"])):
        raise SceneError(f"scene key '{key}': must be finite, got {value}")
    low, high = meta["low"], meta["high"]
    if low is not None and (value < low or (meta["strict"] and value == low)):
        raise SceneError(f"scene key '{key}': must be {'>' if meta['strict'] else '>='} "
                         f"{low:g}, got {value}")
    if high is not None and value > high and not (meta["infinite"] and math.isinf(value)):
        raise SceneError(f"scene key '{key}': must be <= {high:g}, got {value}")


def _build(cls, prefix: str, table):
    """One section (or body) from its TOML table: unknown keys, types and ranges checked,
    defaults filled."""
    if not isinstance(table, dict):
        raise SceneError(f"scene key '{prefix}': must be a table, got {table!r}")
    valid = {f.name: f for f in fields(cls)}
    for name in table:
        if name not in valid:
            raise SceneError(f"unknown scene key {f'{prefix}.{name}'!r}"
                             f"{_suggest(name, valid)}")
    kinds = typing.get_type_hints(cls)
    values = {}
    for f in fields(cls):
        dotted = f"{prefix}.{f.name}"
        if f.name in table:
            values[f.name] = _coerce(dotted, table[f.name], kinds[f.name])
        elif f.default is dataclasses.MISSING:
            raise SceneError(f"scene key '{dotted}': is required")
        else:
            values[f.name] = f.default
        _check_value(dotted, values[f.name], f.metadata)
    return cls(**values)


@dataclass(frozen=True)
class Scene:
    particles: Particles = field(default_factory=Particles)
    bed: Bed = field(default_factory=Bed)
    domain: Domain = field(default_factory=Domain)
    contact: Contact = field(default_factory=Contact)
    fluid: Fluid = field(default_factory=Fluid)
    turbulence: Turbulence = field(default_factory=Turbulence)
    time: Time = field(default_factory=Time)
    output: Output = field(default_factory=Output)
    run: Run = field(default_factory=Run)
    body: tuple = ()

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict) -> "Scene":
        if not isinstance(data, dict):
            raise SceneError("a scene must be a table of sections")
        valid = set(SECTIONS) | {"body"}
        for name in data:
            if name not in valid:
                raise SceneError(f"unknown scene section {name!r}{_suggest(name, valid)}")
        sections = {name: _build(sec, name, data.get(name, {})) for name, sec in SECTIONS.items()}
        bodies = data.get("body", [])
        if not isinstance(bodies, list):
            raise SceneError("scene key 'body': must be an array of tables ([[body]])")
        scene = cls(**sections, body=tuple(_build(Body, f"body[{k}]", b)
                                           for k, b in enumerate(bodies)))
        fluid = data.get("fluid", {})
        if "shields" in fluid and fluid.get("shear_velocity", 0.0):
            raise SceneError("scene keys 'fluid.shields' and 'fluid.shear_velocity' both set the "
                             "flow; give one of them")
        scene._check_consistency()
        return scene

    def to_dict(self) -> dict:
        """The resolved scene as TOML tables; fluid.shields is left out where
        fluid.shear_velocity sets the flow (a scene may give only one of them)."""
        out = {name: dataclasses.asdict(getattr(self, name)) for name in SECTIONS}
        if self.fluid.shear_velocity > 0:
            del out["fluid"]["shields"]
        if self.body:
            out["body"] = [dataclasses.asdict(b) for b in self.body]
        return out

    def replace(self, **changes) -> "Scene":
        """A new validated scene: ``scene.replace(**{"time.dt": 1e-6})``. A value of None
        unsets the key, which then takes its default as if the scene had never given it:
        the way to swap one of two keys that exclude each other (fluid.shields for
        fluid.shear_velocity), which setting the other alone would refuse."""
        data = self.to_dict()
        _change(data, changes)
        return Scene.from_dict(data)

    def with_bodies(self, bodies, **changes) -> "Scene":
        """This scene's physics with explicit bodies in place of its bed (and `changes`,
        as in `replace`): the keys only a bed uses are unset, bed.columns too where
        domain.width sets the width."""
        data = self.to_dict()
        for section, name in (k.split(".") for k in BED_ONLY_KEYS):
            data[section].pop(name, None)
        _change(data, {"body": bodies, **changes})
        if data["domain"]["width"] > 0:
            data["bed"].pop("columns", None)
        return Scene.from_dict(data)

    def without_bodies(self) -> "Scene":
        """This scene's physics as a bed scene: an explicit-body scene loses its bodies
        and the keys only they use (the inverse of `with_bodies`)."""
        if not self.explicit:
            return self
        data = self.to_dict()
        _change(data, {"body": None, **dict.fromkeys(BODY_ONLY_KEYS)})
        return Scene.from_dict(data)

    def save(self, path) -> Path:
        path = Path(path)
        path.write_text(self.to_toml())
        return path

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    @functools.cached_property
    def hash(self) -> str:
        """Short hash of the resolved scene: names what made a result or a generated file.
        The keys of LATER_KEYS are left out of it where they hold their defaults, so that
        a scene keeps the hash it had before they existed (a sweep's finished runs and a
        run to resume are found by it)."""
        data = self.to_dict()
        for section, name in (k.split(".") for k in LATER_KEYS):
            if data[section][name] == _default(section, name):
                del data[section][name]
        return hashlib.sha256(tomli_w.dumps(data).encode()).hexdigest()[:16]

    # -- derived quantities (docs/model.md) ----------------------------------------------
    @property
    def fixed_lift(self) -> float:
        """The highest a fixed grain's centre may lie above d/2 (m)."""
        if self.explicit or self.bed.fixed_heights == "level":
            return 0.0
        return (FIXED_HEIGHT_STEPS - 1) / FIXED_HEIGHT_STEPS * self.particles.diameter

    @property
    def explicit(self) -> bool:
        return bool(self.body)

    @property
    def width(self) -> float:
        return self.domain.width or self.bed.columns * self.particles.diameter

    @property
    def fluid_on(self) -> bool:
        return self.fluid.enabled

    @property
    def turbulence_on(self) -> bool:
        return self.fluid.enabled and self.turbulence.enabled

    @property
    def flow_on(self) -> bool:
        """A flow feeds energy in: a fluid with u* > 0 (not still water)."""
        return self.fluid.enabled and self.shear_velocity > 0

    @property
    def mass(self) -> float:
        """Translational inertia with added mass (eq. 1): rho (sigma/rho + C_M) A3 d^3."""
        d, p = self.particles.diameter, self.particles
        if not self.fluid_on:
            return p.density * A3 * d**3
        return (p.density + self.fluid.added_mass * self.fluid.density) * A3 * d**3

    @property
    def weight(self) -> float:
        """Submerged weight (eq. 2): rho (sigma/rho - 1) A3 d^3 g; no buoyancy without fluid."""
        d = self.particles.diameter
        rho = self.fluid.density if self.fluid_on else 0.0
        return (self.particles.density - rho) * A3 * d**3 * self.run.gravity

    @property
    def inertia(self) -> float:
        """Rotational inertia: the paper's eq. 3 with sigma restored, or a sphere's."""
        d, sigma = self.particles.diameter, self.particles.density
        return sigma * math.pi * d**5 / (32.0 if self.particles.inertia == "disk" else 60.0)

    @property
    def specific_gravity(self) -> float:
        return self.particles.density / self.fluid.density

    @property
    def shear_velocity(self) -> float:
        """u* = sqrt(tau* (s - 1) g d), unless fluid.shear_velocity gives it (with
        run.gravity = 0 the Shields number cannot set a flow), or, with fluid.drive =
        "slope", sqrt(g h S): the stress on the bed of a free-surface flow of depth h."""
        if self.fluid.drive == "slope":
            return math.sqrt(self.run.gravity * self.fluid.depth * self.fluid.slope)
        if self.fluid.shear_velocity > 0:
            return self.fluid.shear_velocity
        s = self.specific_gravity
        return math.sqrt(self.fluid.shields * (s - 1.0) * self.run.gravity
                         * self.particles.diameter)

    @property
    def slope_force(self) -> float:
        """The streamwise body force on a loose grain of a flow down a slope (fluid.drive =
        "slope"), sigma A3 d^3 g S: its whole weight along the slope, since the pressure of
        a uniform free-surface flow varies only across the bed (no buoyancy along it); 0
        with the shear drive or without fluid."""
        fl, d = self.fluid, self.particles.diameter
        if not self.fluid.enabled or fl.drive != "slope":
            return 0.0
        return self.particles.density * A3 * d**3 * self.run.gravity * fl.slope

    @property
    def n_particles(self) -> int:
        if self.explicit:
            return len(self.body)
        return self.n_loose + (self.bed.columns if self.bed.fixed_row else 0)

    @property
    def n_loose(self) -> int:
        if self.explicit:
            return sum(not b.fixed for b in self.body)
        return self.bed.grains or self.bed.columns * self.bed.layers - 1

    @property
    def cap_n(self):
        return None if math.isinf(self.contact.en_max) else self.contact.en_max

    @property
    def cap_s(self):
        return None if math.isinf(self.contact.es_max) else self.contact.es_max

    @property
    def friction_on(self) -> bool:
        return self.contact.mu > 0.0

    @property
    def settling_velocity(self) -> float:
        """The speed at which a grain falls through still fluid, where the drag (eq. 4)
        balances the submerged weight (eq. 2); inf where nothing drags it (no fluid, or
        neither drag coefficient)."""
        d, fl = self.particles.diameter, self.fluid
        area = 0.5 * fl.density * A2 * d * d
        quad, lin = area * fl.cd_inf, area * 24.0 * fl.viscosity / d
        w = self.weight
        if not self.fluid_on or quad + lin == 0.0 or w == 0.0:
            return math.inf
        return 2.0 * w / (lin + math.sqrt(lin * lin + 4.0 * quad * w))  # no cancellation

    @property
    def deposition_packing(self) -> float:
        """The shortest packing of a deposition (docs/model.md, "Bed and packing"): the
        fall through its column's height H = DEPOSITION_COLUMN layers d (at the settling
        velocity, or freely where nothing drags), then DEPOSITION_SETTLE sqrt(d/g) to come
        to rest; inf without gravity."""
        d, g, v = self.particles.diameter, self.run.gravity, self.settling_velocity
        if g == 0:
            return math.inf
        height = DEPOSITION_COLUMN * self.bed.layers * d
        fall = height / v if math.isfinite(v) else math.sqrt(2.0 * height / g)
        return fall + DEPOSITION_SETTLE * math.sqrt(d / g)

    # -- validation across keys ---------------------------------------------------------
    def _check_size(self):
        """Steps, frames and memory of the run, before anything is allocated."""
        t = self.time
        span = t.duration + (0.0 if self.explicit else t.packing)
        steps = span / t.dt
        if steps > MAX_STEPS:
            raise SceneError(f"scene key 'time.dt': {t.dt:g} s makes {steps:.3g} steps of "
                             f"{span:g} s, more than {MAX_STEPS:.0e}")
        frames = span / self.output.every
        if frames > MAX_FRAMES:
            raise SceneError(f"scene key 'output.every': {self.output.every:g} s saves "
                             f"{frames:.3g} frames of {span:g} s, more than {MAX_FRAMES:.0e}")
        need = self.n_particles * BYTES_PER_GRAIN
        have = machine_memory()
        if need > have:
            keys = "'body'" if self.explicit else "'bed.columns' x 'bed.layers'"
            raise SceneError(f"scene keys {keys}: {self.n_particles:.3g} grains need about "
                             f"{need / 2**30:.3g} GiB ({BYTES_PER_GRAIN} bytes a grain), "
                             f"more than this machine gives ({have / 2**30:.3g} GiB)")

    def _check_overlaps(self):
        pair = _first_overlap([b.x for b in self.body], [b.y for b in self.body], self.width,
                              self.particles.diameter)
        if pair is not None:
            raise SceneError(f"scene key 'body[{pair[1]}]': overlaps body[{pair[0]}] by more "
                             f"than {OVERLAP_TOLERANCE:g} d at the start")

    def _check_consistency(self):
        d = self.particles.diameter
        if self.fluid.enabled and self.particles.density <= self.fluid.density:
            raise SceneError(
                f"scene key 'particles.density': {self.particles.density} kg/m3 is not heavier "
                f"than the fluid ({self.fluid.density} kg/m3); the grain would float")
        if self.turbulence.enabled and not self.fluid.enabled:
            raise SceneError("scene key 'turbulence.enabled': turbulence needs "
                             "fluid.enabled = true (set turbulence.enabled = false)")
        if self.output.every < self.time.dt:
            raise SceneError(f"scene key 'output.every': {self.output.every} s is shorter than "
                             f"time.dt = {self.time.dt} s")
        if self.width < 2.0 * d * (1.0 + 1e-9):
            raise SceneError(f"scene key 'domain.width': {self.width} m is narrower than two "
                             f"diameters ({2 * d} m); a grain would touch its own image")
        if not self.explicit and self.domain.width and \
                self.domain.width < self.bed.columns * d * (1.0 - 1e-12):
            raise SceneError(f"scene key 'bed.columns': a bed of {self.bed.columns} columns "
                             f"({self.bed.columns * d} m) is wider than domain.width "
                             f"= {self.domain.width} m")
        for k, b in enumerate(self.body):
            if b.fixed and (b.vx or b.vy or b.omega):
                raise SceneError(f"scene key 'body[{k}]': a fixed body cannot have a velocity")
        self._check_size()
        if self.body:
            self._check_overlaps()
        if self.explicit and self.n_loose == 0:
            raise SceneError("scene key 'body': every body is fixed; nothing would move")
        if self.fluid.enabled and self.run.gravity == 0 and self.fluid.drive == "shear" \
                and self.fluid.shields > 0 and self.fluid.shear_velocity == 0:
            raise SceneError("scene key 'fluid.shields': sets no flow with run.gravity = 0 "
                             "(u* = sqrt(tau* (s-1) g d) = 0); give fluid.shear_velocity "
                             "(or fluid.shields = 0 for still water)")
        if self.fluid.enabled and self.fluid.coupling == "two-way":
            self._check_two_way()
        if self.fluid.enabled and self.fluid.drive == "slope" and self.fluid.slope > 0 \
                and self.run.gravity == 0:
            raise SceneError("scene key 'fluid.slope': drives nothing with run.gravity = 0 "
                             "(u* = sqrt(g h S) = 0); give fluid.slope = 0 for still water")
        for rule in INERT:
            if rule.refused and rule.applies(self):
                for dotted in rule.keys:
                    section, name = dotted.split(".")
                    value = getattr(getattr(self, section), name)
                    if value != _default(section, name):
                        raise SceneError(f"scene key '{dotted}' = {value!r} has no effect "
                                         f"{rule.why}")
        if not self.explicit and self.bed.preparation == "deposition":
            self._check_deposition()

    def _check_two_way(self):
        fl, d = self.fluid, self.particles.diameter
        if fl.coupling_interval < self.time.dt:
            raise SceneError(f"scene key 'fluid.coupling_interval': {fl.coupling_interval:g} s "
                             f"is shorter than time.dt = {self.time.dt:g} s")
        if fl.cell_size * d > fl.depth:
            raise SceneError(f"scene key 'fluid.cell_size': a cell of {fl.cell_size:g} d "
                             f"({fl.cell_size * d:g} m) is deeper than fluid.depth = "
                             f"{fl.depth:g} m")
        if 0 < fl.channel_width < d:
            raise SceneError(f"scene key 'fluid.channel_width': {fl.channel_width:g} m is "
                             f"narrower than a grain (d = {d:g} m)")

    def check_runnable(self, native: bool = False):
        """What the engines do not run yet is refused before a run, in one line (rather
        than run as something else), unless the code is the native model (`native`):
        two-way coupling (bedload.native.coupling; not yet YADE's HydroForceEngine
        rendering nor the LIGGGHTS fix, nor an input that `bedload generate` writes for
        them), a flow down a slope (the engines' gravity is not tilted) and a depth from
        the bottom."""
        fl = self.fluid
        if native or not fl.enabled:
            return
        for dotted, value, default in (("fluid.coupling", fl.coupling, "one-way"),
                                       ("fluid.drive", fl.drive, "shear"),
                                       ("fluid.depth_from", fl.depth_from, "origin")):
            if value != default:
                raise SceneError(f"scene key '{dotted}': \"{value}\" is run by the native "
                                 f"model only (YADE and LIGGGHTS: docs/coupling.md, \"Not "
                                 f"done yet\"); run it natively or use \"{default}\"")

    def _check_deposition(self):
        if self.run.gravity == 0:
            raise SceneError("scene key 'bed.preparation': \"deposition\" rains the grains "
                             "onto the bed under gravity; run.gravity = 0 would leave them "
                             "where they were drawn")
        if not self.bed.fixed_row:
            raise SceneError("scene key 'bed.fixed_row': a deposition rains its grains onto "
                             "the fixed row; without it nothing would stop their fall")
        b = self.bed
        if b.grains > b.columns * b.layers:
            raise SceneError(f"scene key 'bed.grains': {b.grains} grains need bed.layers >= "
                             f"{math.ceil(b.grains / b.columns)} (the deposition's column is "
                             f"{DEPOSITION_COLUMN:g} x layers d tall: room for about "
                             f"columns x layers grains to start apart)")
        need, v = self.deposition_packing, self.settling_velocity
        if self.time.packing < need:
            how = f"at {v:.3g} m/s" if math.isfinite(v) else "freely"
            raise SceneError(
                f"scene key 'time.packing': {self.time.packing:g} s is too short for a "
                f"deposition, whose grains fall {DEPOSITION_COLUMN * self.bed.layers:g} d "
                f"{how} and come to rest within {need:.4g} s (docs/model.md, \"Bed and "
                f"packing\"); give time.packing >= {math.ceil(need * 1e3) / 1e3:g}")


def machine_memory() -> int:
    """Bytes of memory a run may have: the machine's (physical pages), or less where this
    process is limited (its address space); a very large number where neither is said."""
    have = 2**62
    try:
        have = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        pass
    try:
        import resource
        limit = resource.getrlimit(resource.RLIMIT_AS)[0]
        if limit != resource.RLIM_INFINITY:
            have = min(have, limit)
    except (ImportError, OSError, ValueError):
        pass
    return have


def _first_overlap(x, y, width, d):
    """(j, k) of the first pair of bodies closer than d, or None."""
    pairs = close_pairs(x, y, width, d * (1.0 - OVERLAP_TOLERANCE))
    return (int(pairs[0, 0]), int(pairs[0, 1])) if len(pairs) else None


def _default(section: str, name: str):
    return next(f.default for f in fields(SECTIONS[section]) if f.name == name)


@dataclass(frozen=True)
class Inert:
    """Keys that have no effect where `applies(scene)`. A refused key with a value other
    than its default is an error naming it; the others are documented (docs/scene.md):
    a block switched off keeps its keys, so switching it on again restores them."""
    keys: tuple
    applies: typing.Callable
    why: str
    refused: bool


def _change(data: dict, changes: dict) -> None:
    """Apply dotted-key `changes` to a scene's `data` in place, each key checked; None
    unsets a key (and `body` = None removes the bodies)."""
    for dotted, value in changes.items():
        section, _, key = dotted.partition(".")
        if section == "body" and not key:
            data["body"] = [dataclasses.asdict(b) if isinstance(b, Body) else b
                            for b in value or ()]
            continue
        if section in SECTIONS and not key:
            names = ", ".join(f"{section}.{f.name}" for f in fields(SECTIONS[section]))
            raise SceneError(f"scene key {dotted!r}: a key is SECTION.NAME ({names})")
        if section not in SECTIONS:
            raise SceneError(f"unknown scene key {dotted!r}"
                             f"{_suggest(section, list(SECTIONS) + ['body'])}")
        if value is None:
            valid = [f.name for f in fields(SECTIONS[section])]
            if key not in valid:
                raise SceneError(f"unknown scene key {dotted!r}{_suggest(key, valid)}")
            data[section].pop(key, None)
            continue
        data[section][key] = value


_FLUID_KEYS = tuple(f"fluid.{f.name}" for f in fields(Fluid) if f.name != "enabled")
TWO_WAY_KEYS = ("fluid.coupling_interval", "fluid.cell_size", "fluid.channel_width")
# Keys added after scenes had hashes: left out of the hash at their defaults (Scene.hash).
LATER_KEYS = ("bed.preparation", "bed.fixed_heights", "bed.grains", "fluid.coupling",
              "fluid.drive", "fluid.slope", "fluid.depth_from") + TWO_WAY_KEYS
BED_ONLY_KEYS = ("bed.preparation", "bed.layers", "bed.fixed_row", "bed.fixed_heights",
                 "bed.jitter", "bed.grains", "time.packing", "fluid.origin_offset")
BODY_ONLY_KEYS = ("domain.width", "fluid.origin")
INERT = (
    Inert(BED_ONLY_KEYS, lambda s: s.explicit, "in an explicit-body scene, which builds no "
          "bed and has no packing stage (its flow origin is fluid.origin)", refused=True),
    Inert(("bed.jitter",), lambda s: not s.explicit and s.bed.preparation != "lattice",
          "with bed.preparation = \"deposition\", whose grains start at random positions, "
          "not on a lattice to displace", refused=True),
    Inert(("bed.grains",), lambda s: not s.explicit and s.bed.preparation == "lattice",
          "with bed.preparation = \"lattice\", which fills its columns x layers - 1 places",
          refused=True),
    Inert(("bed.fixed_heights",), lambda s: not s.explicit and not s.bed.fixed_row,
          "with bed.fixed_row = false (no fixed row to raise)", refused=True),
    Inert(("bed.columns",), lambda s: s.explicit and s.domain.width > 0,
          "in an explicit-body scene with domain.width > 0 (that sets the width)", refused=True),
    Inert(("fluid.origin",), lambda s: not s.explicit,
          "in a bed scene, whose flow origin is its packed surface shifted by "
          "fluid.origin_offset",
          refused=True),
    Inert(_FLUID_KEYS + ("turbulence.renewal_time", "turbulence.renewal_scale"),
          lambda s: not s.fluid.enabled, "with fluid.enabled = false", refused=False),
    Inert(("turbulence.renewal_time", "turbulence.renewal_scale"),
          lambda s: not s.turbulence.enabled, "with turbulence.enabled = false", refused=False),
    Inert(TWO_WAY_KEYS, lambda s: s.fluid.coupling == "one-way",
          "with fluid.coupling = \"one-way\", which has no fluid column", refused=True),
    Inert(("fluid.slope",), lambda s: s.fluid.drive == "shear",
          "with fluid.drive = \"shear\" (the stress at the top drives the column)",
          refused=True),
    Inert(("fluid.shields", "fluid.shear_velocity"), lambda s: s.fluid.drive == "slope",
          "with fluid.drive = \"slope\", whose u* = sqrt(g h S) follows from the slope",
          refused=True),
    Inert(("fluid.ks_over_d",), lambda s: s.fluid.coupling == "two-way",
          "with fluid.coupling = \"two-way\", whose fluid column replaces the log law",
          refused=False),
    Inert(("output.collision_gap",), lambda s: not s.output.collisions,
          "with output.collisions = false", refused=False),
    Inert(("contact.ks", "contact.eta_s", "contact.es_max"), lambda s: s.contact.mu == 0,
          "with contact.mu = 0 (no tangential spring)", refused=False),
    Inert(("turbulence.enabled", "turbulence.renewal_time", "turbulence.renewal_scale",
           "fluid.exposure", "fluid.ks_over_d", "fluid.depth"), lambda s: s.fluid.enabled and not s.flow_on,
          "in still water (u* = 0: no mean flow, no fluctuations)", refused=False),
)


def load_scene(path) -> Scene:
    """Read a scene TOML file, fill defaults and validate it."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise SceneError(f"scene file not found: {str(path)!r}") from None
    except UnicodeDecodeError:
        raise SceneError(f"{str(path)!r}: not UTF-8 text") from None
    except OSError as exc:
        raise SceneError(f"cannot read scene file {str(path)!r}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{str(path)!r}: not valid TOML: {exc}") from None
    return Scene.from_dict(data)
