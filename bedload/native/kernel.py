"""The time-stepping kernel of the native model.

One call advances the system n_steps with the leapfrog (symplectic Euler) scheme:
forces from positions at t and velocities at t - dt/2, then v += a dt, x += v dt.

The arguments are the named structures of bedload.native.structures. Every optional
block is an argument that is either its structure (or value) or None. Numba compiles one specialisation per combination of types and prunes the
`is None` branches at compile time, so a block a scene switches off is not in the
machine code that runs it: no drag in a packing-only scene, no
tangential spring without friction, no cap test without caps, no weight without
gravity. A fixed grain is data, not code: its inverse mass and inertia are zero.

A step is four loops (in the threaded build each free of write conflicts, see THREADED):
1. per pair: the separation (normal, overlap);
2. per pair in contact (eqs. 5-13): the contact force;
3. per grain: the fluid force (eqs. 1, 2, 4, 14-18);
4. per grain: the contact forces, the update, the blow-up bounds as reductions.
Short loops are deliberate: one loop doing all of it keeps too many values live and
its chain of dependent operations (square root, division, springs, slip) leaves the
processor idle; split, each loop overlaps its iterations (docs/model.md, "Speed").
A pair list stays fixed between rebuilds, so `_steps` runs until a rebuild is due and
`advance` rebuilds between its calls: an array reassigned inside the stepping loop
would cost an atomic reference count per step.
The same source is compiled twice: `advance` (serial) and `advance_parallel`.

Blow-up (overlap, speed, NaN, a grain below the bed) is detected from what the passes
compute anyway and returned as a status code with the culprit grain.
"""

import math
import types

import numpy as np
from numba import njit, prange

from .neighbours import ROLE, build_pairs, grain_pairs
from .rng import normal_pair
from .structures import Work

OK, NAN, OVERLAP, SPEED, LEFT, ENERGY = 0, 1, 2, 3, 4, 5
# Which build a twin of `_steps` is (see `_twin`): threaded, pass 2 keeps its forces per
# pair for pass 4 to gather; serial, it adds them to the grains directly.
THREADED = False
# Indices are unsigned in the stepping loops: a signed index costs a wrap-around test
# (a negative index counts from the end) at every array access. Unsigned arithmetic
# needs unsigned constants: Numba turns uint64 + int64 into a float.
ZERO, ONE = np.uint64(0), np.uint64(1)
STATUS = {NAN: "a non-finite position or velocity", OVERLAP: "an overlap beyond the bound",
          SPEED: "a speed beyond the bound", LEFT: "a grain below the fixed bed",
          ENERGY: "mechanical energy growing without a source"}


@njit(cache=True)
def _flow_row(s, nrow):
    """Row index and weight of elevation s (in table steps) for linear interpolation."""
    if s <= 0.0:
        return 0, 0.0
    if s >= nrow - 1.0:
        return nrow - 2, 1.0
    k = int(s)
    return k, s - k


@njit(cache=True)
def _contact_law(overlap, nx, ny, dvx, dvy, w_sum, e_n, e_s, active, law, cap_n, friction,
                 cap_s):
    """Springs and forces of a pair in contact (eqs. 5-13): (e_n, e_s, f_n, f_s).
    dv = v_i - v_j; e_n, e_s are the springs of the last step. A joint that would
    pull (e_n < 0, eq. 11) gives no force and drops its history: all four zero."""
    vn = dvx * nx + dvy * ny  # rate of approach, d(xi_n)/dt
    if active:
        e_n = e_n + law.kn * vn * law.dt  # eq. 7
        t_in = law.dt
    else:
        # First detection: the springs hold what the part of the last step in contact
        # gave them, the overlap for e_n and overlap / approach rate of sliding for e_s,
        # not a whole step of either (an overlap without approach: no sliding yet)
        e_n = law.kn * overlap
        t_in = min(overlap / vn, law.dt) if vn > 0.0 else 0.0
    if cap_n is not None:
        e_n = min(e_n, cap_n)
    if e_n < 0.0:
        return 0.0, 0.0, 0.0, 0.0
    f_n = e_n + law.eta_n * vn  # eqs. 5, 8
    if law.clip and f_n < 0.0:
        f_n = 0.0
    f_s = 0.0
    if friction is not None:
        vt = -dvx * ny + dvy * nx + 0.5 * law.d * w_sum  # sliding rate incl. spin
        e_s = e_s + friction.ks * vt * t_in  # eq. 9
        if cap_s is not None:
            e_s = max(-cap_s, min(e_s, cap_s))
        limit = friction.mu * e_n
        slid = max(-limit, min(e_s, limit))  # Coulomb slip, eqs. 12-13
        # a select, not a branch: whether a grain slips is as good as random
        f_s = slid if slid != e_s else e_s + friction.eta_s * vt  # eqs. 6, 10
        e_s = slid
    return e_n, e_s, f_n, f_s


@njit(cache=True)
def _overlap_culprit(x, y, pi, pj, m, width, d):
    """The grain of the deepest overlap and its depth (searched once the bound is past)."""
    dx = x[pj[:m]] - x[pi[:m]]
    dx -= width * np.round(dx / width)
    overlap = d - np.sqrt(dx * dx + (y[pj[:m]] - y[pi[:m]]) ** 2)
    p = overlap.argmax()
    return pi[p], overlap[p]


@njit(cache=True)
def _motion_culprit(status, y, vx, vy, invm):
    """The grain behind a NaN, speed or floor status and its value."""
    v2 = vx * vx + vy * vy
    if status == NAN:
        i = np.isnan(v2).argmax()
        return i, v2[i]
    if status == SPEED:
        i = v2.argmax()
        return i, math.sqrt(v2[i])
    i = np.where(invm > 0.0, y, np.inf).argmin()
    return i, y[i]


def _steps(n_steps, t0, grains, pairs, work, law, friction, cap_n, cap_s, weight, fluid, turb,
           collisions, bounds):
    """Advance up to n_steps with one pair list. Returns (status, steps done, culprit,
    value, rebuild due). `work` (structures.Work) holds one row per pair in the
    threaded build, so that a grain's gather reads one cache line per pair."""
    # locals, not attributes, in the loops: names the parallel loops capture once
    x, y, vx, vy, w = grains.x, grains.y, grains.vx, grains.vy, grains.omega
    img, invm, invI = grains.image, grains.inv_mass, grains.inv_inertia
    touched, fdx, fdy, xr, yr = grains.touched, grains.fdx, grains.fdy, grains.x_ref, grains.y_ref
    # unsigned pair indices: see ZERO, ONE
    pi, pj = pairs.i.view(np.uint32), pairs.j.view(np.uint32)
    en, es, act, fno, fso = pairs.e_n, pairs.e_s, pairs.active, pairs.f_n, pairs.f_s
    apart = pairs.apart
    rows, gnx, gny, gov, live, frc = work.rows, work.nx, work.ny, work.overlap, work.live, \
        work.forces
    fresh = work.fresh
    if collisions is not None:
        starts = collisions.count
    d, dt, width = law.d, law.dt, law.width
    reb2 = 0.25 * law.skin * law.skin
    ov_limit, v2_limit, y_floor = bounds.overlap, bounds.speed2, bounds.floor
    m = np.uint64(pi.size)
    n = np.uint64(x.size)
    if fluid is not None:
        table, y_lo, inv_dy, c_quad, c_lin, y0 = fluid
    if turb is not None:
        xi, zeta, t_next, counter, key = turb
    for step in range(n_steps):
        t = t0 + step * dt
        last = step == n_steps - 1
        # -- 1, per pair: normal and overlap. Threaded, by pair (gov <= 0: apart);
        # serial, only the pairs in contact, listed in order in `live`
        nlive = ZERO
        for p in prange(m):
            if last:
                fno[p] = 0.0
                fso[p] = 0.0
            i = pi[p]
            j = pj[p]
            dx = x[j] - x[i]
            if dx > 0.5 * width:
                dx -= width
            elif dx < -0.5 * width:
                dx += width
            dy = y[j] - y[i]
            dist2 = dx * dx + dy * dy
            q = p if THREADED else nlive
            if dist2 < d * d:
                dist = math.sqrt(dist2)
                inv = 1.0 / dist
                gnx[q] = dx * inv
                gny[q] = dy * inv
                gov[q] = d - dist
                if not THREADED:
                    live[nlive] = p
                    nlive += ONE
            else:
                if THREADED:
                    gov[p] = 0.0
                if collisions is not None and dist2 > collisions.reach2:
                    apart[p] = 1
                if act[p]:  # surfaces apart: the joint opens and its history is dropped
                    act[p] = 0
                    en[p] = 0.0
                    es[p] = 0.0
        # -- 2, per pair in contact: the force on i (j gets the opposite), the torque
        # -r f_s both grains get. Threaded, kept per pair for pass 4 to gather; serial,
        # added to the grains at once. fno, fso: the last step's forces (contact output)
        worst = 0.0
        count = m if THREADED else nlive
        for q in prange(count):
            overlap = gov[q]
            if overlap > 0.0:  # (the serial list holds contacts only)
                p = q if THREADED else live[q]
                worst = max(worst, overlap)
                i = pi[p]
                j = pj[p]
                nx = gnx[q]
                ny = gny[q]
                e_n, e_s, f_n, f_s = _contact_law(
                    overlap, nx, ny, vx[i] - vx[j], vy[i] - vy[j], w[i] + w[j], en[p], es[p],
                    act[p], law, cap_n, friction, cap_s)
                if collisions is not None:  # an impact begins: counted for both grains
                    impact = not act[p] and apart[p]
                    apart[p] = 0
                    if THREADED:
                        fresh[p] = impact
                    elif impact:
                        starts[i] += 1
                        starts[j] += 1
                act[p] = 1
                en[p] = e_n
                es[p] = e_s
                fxp = -f_n * nx + f_s * ny  # -f_n n - f_s t with t = (-n_y, n_x)
                fyp = -f_n * ny - f_s * nx
                tqp = -0.5 * d * f_s
                if THREADED:
                    frc[p, 0] = fxp
                    frc[p, 1] = fyp
                    frc[p, 2] = tqp
                    frc[p, 3] = overlap
                else:
                    frc[i, 0] += fxp
                    frc[i, 1] += fyp
                    frc[i, 2] += tqp
                    frc[j, 0] -= fxp
                    frc[j, 1] -= fyp
                    frc[j, 2] += tqp
                    touched[i] = 1
                    touched[j] = 1
                if last:
                    fno[p] = f_n
                    fso[p] = f_s
            elif THREADED:  # apart: a zero for the gather
                frc[q, 0] = 0.0
                frc[q, 1] = 0.0
                frc[q, 2] = 0.0
                frc[q, 3] = 0.0
                if collisions is not None:
                    fresh[q] = 0
        if worst > ov_limit:
            culprit, value = _overlap_culprit(x, y, pi, pj, m, width, d)
            return OVERLAP, step, culprit, value, False
        # -- 3, per grain: the fluid force, kept as output (fdx, fdy)
        if fluid is not None:
            for i in prange(n):
                if invm[i] == 0.0:
                    continue
                k, f = _flow_row((y[i] - y0 - y_lo) * inv_dy, table.shape[0])
                g = 1.0 - f
                ux = g * table[k, 0] + f * table[k + 1, 0]
                uy = 0.0
                if turb is not None:
                    if t >= t_next[i]:
                        a, b = normal_pair(key, i, counter[i])
                        xi[i] = a
                        zeta[i] = b
                        counter[i] += 1
                        t_next[i] = t + g * table[k, 5] + f * table[k + 1, 5]
                    gam = g * table[k, 3] + f * table[k + 1, 3]
                    root = g * table[k, 4] + f * table[k + 1, 4]
                    ux += (g * table[k, 1] + f * table[k + 1, 1]) * xi[i]
                    uy = (g * table[k, 2] + f * table[k + 1, 2]) * (-gam * xi[i]
                                                                   + root * zeta[i])
                urx = ux - vx[i]
                ury = uy - vy[i]
                c = c_quad * math.sqrt(urx * urx + ury * ury) + c_lin
                fdx[i] = c * urx
                fdy[i] = c * ury
        # -- 4, per grain: its pairs' forces in pair order, the update, the bounds
        v2sum = 0.0
        v2max = 0.0
        ymin = np.inf
        moved = 0.0
        for i in prange(n):
            if THREADED:
                fx = 0.0
                fy = 0.0
                tq = 0.0
                hit = False
                for k in range(rows.shape[1]):
                    p = rows[i, k] & ~ROLE
                    sign = -1.0 if rows[i, k] & ROLE else 1.0
                    hit = hit or frc[p, 3] > 0.0
                    fx += sign * frc[p, 0]  # zero for a pair apart: adding it is exact
                    fy += sign * frc[p, 1]
                    tq += frc[p, 2]
                if hit:
                    touched[i] = 1
                if collisions is not None:
                    for k in range(rows.shape[1]):
                        starts[i] += fresh[rows[i, k] & ~ROLE]
            else:  # the sums of pass 2, cleared for the next step
                fx = frc[i, 0]
                fy = frc[i, 1]
                tq = frc[i, 2]
                frc[i, 0] = 0.0
                frc[i, 1] = 0.0
                frc[i, 2] = 0.0
            if invm[i] == 0.0:
                continue
            if fluid is not None:
                fx += fdx[i]
                fy += fdy[i]
            if weight is not None:
                fy -= weight
            vx[i] += fx * invm[i] * dt
            vy[i] += fy * invm[i] * dt
            w[i] += tq * invI[i] * dt
            x[i] += vx[i] * dt
            y[i] += vy[i] * dt
            if x[i] >= width:
                x[i] -= width
                img[i] += 1
            elif x[i] < 0.0:
                x[i] += width
                img[i] -= 1
            v2 = vx[i] * vx[i] + vy[i] * vy[i]
            v2sum += v2  # NaN once any grain's is
            v2max = max(v2max, v2)
            ymin = min(ymin, y[i])
            ddx = x[i] + img[i] * width - xr[i]
            ddy = y[i] - yr[i]
            moved = max(moved, ddx * ddx + ddy * ddy)
        status = NAN if not (v2sum == v2sum) else (
            SPEED if v2max > v2_limit else (LEFT if ymin < y_floor else OK))
        if status != OK:
            culprit, value = _motion_culprit(status, y, vx, vy, invm)
            return status, step + 1, culprit, value, False
        if moved > reb2:
            return OK, step + 1, -1, 0.0, True
    return OK, n_steps, -1, 0.0, False


@njit(cache=True)
def work_arrays(pairs, n, threaded):
    """The structures.Work `_steps` works in for one pair list of n grains. Pair index
    npairs is the padding of the threaded grain rows: its overlap and force stay zero."""
    npairs = pairs.i.size
    rows = grain_pairs(pairs.i, pairs.j, npairs if threaded else 0, n, npairs)
    forces = np.zeros((npairs + 1, 4)) if threaded else np.zeros((n, 3))
    return Work(rows, np.empty(npairs), np.empty(npairs), np.empty(npairs),
                np.empty(npairs, np.uint32), forces, np.zeros(npairs + 1, np.uint8))


def _advance(n_steps, t0, grains, pairs, law, friction, cap_n, cap_s, weight, fluid, turb,
             collisions, bounds):
    """Advance n_steps. Returns (status, steps done, culprit grain, value, pairs,
    rebuilds); the pair list is rebuilt between `_steps` calls once some grain has moved
    half the skin, and f_n, f_s of the pairs hold the forces of the last step."""
    n = grains.x.size
    rebuilds = 0
    done = 0
    while True:
        status, ran, culprit, value, rebuild = _steps(
            n_steps - done, t0 + done * law.dt, grains, pairs,
            work_arrays(pairs, n, THREADED), law, friction, cap_n, cap_s, weight, fluid,
            turb, collisions, bounds)
        done += ran
        if not rebuild:
            return status, done, culprit, value, pairs, rebuilds
        pairs = build_pairs(grains.x, grains.y, grains.inv_mass, law.width, law.d + law.skin,
                            pairs)
        for i in range(n):
            grains.x_ref[i] = grains.x[i] + grains.image[i] * law.width
            grains.y_ref[i] = grains.y[i]
        rebuilds += 1
        if done == n_steps:
            return OK, done, -1, 0.0, pairs, rebuilds


def _twin(func, name, **replaced):
    """The same code under another name, with some of its globals replaced (the
    functions it calls, THREADED): Numba's on-disk cache is keyed by the function's
    name, and the serial and parallel builds must not share an entry."""
    twin = types.FunctionType(func.__code__, {**func.__globals__, **replaced}, name,
                              func.__defaults__, func.__closure__)
    twin.__qualname__ = name
    return twin


# error_model="numpy": a division by zero gives inf or NaN instead of raising, which costs
# a test per division; the NaN bound of pass 4 catches what follows from one
steps_parallel = njit(cache=True, parallel=True, error_model="numpy")(
    _twin(_steps, "_steps_parallel", THREADED=True))
_steps = njit(cache=True, error_model="numpy")(_steps)  # the serial build
advance = njit(cache=True)(_advance)
advance_parallel = njit(cache=True)(_twin(_advance, "_advance_parallel",
                                          _steps=steps_parallel, THREADED=True))
