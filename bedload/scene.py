"""The Scene: one frozen, validated description of a run (DESIGN.md section 3).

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
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Union

import tomli_w

from .constants import A3, MAX_JITTER, OVERLAP_TOLERANCE
from .errors import SceneError
from .geometry import close_pairs



@dataclass(frozen=True)
class Particles:
    diameter: float = 0.005
    density: float = 2650.0
    inertia: str = "disk"  # "disk": sigma pi d^5/32 (eq. 3); "sphere": sigma pi d^5/60


@dataclass(frozen=True)
class Bed:
    columns: int = 5
    layers: int = 14
    fixed_row: bool = True
    jitter: float = 0.05


@dataclass(frozen=True)
class Domain:
    width: float = 0.0  # m; 0 means bed.columns * particles.diameter


@dataclass(frozen=True)
class Contact:
    kn: float = 9.45e6
    ks: float = 2.36e6
    eta_n: float = 0.4
    eta_s: float = 0.2
    mu: float = 0.5
    en_max: float = 750.0  # inf switches the cap off
    es_max: float = 3.5  # inf switches the cap off
    normal_rule: str = "paper"  # "paper": f_n = e_n + d_n may turn tensile; "clip": max(0, .)


@dataclass(frozen=True)
class Fluid:
    enabled: bool = True
    density: float = 1000.0
    viscosity: float = 1.0e-6
    depth: float = 0.20
    shields: float = 0.5
    shear_velocity: float = 0.0  # m/s; > 0 sets u* directly (e.g. for scenes without gravity)
    cd_inf: float = 0.4
    added_mass: float = 0.5
    ks_over_d: float = 1.0
    origin_offset: float = 0.0  # d; bed scenes only
    origin: float = 0.0  # m; flow origin of explicit-body scenes
    exposure: str = "area"


@dataclass(frozen=True)
class Turbulence:
    enabled: bool = True
    renewal_time: Union[str, float] = "eddy"


@dataclass(frozen=True)
class Time:
    dt: float = 1.0e-6
    packing: float = 0.3
    duration: float = 10.0


@dataclass(frozen=True)
class Output:
    every: float = 1.0e-3
    contacts: bool = False


@dataclass(frozen=True)
class Run:
    seed: int = 1
    gravity: float = 9.81


@dataclass(frozen=True)
class Body:
    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0
    omega: float = 0.0
    fixed: bool = False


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

CHOICES = {
    "particles.inertia": ("disk", "sphere"),
    "contact.normal_rule": ("paper", "clip"),
    "fluid.exposure": ("area", "centre"),
}

# (lower bound, strict?) for each numeric key; keys absent here may take any finite value.
POSITIVE, NON_NEGATIVE = (0.0, True), (0.0, False)
BOUNDS = {
    "particles.diameter": POSITIVE, "particles.density": POSITIVE,
    "bed.columns": (2, False), "bed.layers": (1, False), "bed.jitter": NON_NEGATIVE,
    "domain.width": NON_NEGATIVE,
    "contact.kn": POSITIVE, "contact.ks": NON_NEGATIVE,
    "contact.eta_n": NON_NEGATIVE, "contact.eta_s": NON_NEGATIVE, "contact.mu": NON_NEGATIVE,
    "contact.en_max": POSITIVE, "contact.es_max": POSITIVE,
    "fluid.density": POSITIVE, "fluid.viscosity": NON_NEGATIVE, "fluid.depth": POSITIVE,
    "fluid.shields": NON_NEGATIVE, "fluid.shear_velocity": NON_NEGATIVE,
    "fluid.cd_inf": NON_NEGATIVE,
    "fluid.added_mass": NON_NEGATIVE, "fluid.ks_over_d": POSITIVE,
    "time.dt": POSITIVE, "time.packing": NON_NEGATIVE, "time.duration": NON_NEGATIVE,
    "output.every": POSITIVE, "run.seed": NON_NEGATIVE, "run.gravity": NON_NEGATIVE,
}
INFINITE_ALLOWED = {"contact.en_max", "contact.es_max"}


def _suggest(name: str, valid) -> str:
    near = difflib.get_close_matches(name, list(valid), n=1)
    return f" (did you mean '{near[0]}'?)" if near else ""


def _coerce(key: str, value, default):
    """Check `value` against the type of `default`; ints are accepted for floats."""
    if key == "turbulence.renewal_time":
        if value == "eddy":
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise SceneError(f"scene key '{key}': must be \"eddy\" or seconds, got {value!r}")
    kind = type(default)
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


def _check_value(key: str, value):
    if key in CHOICES and value not in CHOICES[key]:
        raise SceneError(f"scene key '{key}': must be one of {', '.join(CHOICES[key])}, "
                         f"got {value!r}")
    if isinstance(value, float):
        if math.isnan(value) or (math.isinf(value) and key not in INFINITE_ALLOWED):
            raise SceneError(f"scene key '{key}': must be finite, got {value}")
    if key == "turbulence.renewal_time" and isinstance(value, float) and value <= 0:
        raise SceneError(f"scene key '{key}': must be > 0 s, got {value}")
    if key in BOUNDS:
        low, strict = BOUNDS[key]
        if value < low or (strict and value == low):
            raise SceneError(f"scene key '{key}': must be {'>' if strict else '>='} {low}, "
                             f"got {value}")


def _build_section(name: str, cls, table) -> object:
    if not isinstance(table, dict):
        raise SceneError(f"scene key '{name}': must be a table, got {table!r}")
    valid = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in valid:
            raise SceneError(f"unknown scene key '{name}.{key}'"
                             f"{_suggest(key, valid)}")
    values = {}
    for f in fields(cls):
        key = f"{name}.{f.name}"
        if f.name in table:
            value = _coerce(key, table[f.name], f.default)
        elif f.default is dataclasses.MISSING:
            raise SceneError(f"scene key '{key}': is required")
        else:
            value = f.default
        _check_value(key, value)
        values[f.name] = value
    return cls(**values)


def _build_body(k: int, table) -> Body:
    if not isinstance(table, dict):
        raise SceneError(f"scene key 'body[{k}]': must be a table")
    valid = {f.name: f for f in fields(Body)}
    for key in table:
        if key not in valid:
            raise SceneError(f"unknown scene key 'body[{k}].{key}'{_suggest(key, valid)}")
    values = {}
    for f in fields(Body):
        key = f"body[{k}].{f.name}"
        if f.name not in table:
            if f.default is dataclasses.MISSING:
                raise SceneError(f"scene key '{key}': is required")
            values[f.name] = f.default
            continue
        default = f.default if f.default is not dataclasses.MISSING else 0.0
        values[f.name] = _coerce(key, table[f.name], default)
        _check_value(key, values[f.name])
    return Body(**values)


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
                raise SceneError(f"unknown scene section '{name}'{_suggest(name, valid)}")
        sections = {name: _build_section(name, sec, data.get(name, {}))
                    for name, sec in SECTIONS.items()}
        bodies = data.get("body", [])
        if not isinstance(bodies, list):
            raise SceneError("scene key 'body': must be an array of tables ([[body]])")
        scene = cls(**sections, body=tuple(_build_body(k, b) for k, b in enumerate(bodies)))
        scene._check_consistency()
        return scene

    def to_dict(self) -> dict:
        out = {name: dataclasses.asdict(getattr(self, name)) for name in SECTIONS}
        if self.body:
            out["body"] = [dataclasses.asdict(b) for b in self.body]
        return out

    def replace(self, **changes) -> "Scene":
        """A new validated scene: ``scene.replace(**{"time.dt": 1e-6})``."""
        data = self.to_dict()
        for dotted, value in changes.items():
            section, _, key = dotted.partition(".")
            if section == "body" and not key:
                data["body"] = [dataclasses.asdict(b) if isinstance(b, Body) else b
                                for b in value]
                continue
            if section not in SECTIONS or not key:
                raise SceneError(f"unknown scene key '{dotted}'"
                                 f"{_suggest(section, list(SECTIONS) + ['body'])}")
            data[section][key] = value
        return Scene.from_dict(data)

    def save(self, path) -> Path:
        path = Path(path)
        path.write_text(self.to_toml())
        return path

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    @functools.cached_property
    def hash(self) -> str:
        """Short hash of the resolved scene: names what made a result or a generated file."""
        return hashlib.sha256(self.to_toml().encode()).hexdigest()[:16]

    # -- derived quantities (DESIGN.md 4.1, 4.5) ----------------------------------------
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
        """u* = sqrt(tau* (s - 1) g d), unless fluid.shear_velocity gives it: with
        run.gravity = 0 the Shields number cannot set a flow."""
        if self.fluid.shear_velocity > 0:
            return self.fluid.shear_velocity
        s = self.specific_gravity
        return math.sqrt(self.fluid.shields * (s - 1.0) * self.run.gravity
                         * self.particles.diameter)

    @property
    def n_particles(self) -> int:
        if self.explicit:
            return len(self.body)
        return self.n_loose + (self.bed.columns if self.bed.fixed_row else 0)

    @property
    def n_loose(self) -> int:
        if self.explicit:
            return sum(not b.fixed for b in self.body)
        return self.bed.columns * self.bed.layers - 1

    @property
    def cap_n(self):
        return None if math.isinf(self.contact.en_max) else self.contact.en_max

    @property
    def cap_s(self):
        return None if math.isinf(self.contact.es_max) else self.contact.es_max

    @property
    def friction_on(self) -> bool:
        return self.contact.mu > 0.0

    # -- validation across keys ---------------------------------------------------------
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
        if self.bed.jitter > MAX_JITTER:
            raise SceneError(f"scene key 'bed.jitter': must be <= {MAX_JITTER} d, "
                             f"got {self.bed.jitter}")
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
        if self.body:
            self._check_overlaps()
        if self.explicit and self.n_loose == 0:
            raise SceneError("scene key 'body': every body is fixed; nothing would move")


def _first_overlap(x, y, width, d):
    """(j, k) of the first pair of bodies closer than d, or None."""
    pairs = close_pairs(x, y, width, d * (1.0 - OVERLAP_TOLERANCE))
    return (int(pairs[0, 0]), int(pairs[0, 1])) if len(pairs) else None


def load_scene(path) -> Scene:
    """Read a scene TOML file, fill defaults and validate it."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise SceneError(f"scene file not found: {path}") from None
    except OSError as exc:
        raise SceneError(f"cannot read scene file {path}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    return Scene.from_dict(data)
