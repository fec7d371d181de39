"""Two-way coupling in the native model (bedload.native.coupling; docs/coupling.md): the
fluid column wired into the kernel, checked by conservation and by the column alone.

1. With no free grain the coupled column reaches the steady profile of fluid_column
   alone (the same cells, solid fraction and drive).
2. Over a coupled run with grains in contact, the column's momentum changes by the
   drive's impulse less the wall's friction and the impulse the grains took, measured
   here from the grains (their drag impulse and added mass), to round-off; a mutant
   that deposits the impulse with the wrong sign, or not at all, fails it.
3. A free grain in the flow gains, as its own momentum m_s v, what the fluid loses.
4. A one-way scene compiles none of it: the kernel's `column` argument is None.
"""

from __future__ import annotations

import types

import numba
import numpy as np
import pytest

import bedload
from bedload.constants import A3
from bedload.errors import SceneError
from bedload.native import coupling
from bedload.native import fluid_column as fc
from bedload.native.run import NativeModel
from support.scenes import explicit_scene

D = 0.005
W = 5 * D
FIXED_ROW = [dict(x=(k + 0.5) * D, y=0.5 * D, fixed=True) for k in range(5)]
BASE = {"domain.width": W, "fluid.enabled": True, "fluid.shear_velocity": 0.02,
        "fluid.depth": 0.02, "fluid.origin": 0.005, "fluid.coupling": "two-way",
        "time.dt": 1e-5, "time.duration": 0.01, "output.every": 0.005}


def _model(bodies, **dotted):
    scene = explicit_scene(bodies, **{**BASE, **dotted})
    model = NativeModel(scene)
    model.start_two_way()
    return scene, model


def _run(model, n_steps):
    two_way = model.two_way
    fluid = model.fluid_block(False)
    status, done, _, _ = two_way.advance(model, n_steps, 0.0, fluid, model.turb)
    assert (status, done) == (0, n_steps)
    return two_way


def test_with_no_free_grain_the_coupled_column_is_the_column_alone():
    """A grain far above the column, pinned (inverse mass zero): nothing moves and the
    column holds the fixed row alone. Stepped coupled (the kernel between its steps) it
    follows fluid_column's `step` alone from the same start; and started from the
    steady profile of the column alone (backward Euler with long steps, whose fixed
    point is the steady state: the wall takes rho u*^2), it stays there."""
    scene, model = _model(FIXED_ROW + [dict(x=0.01, y=0.06)],
                          **{"fluid.coupling_interval": 0.01, "time.dt": 1e-3,
                             "run.gravity": 0.0})
    model.grains.inv_mass[-1] = 0.0
    model.grains.inv_inertia[-1] = 0.0
    two_way = model.two_way
    n = two_way.n_cells
    rho, nu = scene.fluid.density, scene.fluid.viscosity
    phi, lm = np.zeros(n), np.zeros(n + 1)
    fc.solid_fraction(model.grains.y[:-1], 0.5 * D, two_way.y_b, two_way.dz, W, D, True, phi)
    fc.mixing_length(phi, two_way.dz, coupling.KAPPA_COLUMN, two_way.phi_max, lm)
    eps = 1.0 - phi
    g, nu_t, none = np.zeros(n), np.zeros(n), np.zeros(n)

    def alone(u, dt, steps):
        for _ in range(steps):
            wall = fc.step(u, eps, lm, none, two_way.dz, dt, nu, rho, two_way.tau_top, 0.0,
                           two_way.side, 1, g, nu_t)
        return wall

    # the same trajectory: 50 intervals from the log law
    u = two_way.u.copy()
    alone(u, two_way.dt, 50)
    _run(model, 50 * two_way.steps)
    assert np.array_equal(two_way.eps, eps) and np.array_equal(two_way.lm, lm)
    assert np.abs(two_way.u - u).max() <= 1e-13 * u.max()
    assert two_way.budget[coupling.GRAINS] == 0.0
    # the steady profile of the column alone
    steady = u.copy()
    wall = alone(steady, 1000.0, 2000)
    assert wall == pytest.approx(two_way.tau_top, rel=1e-9)
    two_way.u[:] = steady
    _run(model, 50 * two_way.steps)
    assert np.abs(two_way.u - steady).max() <= 1e-9 * steady.max()


def _measured_end(record):
    """TwoWay.end wrapped: before each interval's end, the impulse the grains took,
    measured here from the kernel's drag impulse and the grains' velocity change (the
    added mass), per unit plan area; and the column's momentum before and after."""
    real = coupling.TwoWay.end

    def end(self, grains):
        loose = grains.inv_mass > 0
        p = (self.block.impulse - self.added * (grains.vx - self.v_start))[loose].sum()
        before = fc.momentum(self.u, self.eps, self.dz, self.rho)
        eps = self.eps.copy()
        real(self, grains)
        record.append((p / self.area, before, fc.momentum(self.u, eps, self.dz, self.rho)))
    return end


def _budget_run(monkeypatch, end=None, **dotted):
    """A fixed row and six loose grains settling on it under gravity in the sheared
    column (contacts, drag, added mass): per interval, what the grains took (measured
    from them), the column's momentum before and after; and the run's TwoWay."""
    loose = [dict(x=k * D, y=1.37 * D) for k in range(5)] + [dict(x=0.01, y=2.5 * D)]
    _, model = _model(FIXED_ROW + loose, **{"run.gravity": 9.81, "time.dt": 2e-6, **dotted})
    record = []
    monkeypatch.setattr(coupling.TwoWay, "end", _measured_end(record))
    if end is not None:
        monkeypatch.setattr(coupling, "end", end)
    two_way = _run(model, 2000)  # 4 ms, 40 intervals
    return record, two_way


@pytest.mark.parametrize("walls", [{}, {"fluid.channel_width": 1.3 * D}],
                         ids=["no-side-walls", "side-walls"])
def test_the_fluid_loses_what_the_grains_take_to_round_off(monkeypatch, walls):
    """With side walls (a flume 1.3 d wide) too: the walls' friction is in the budget's
    wall term, and they took a share the test can see."""
    if walls:  # the same run without them first (its patches undone after it)
        with monkeypatch.context() as m:
            bottom_only = _budget_run(m)[1].record()["budget"]["wall"]
    record, two_way = _budget_run(monkeypatch, **walls)
    if walls:
        assert two_way.record()["budget"]["wall"] > 1.01 * bottom_only
    grains = sum(p for p, _, _ in record)
    b = two_way.record()["budget"]
    scale = two_way.momentum_scale
    # the run's budget as recorded (meta.json "two_way")
    assert abs(b["residual"]) < 1e-13 * scale
    assert b["grains"] == pytest.approx(grains, rel=1e-12)
    assert abs(grains) > 1e-4 * scale  # the grains took a momentum the test can see
    # interval by interval, the grains' impulse measured from the grains
    change = sum(after - before for _, before, after in record)
    assert abs(change - (b["drive"] - b["wall"] - grains)) < 1e-13 * scale
    assert b["drive"] == pytest.approx(two_way.tau_top * two_way.dt * len(record), rel=1e-12)


def _mutant_end(deposit):
    """coupling.end with `deposit` replaced, run as Python (its compiled helpers kept)."""
    py = coupling.end.py_func
    return types.FunctionType(py.__code__, {**py.__globals__, "deposit": deposit}, "end")


@pytest.mark.parametrize("deposit", [
    lambda yc, r, p, y_b, dz, w, out: fc.deposit(yc, r, -p, y_b, dz, w, out),  # wrong sign
    lambda yc, r, p, y_b, dz, w, out: None,  # not deposited
], ids=["wrong-sign", "not-deposited"])
def test_a_mutant_of_the_deposit_breaks_the_budget(monkeypatch, deposit):
    record, two_way = _budget_run(monkeypatch, end=_mutant_end(deposit))
    grains = sum(p for p, _, _ in record)
    change = sum(after - before for _, before, after in record)
    b = two_way.budget
    assert abs(change - (b[coupling.DRIVE] - b[coupling.WALL] - grains)) \
        > 1e3 * 1e-13 * two_way.momentum_scale


def test_a_free_grain_gains_what_the_fluid_loses():
    """One grain at rest in the moving column, nothing else loose, no gravity: over the
    run its own momentum m_s v_x (without the added mass: the fluid's share of its
    inertia) is the impulse the column lost to it, and the column's change is the
    drive less the wall and that."""
    scene, model = _model(FIXED_ROW + [dict(x=0.01, y=0.012)], **{"run.gravity": 0.0})
    two_way = _run(model, 1000)
    m_s = scene.particles.density * A3 * D**3
    gained = m_s * model.grains.vx[-1] / two_way.area
    b = two_way.record()["budget"]
    assert gained > 0.0
    assert b["grains"] == pytest.approx(gained, rel=1e-12)
    assert abs(b["change"] - (b["drive"] - b["wall"] - gained)) < 1e-13 * two_way.momentum_scale


def test_a_one_way_scene_compiles_no_coupling(monkeypatch, tmp_path):
    """The kernel's `column` is None in a one-way run (Numba prunes its branches), a
    structures.Column in a two-way one; `bedload run` runs the two-way scene natively
    and records the column in meta.json."""
    from bedload.native import kernel
    names = list(__import__("inspect").signature(kernel.advance.py_func).parameters)
    real = kernel.advance
    seen = []

    def spy(*args):
        seen.append(str(numba.typeof(args[names.index("column")])))
        return real(*args)

    monkeypatch.setattr(kernel, "advance", spy)
    bodies = FIXED_ROW + [dict(x=0.01, y=0.012)]
    one_way = explicit_scene(bodies, **{**BASE, "fluid.coupling": "one-way",
                                        "turbulence.enabled": True,
                                        "time.duration": 1e-3, "output.every": 5e-4})
    bedload.run(one_way, out=tmp_path / "one", force=True)
    assert seen and set(seen) == {"none"}
    seen.clear()
    two = bedload.run(one_way.replace(**{"fluid.coupling": "two-way"}), out=tmp_path / "two",
                      force=True)
    assert seen and all(s.startswith("Column(") for s in seen)
    record = two.meta["two_way"]
    assert set(record["budget"]) >= {"drive", "wall", "grains", "change", "residual"}
    assert len(record["profile"]["u"]) == record["n_cells"]
    assert record["drag_centroid_origin"] == pytest.approx(0.012, abs=1e-4)


def test_an_interrupted_two_way_run_resumes_bit_identically(monkeypatch, tmp_path):
    """The checkpoint holds the column (its velocity, the interval under way, the
    budget): a run stopped mid-interval and resumed ends as the one never stopped."""
    from bedload.errors import InterruptedRun
    from bedload.native import run as native_run
    loose = [dict(x=k * D, y=1.37 * D) for k in range(5)] + [dict(x=0.01, y=2.5 * D)]
    scene = explicit_scene(FIXED_ROW + loose, **{**BASE, "run.gravity": 9.81, "time.dt": 2e-6,
                                                 "time.duration": 2e-3,
                                                 "output.every": 3.1e-4})
    full = bedload.run(scene, out=tmp_path / "full", force=True)
    real = native_run._Driver.record

    def record(self, t):
        real(self, t)
        if self.model.steps == 465:  # three frames of 155 steps: mid-interval (50 steps)
            self.interrupts.caught = True

    monkeypatch.setattr(native_run._Driver, "record", record)
    with pytest.raises(InterruptedRun):
        bedload.run(scene, out=tmp_path / "cut", force=True)
    monkeypatch.setattr(native_run._Driver, "record", real)
    resumed = bedload.run(scene, out=tmp_path / "cut", force=True, resume=True)
    assert resumed.frames.equals(full.frames)
    assert resumed.meta["two_way"] == full.meta["two_way"]


def test_the_slope_drive_tilts_gravity_on_the_grains():
    """fluid.drive = "slope": the column is driven by rho eps g S, and a free grain (no
    contact in the run) takes gravity along the slope, its whole weight sigma A3 d^3 g S,
    beside the fluid's impulse, and its submerged weight times cos(theta) across it."""
    S, g = 0.01, 9.81
    dotted = {k: v for k, v in BASE.items() if k != "fluid.shear_velocity"}
    scene = explicit_scene(FIXED_ROW + [dict(x=0.01, y=0.012)],
                           **{**dotted, "fluid.drive": "slope", "fluid.slope": S,
                              "run.gravity": g})
    model = NativeModel(scene)
    model.start_two_way()
    two_way = _run(model, 1000)
    t = 1000 * scene.time.dt
    m_s = scene.particles.density * A3 * D**3
    b = two_way.record()["budget"]
    assert two_way.tau_top == 0.0 and two_way.accel == pytest.approx(g * S, rel=1e-15)
    assert abs(b["residual"]) < 1e-13 * two_way.momentum_scale
    gained = m_s * model.grains.vx[-1] / two_way.area
    along = m_s * g * S * t / two_way.area
    assert gained == pytest.approx(b["grains"] + along, rel=1e-9)
    # the mutant without gravity along the slope (the fluid's impulse alone) is off by
    # `along`, a million times the tolerance
    assert along > 1e6 * 1e-9 * abs(gained)
    # across the bed: the kernel's weight (the vertical drag slows the fall too)
    assert model.weight == pytest.approx(scene.weight * np.sqrt(1.0 - S * S), rel=1e-15)
    assert model.grains.vy[-1] < 0.0


def test_a_flume_column_spans_the_flow_height_above_its_floor_between_its_walls():
    """fluid.depth_from = "bottom": the column's top is fluid.depth above its floor (the
    fixed row's centre plane), and the flow table and the column see the depth above
    the origin; fluid.channel_width: the slab the solid fraction is taken over and the
    walls' friction (2 / W). Mutants: the depth from the origin, a slab one d thick."""
    grain = [dict(x=0.01, y=0.012)]
    flume = {"fluid.depth_from": "bottom", "fluid.channel_width": 1.3 * D}
    _, model = _model(FIXED_ROW + grain, **flume)
    two_way, y_b = model.two_way, 0.5 * D
    assert two_way.y_b == pytest.approx(y_b)
    assert two_way.n_cells * two_way.dz == pytest.approx(BASE["fluid.depth"], rel=1e-9)
    above_origin = y_b + BASE["fluid.depth"] - BASE["fluid.origin"]
    assert model.flow_scene().fluid.depth == pytest.approx(above_origin, rel=1e-12)
    assert two_way.thickness == two_way.area / W == pytest.approx(1.3 * D)
    assert two_way.side == pytest.approx(2.0 / (1.3 * D))
    _, origin = _model(FIXED_ROW + grain)
    assert origin.two_way.n_cells * origin.two_way.dz == pytest.approx(
        BASE["fluid.origin"] + BASE["fluid.depth"] - y_b, rel=1e-9)
    assert origin.two_way.thickness == D and origin.two_way.side == 0.0


def test_a_free_surface_below_the_bed_is_one_line():
    """A flow height above the bottom that leaves the packed bed's origin dry: SceneError
    (one line) when the column starts, before any step."""
    with pytest.raises(SceneError, match="below the packed bed's surface") as err:
        _model(FIXED_ROW + [dict(x=0.01, y=0.012)],
               **{"fluid.depth_from": "bottom", "fluid.depth": 0.001})
    assert "\n" not in str(err.value)
