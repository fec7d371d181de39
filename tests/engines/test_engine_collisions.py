"""The contact parameter mapping proven by binary collisions (docs/engines.md): the same normal
and oblique impacts in YADE, LIGGGHTS and the native model with contact.normal_rule =
"clip" (both engines clip the total normal force at zero), against the analytic
restitution of the linear spring-dashpot, bedload.stability.restitution(zeta, "clip").

A wrong factor in the mapping shows at once: YADE given the contact's own kn instead of
2 kn (its Ip2 puts the two materials in series) would halve the stiffness and double the
damping ratio; LIGGGHTS without absolute damping would read eta_n per unit mass.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import bedload
from bedload.stability import restitution
from support.scenes import D, explicit_scene
from support.engines import need

pytestmark = pytest.mark.engine

V = 0.2  # m/s, speed of approach
GAP = 2e-6  # m between the surfaces at the start
ANGLE = 0.3  # rad between the line of centres and the approach of the oblique impact


def impact(kind):
    """Bodies of an impact: a free pair head-on, a grain onto a fixed grain, or an
    oblique pair that slides while in contact."""
    x0, y0 = 0.01, 0.01
    if kind == "pair":
        return [dict(x=x0, y=y0, vx=V / 2), dict(x=x0 + D + GAP, y=y0, vx=-V / 2)]
    if kind == "fixed":
        return [dict(x=x0, y=y0, fixed=True), dict(x=x0 + D + GAP, y=y0, vx=-V)]
    c, s = math.cos(ANGLE), math.sin(ANGLE)
    return [dict(x=x0, y=y0, vx=V / 2, vy=0.05),
            dict(x=x0 + (D + GAP) * c, y=y0 + (D + GAP) * s, vx=-V / 2, vy=-0.05)]


def scene_of(kind, **dotted):
    return explicit_scene(impact(kind), **{"contact.normal_rule": "clip", "time.dt": 1e-7,
                                           "time.duration": 5e-5, "output.every": 5e-5,
                                           "particles.inertia": "sphere", **dotted})


def relative(result):
    """Normal and tangential relative velocity of body 1 against body 0, first and last
    frame, in the frame of the line of centres."""
    out = []
    for t in (0.0, result.frames["t"].max()):
        f = result.frame(t).set_index("id")
        dx = f.at[1, "x_unwrapped"] - f.at[0, "x_unwrapped"]
        dy = f.at[1, "y"] - f.at[0, "y"]
        n = np.array([dx, dy]) / math.hypot(dx, dy)
        dv = np.array([f.at[1, "vx"] - f.at[0, "vx"], f.at[1, "vy"] - f.at[0, "vy"]])
        out.append((dv @ n, dv @ np.array([-n[1], n[0]])))
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """{(engine, kind): Result} for the engines that can run here, and native."""
    root = tmp_path_factory.mktemp("collisions")
    done = {}

    def get(engine, kind):
        if (engine, kind) not in done:
            if engine != "native":
                need(engine)
            done[engine, kind] = bedload.run(scene_of(kind), engine=engine,
                                             out=root / f"{engine}_{kind}")
        return done[engine, kind]

    return get


@pytest.mark.parametrize("engine", ["yade", "liggghts"])
@pytest.mark.parametrize("kind", ["pair", "fixed", "oblique"])
def test_restitution_matches_the_analytic_result(runs, engine, kind):
    scene = scene_of(kind)
    m_star = scene.mass if kind == "fixed" else 0.5 * scene.mass
    zeta = scene.contact.eta_n / (2.0 * math.sqrt(m_star * scene.contact.kn))
    (vn0, _), (vn1, _) = relative(runs(engine, kind))
    assert -vn1 / vn0 == pytest.approx(restitution(zeta, "clip"), rel=0.02)
    (nvn0, _), (nvn1, _) = relative(runs("native", kind))
    assert -vn1 / vn0 == pytest.approx(-nvn1 / nvn0, rel=1e-3)


@pytest.mark.parametrize("engine", ["yade", "liggghts"])
def test_oblique_impact_slides_as_the_native_model(runs, engine):
    """The oblique impact slides: the tangential rebound depends on ks, eta_s and mu.
    The engines bound the shear by mu times the total normal force, the native model by
    mu e_n (the spring part): at Table 1's damping that is a 0.1 % difference."""
    (_, vt0), (_, vt1) = relative(runs(engine, "oblique"))
    (_, nvt0), (_, nvt1) = relative(runs("native", "oblique"))
    assert vt0 == pytest.approx(nvt0, rel=1e-9)
    assert abs(vt1 - vt0) > 0.1 * abs(vt0)  # the contact did change the sliding speed
    assert vt1 == pytest.approx(nvt1, rel=0.02)


def test_engines_agree_with_each_other(runs):
    need("yade")
    need("liggghts")
    (_, _), (yn, yt) = relative(runs("yade", "oblique"))
    (_, _), (ln, lt) = relative(runs("liggghts", "oblique"))
    assert yn == pytest.approx(ln, rel=1e-5) and yt == pytest.approx(lt, rel=1e-4)
