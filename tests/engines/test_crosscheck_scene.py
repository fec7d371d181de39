"""`bedload crosscheck --quick --scene FILE`: every suite built from a scene that is not
the paper's, in every code, judged as the paper's setup is, and what the summary says
of whose setup it was; a scene that makes a suite meaningless skips it with the reason,
and a skip is not a pass; a broken scene file is one line.

The scene (SCENE): grains of d = 2 mm and 2500 kg/m^3 in a bed of 3 layers, kn = 2e6 N/m,
a normal dashpot giving a dry pair of its grains e = 0.6 under the paper's (linear)
dashpot, eta_s = eta_n / 2 (Table 1's ratio), mu = 0.3, tau* = 0.8, and ks = kn / 8: with
Table 1's kn / 4 the engine-equivalent law (sphere inertia) would limit the bed's step to
9.6e-7 s, with kn / 8 it stays at the model's 1.6e-6 s (`bedload check` of the suites'
beds), and the scene's dt = 1e-6 s is 0.62 of both, as the paper's suites run at 0.64 of
theirs. One cross-check of a subset of each suite's quick cases (CASES) in every code,
run once for the module; the paper's quick cross-check is tests/engines/test_crosscheck.py.

What it finds: every comparison of the model passes, and every one of the packing,
sheared-flow, stiffness and forcing suites; two kinds of the engines' do not.
- Their sliding impacts. Their tangential dashpot acts while the elastic shear force is
  below its Coulomb limit, and at the touch that limit (on the total normal force, row
  slip_rule) already holds the normal dashpot's share, so a contact this damped sticks
  before it slides and takes a larger tangential impulse than mu J_n: YADE's e_t at 75
  degrees misses the closed form by 26 % of the change the impact makes, by 2 % with
  eta_s = 0, and not at all with both dashpots 20 times smaller
  (test_the_engines_slide_late_where_the_dashpots_are_strong). Table 1's dashpots are
  20 times weaker than this scene's for its heavier grain. The impacts suite bounds no
  slip_rule, so those records fail.
- The loads of the shared packing (suite 3), by about 1e-10 of the weight, against a
  statics bound of 5e-11 (2 v / (g' T), v the frames' top speed): the native bed is at
  rest to 1e-21 m/s, the engines' vibrates at their round-off, and frames every 10 steps
  sample that vibration (the bed's fastest period is a few steps) too sparsely for their
  mean to be the time average, or their top speed the vibration's.
The test says which fail, and that nothing else does.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from bedload import engines, load_scene
from bedload.constants import A3
from bedload.crosscheck.runner import SUITE_MODULES
from bedload.stability import contact_duration, restitution
from support.engines import need

pytestmark = pytest.mark.engine

CODES = ("native", "yade", "liggghts")
D, SIGMA, KN, E, MU, SHIELDS, DT, LAYERS = 0.002, 2500.0, 2.0e6, 0.6, 0.3, 0.8, 1e-6, 3
TABLE1 = dict(d=0.005, sigma=2650.0, kn=9.45e6, eta_n=0.4)  # the paper's grain and contact


def dry_pair(d: float, sigma: float, kn: float, eta_n: float) -> tuple[float, float]:
    """(omega_0, zeta) of a dry pair of grains (m* = m / 2), computed here."""
    m_star = 0.5 * sigma * A3 * d**3
    return math.sqrt(kn / m_star), eta_n / (2.0 * math.sqrt(m_star * kn))


def eta_for(e: float) -> float:
    """eta_n giving the dry pair the restitution e under the linear dashpot:
    e = exp(-pi zeta / sqrt(1 - zeta^2))."""
    zeta = -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
    return 2.0 * zeta * math.sqrt(0.5 * SIGMA * A3 * D**3 * KN)


ETA_N = eta_for(E)
SCENE = f"""\
[particles]
diameter = {D}
density = {SIGMA}

[bed]
layers = {LAYERS}

[contact]
kn = {KN}
ks = {KN / 8}
eta_n = {ETA_N!r}
eta_s = {ETA_N / 2!r}
mu = {MU}

[fluid]
shields = {SHIELDS}

[time]
dt = {DT}
"""
# a subset of each suite's quick cases (`bedload crosscheck --list --quick --scene FILE`):
# the batch of the scene's friction and one restitution of the sweep in both rules; the
# packing, the contact forces and the sheared flow whole; the fixed grain's cells, the
# scene's own dt and kn 100 x, and its boundary; the carried and turbulent grains
CASES = ("batch-mu0.3", "restitution-e0.5-paper", "packing", "contact_forces", "sheared",
         "fixed-zeta0.1-dt0.5crit", "fixed-zeta0.1-dt2crit", "scene-dt", "kn-100x-dt",
         "boundary-fixed-zeta0.1", "carried", "turbulent")
DRY = """\
[fluid]
enabled = false

[turbulence]
enabled = false
"""


def bedload_cli(*args, timeout=1500):
    return subprocess.run([sys.executable, "-m", "bedload.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def one_line_error(proc, code=2):
    assert proc.returncode == code and "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    return lines[0]


@pytest.fixture(scope="module")
def scene_run(tmp_path_factory):
    for engine in ("yade", "liggghts"):
        need(engine)
    root = tmp_path_factory.mktemp("crosscheck-scene")
    path = root / "grains.toml"
    path.write_text(SCENE)
    out = root / "xc"
    proc = bedload_cli("crosscheck", "--quick", "--scene", path, *CASES, "--out", out)
    assert (out / "summary.json").is_file(), proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc, json.loads((out / "summary.json").read_text()), path, out


def records(summary, **fields):
    return [r for r in summary["records"] if all(r.get(k) == v for k, v in fields.items())]


def test_every_suite_ran_every_code_or_was_skipped_with_a_reason(scene_run):
    proc, summary, path, _ = scene_run
    print(proc.stdout[-4000:])
    assert set(summary["suites"]) | set(summary["skipped"]) == set(SUITE_MODULES)
    for name, suite in summary["suites"].items():
        assert set(suite["codes"]) == set(CODES), name
        assert suite["wall_s"] > 0
    for name, skipped in summary["skipped"].items():
        assert skipped["reason"], name
    # this scene has a bed, a fluid and a flow: no suite is meaningless for it
    assert summary["skipped"] == {}
    assert {(r["suite"], r["code"]) for r in summary["runs"]} == {
        (s, c) for s in SUITE_MODULES for c in CODES}
    assert all(r["status"] in ("finished", "blown-up", "failed") for r in summary["runs"])
    # a run that did not finish is a stiffness cell past its limit, classified from its
    # evidence as a blow-up the check predicted
    for r in summary["runs"]:
        if r["status"] != "finished":
            assert r["suite"] == "stiffness", r
    assert all(c["agreement"] == "agree" for c in summary["cells"])


SLIDING = {"oblique", "tangential", "spin", "pair-spin"}  # the impacts that slide


LOADS = {"load on the fixed row / submerged weight", "force through the plane / weight above"}


def known(r) -> bool:
    """A failure the module's docstring explains: an engine's sliding impact, or an
    engine's load of the shared packing within 1e-9 of the weight."""
    if r["code"] == "native":
        return False
    if r["suite"] == "impacts":
        return r["test"] in SLIDING
    return r["suite"] == "contact_forces" and r["quantity"] in LOADS and r["error"] < 1e-9


def test_only_the_known_records_fail(scene_run):
    proc, summary, _, _ = scene_run
    failed = [r for r in summary["records"] if r["status"] == "fail"]
    unexpected = [f"{r['suite']}/{r['test']}/{r['case']}: {r['quantity']} ({r['code']}, "
                  f"{r['law']}): {r['error']} > {r['tolerance']} {r['note']}"
                  for r in failed if not known(r)]
    assert not unexpected, "\n".join(unexpected[:20])
    assert {(r["suite"], r["code"]) for r in failed if r["suite"] == "impacts"} == {
        ("impacts", "yade"), ("impacts", "liggghts")}
    for name, suite in summary["suites"].items():
        assert suite["passed"] == (name not in ("impacts", "contact_forces")), name
    assert not summary["passed"] and proc.returncode == 1
    assert "FAILED" in proc.stdout.splitlines()[-1]
    # the impacts without sliding pass in every code: the normal ones, and the
    # counter-rotating pair (nothing tangential changes)
    for code in CODES:
        for test in ("normal", "counter-rotating"):
            got = records(summary, suite="impacts", test=test, code=code)
            assert got and all(r["status"] == "pass" for r in got), (code, test)
    # and the shared packing's contacts are the native ones in every code
    assert all(r["status"] != "fail" for r in records(summary, suite="contact_forces")
               if r["quantity"] not in LOADS)


def test_the_engines_slide_late_where_the_dashpots_are_strong(tmp_path):
    """The sliding impacts' failure is the dashpots': one impact at 75 degrees onto a
    fixed grain, in YADE and natively, with the scene's dashpots, without the tangential
    one, and with both 20 times smaller. The error of e_t over the change the impact
    makes: YADE 0.26, 0.022, 4e-4; the model below 1e-3 in all three."""
    from bedload import run
    from bedload.crosscheck import impacts
    from bedload.crosscheck.impact_theory import rebound
    need("yade")
    path = tmp_path / "grains.toml"
    path.write_text(SCENE)
    base = load_scene(path)
    impact = impacts.Impact("oblique", "75deg", "fixed",
                            impacts.SPEED * math.cos(math.radians(75)),
                            impacts.SPEED * math.sin(math.radians(75)))
    c = base.contact
    errors = {}
    for label, keys in (("scene", {}), ("no eta_s", {"contact.eta_s": 0.0}),
                        ("weak", {"contact.eta_n": c.eta_n / 20, "contact.eta_s": c.eta_s / 20})):
        scene = impacts.base_scene([impact], impacts.impact_dt(base), base=base.replace(**keys))
        for code in ("native", "yade"):
            m = impacts.measure(run(scene, engine=code, out=tmp_path / label / code), [impact])[0]
            pair = impacts.target_pair("fixed", scene, engines.inertia(code, scene))
            e = restitution(impacts._zeta(scene, pair.m_star), engines.normal_rule(code, scene))
            exact = rebound(pair, m["vn0"], m["vt0"], 0.0, 0.0, scene.contact.mu, e)
            errors[label, code] = abs(m["vt1"] - exact["vt"]) / abs(exact["vt"] - m["vt0"])
    print(errors)
    assert all(errors[label, "native"] < 1e-3 for label in ("scene", "no eta_s", "weak"))
    assert errors["scene", "yade"] > 0.1
    assert errors["no eta_s", "yade"] < 0.2 * errors["scene", "yade"]
    assert errors["weak", "yade"] < 2e-3


def test_the_impact_references_follow_the_scene(scene_run):
    """The closed forms are the scene's: the pair's restitution and contact duration
    for its mass, kn and dashpot (e = 0.6 by construction), not Table 1's."""
    _, summary, _, _ = scene_run
    omega, zeta = dry_pair(D, SIGMA, KN, ETA_N)
    paper_omega, paper_zeta = dry_pair(**TABLE1)
    e = records(summary, suite="impacts", test="normal", case="pair#0", code="native",
                quantity="restitution", law="own")
    t_c = records(summary, suite="impacts", test="normal", case="pair#0", code="native",
                  quantity="contact duration", law="own")
    assert len(e) == len(t_c) == 1
    assert e[0]["reference"] == pytest.approx(restitution(zeta, "paper"), rel=1e-9)
    assert e[0]["reference"] == pytest.approx(E, rel=1e-9)
    assert t_c[0]["reference"] == pytest.approx(contact_duration(omega, zeta, "paper"),
                                                rel=1e-9)
    # the paper's pair: e = 0.978, t_c = 9.5e-6 s
    assert abs(e[0]["reference"] - restitution(paper_zeta, "paper")) > 0.3
    assert t_c[0]["reference"] < 0.6 * contact_duration(paper_omega, paper_zeta, "paper")
    assert e[0]["zeta"] == pytest.approx(zeta, rel=1e-9)
    # every code measured it within its tolerance: the engines against the scene's law
    # (their own law clips the total normal force: another closed form, as much
    # the scene's)
    for code in ("yade", "liggghts"):
        scene_law = records(summary, suite="impacts", test="normal", case="pair#0", code=code,
                            quantity="restitution", law="scene")
        own = records(summary, suite="impacts", test="normal", case="pair#0", code=code,
                      quantity="restitution", law="own")
        assert scene_law[0]["reference"] == pytest.approx(E, rel=1e-9), code
        assert own[0]["reference"] == pytest.approx(restitution(zeta, "clip"), rel=1e-9)
        assert scene_law[0]["status"] == own[0]["status"] == "pass", code
    # the oblique impacts slide with the scene's friction
    assert {r["mu"] for r in records(summary, suite="impacts", test="oblique",
                                     quantity="tangential restitution e_t")} == {MU}


def test_the_summary_and_the_report_name_the_setup(scene_run, tmp_path):
    proc, summary, path, out = scene_run
    scene = load_scene(path)
    assert summary["setup"]["scene"] == str(path)
    assert summary["setup"]["hash"] == scene.hash
    assert f"setup: the scene {path} (hash {scene.hash})" in proc.stdout
    # the suites ran the scene's physics: the sheared runs are its bed at its step
    sheared = [r for r in summary["runs"] if r["suite"] == "sheared"]
    assert sheared and all(r["dt"] == DT for r in sheared)
    from bedload.report.build import build_report
    html = tmp_path / "report.html"
    build_report([str(out)], str(html))
    assert f"the scene {path} (hash {scene.hash})" in html.read_text()


def test_a_scene_without_fluid_skips_the_sheared_suite(tmp_path):
    """A dry scene has no sheared flow and no fluid forcing: both are skipped with the
    reason, and neither is called passed; the suites that ran are judged as ever."""
    dry = tmp_path / "dry.toml"
    dry.write_text(SCENE.replace("[fluid]\nshields = 0.8\n", DRY))
    out = tmp_path / "xc"
    proc = bedload_cli("crosscheck", "--quick", "--scene", dry, "--engines", "native",
                       "sheared", "forcing", "fixed-zeta0.1-dt0.5crit", "--out", out)
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["skipped"]) == {"sheared", "forcing"}
    assert "no fluid" in summary["skipped"]["sheared"]["reason"]
    assert set(summary["suites"]) == {"stiffness"}  # the skipped suites are not passed
    assert summary["passed"] and proc.returncode == 0, proc.stdout + proc.stderr
    assert "skipped [sheared] (not passed): the scene has no fluid" in proc.stdout
    assert "PASSED (1 suite ran; 2 skipped, not passed: sheared, forcing)" in proc.stdout
    # a run of skipped suites alone passes nothing
    proc = bedload_cli("crosscheck", "--quick", "--scene", dry, "--engines", "native",
                       "sheared", "--out", tmp_path / "none")
    summary = json.loads((tmp_path / "none" / "summary.json").read_text())
    assert not summary["passed"] and summary["suites"] == {} and proc.returncode == 1
    assert "NOTHING RUN" in proc.stdout


def test_a_broken_scene_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[contact]\nkn = 'stiff'\n")
    assert "contact.kn" in one_line_error(bedload_cli(
        "crosscheck", "--quick", "--scene", bad, "--out", tmp_path / "xc"))
    assert not (tmp_path / "xc").exists()
    assert "not found" in one_line_error(bedload_cli(
        "crosscheck", "--scene", tmp_path / "absent.toml", "--list"))
    bad.write_text("[contact\n")
    assert "not valid TOML" in one_line_error(bedload_cli(
        "crosscheck", "--quick", "--scene", bad, "--out", tmp_path / "xc"))
