"""The time-stepping kernel of the native model.

One call advances the system n_steps with the leapfrog (symplectic Euler) scheme:
forces from positions at t and velocities at t - dt/2, then v += a dt, x += v dt.

The arguments are the named structures of bedload.native.structures. Every optional
block is an argument that is either its structure (or value) or None. Numba compiles one specialisation per combination of types and prunes the
`is None` branches at compile time, so a block a scene switches off is not in the
machine code that runs it: no drag in a packing-only scene, no
tangential spring without friction, no cap test without caps, no weight without
gravity, no fluid column in a one-way scene (`column`: two-way coupling, whose grains
take the column's sampled velocity in place of the flow table's U_e and add their drag
impulse up for it; bedload.native.coupling). A fixed grain is data, not code: its
inverse mass and inertia are zero.

A step is four loops:
1. per pair: the separation (normal, overlap);
2. per pair in contact (eqs. 5-13): the contact force, added to both grains;
3. per grain: the fluid force (eqs. 1, 2, 4, 14-18);
4. per grain: the sum of its forces, the update, the blow-up bounds as reductions.
Passes 1 and 2 run per share, a run of consecutive grains and their pairs (work_arrays), one
share per thread, so no two threads add to one grain. A pair between two shares is
worked first, its force kept; each share then adds it where a serial pass over all
pairs would (pairs come in increasing i: those from earlier shares before the share's
own), so every grain's sum is the serial one to the bit on any number of threads.
Short loops are deliberate: one loop doing all of it keeps too many values live and
its chain of dependent operations (square root, division, springs, slip) leaves the
processor idle; split, each loop overlaps its iterations (docs/model.md, "Speed").
A pair list stays fixed between rebuilds, so `_steps` runs until a rebuild is due and
`advance` rebuilds between its calls: an array reassigned inside the stepping loop
would cost an atomic reference count per step.
The same source is compiled twice: `advance` (serial) and `advance_parallel`.

Where the scene has caps, every contact step is counted in the cap tally (how often each
cap holds its spring, and how many contacts ever reach one): the impacts where the caps
act last about 1e-5 s, far shorter than any frame interval, so only the kernel sees them.

Blow-up (overlap, speed, NaN, a grain below the bed) is detected from what the passes
compute anyway and returned as a status code with the culprit grain.
"""

import math

import numpy as np
from numba import prange

from ..flow import GAMMA, RENEWAL, ROOT_1MG2, SU_PHI, SV_PHI, U_E
from .jit import inline, kernel, stepping, stepping_parallel, twin
from .neighbours import build_pairs
from .rng import normal_pair
from .structures import Work


OK, NAN, OVERLAP, SPEED, LEFT, ENERGY = 0, 1, 2, 3, 4, 5
# a contact step's flags (Work.cross_flags): in contact, an impact begins; and where the
# caps are counted: the cap held e_n, held e_s, the contact begins, it reaches a cap for
# the first time
IN_CONTACT, IMPACT, HELD_N, HELD_S, STARTED, REACHED = 1, 2, 4, 8, 16, 32
# the columns of the cap tally (per grain i of its pairs; structures.py), by name
TALLY = ("contact_steps", "held_n_steps", "held_s_steps", "contacts", "contacts_capped")
CONTACT_STEPS, HELD_N_STEPS, HELD_S_STEPS, CONTACTS, CONTACTS_CAPPED = range(len(TALLY))
# Indices are unsigned in the stepping loops: a signed index costs a wrap-around test
# (a negative index counts from the end) at every array access. Unsigned arithmetic
# needs unsigned constants: Numba turns uint64 + int64 into a float.
ZERO, ONE = np.uint64(0), np.uint64(1)
CROSSING = np.uint32(1 << 31)  # a `live` entry that is a pair to a later share
STATUS = {NAN: "a non-finite position or velocity", OVERLAP: "an overlap beyond the bound",
          SPEED: "a speed beyond the bound", LEFT: "a grain below the fixed bed",
          ENERGY: "mechanical energy growing without a source"}


@kernel
def _flow_row(s, nrow):
    """Row index and weight of elevation s (in table steps) for linear interpolation."""
    if s <= 0.0:
        return 0, 0.0
    if s >= nrow - 1.0:
        return nrow - 2, 1.0
    k = int(s)
    return k, s - k


@kernel
def _contact_law(overlap, nx, ny, dvx, dvy, w_sum, e_n, e_s, active, law, friction, cap_n,
                 cap_s):
    """Springs and forces of a pair in contact (eqs. 5-13): (e_n, e_s, f_n, f_s, held).
    dv = v_i - v_j; e_n, e_s are the springs of the last step; `held` has HELD_N, HELD_S
    where a cap holds a spring. A joint that would pull (e_n < 0, eq. 11) gives no force
    and drops its history: all zero."""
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
    held = 0
    if cap_n is not None:
        held = HELD_N if e_n > cap_n else 0
        e_n = min(e_n, cap_n)
    if e_n < 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0
    f_n = e_n + law.eta_n * vn  # eqs. 5, 8
    if law.clip and f_n < 0.0:
        f_n = 0.0
    f_s = 0.0
    if friction is not None:
        vt = -dvx * ny + dvy * nx + 0.5 * law.d * w_sum  # sliding rate incl. spin
        e_s = e_s + friction.ks * vt * t_in  # eq. 9
        if cap_s is not None:
            held |= HELD_S if abs(e_s) > cap_s else 0
            e_s = max(-cap_s, min(e_s, cap_s))
        limit = friction.mu * e_n
        slid = max(-limit, min(e_s, limit))  # Coulomb slip, eqs. 12-13
        # a select, not a branch: whether a grain slips is as good as random
        f_s = slid if slid != e_s else e_s + friction.eta_s * vt  # eqs. 6, 10
        e_s = slid
    return e_n, e_s, f_n, f_s, held


@kernel
def _overlap_culprit(x, y, pi, pj, m, width, d):
    """The grain of the deepest overlap and its depth (searched once the bound is past)."""
    dx = x[pj[:m]] - x[pi[:m]]
    dx -= width * np.round(dx / width)
    overlap = d - np.sqrt(dx * dx + (y[pj[:m]] - y[pi[:m]]) ** 2)
    p = overlap.argmax()
    return pi[p], overlap[p]


@kernel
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


@inline
def _separation(x, y, i, j, width):
    """dx, dy from i to j (minimum image across the seam) and the squared distance."""
    dx = x[j] - x[i]
    if dx > 0.5 * width:
        dx -= width
    elif dx < -0.5 * width:
        dx += width
    dy = y[j] - y[i]
    return dx, dy, dx * dx + dy * dy


@inline
def _apart(p, dist2, collisions, apart, act, en, es):
    """A listed pair whose surfaces are apart: the joint opens and its history is
    dropped; past the collision gap, its next contact is an impact."""
    if collisions is not None and dist2 > collisions.reach2:
        apart[p] = 1
    if act[p]:
        act[p] = 0
        en[p] = 0.0
        es[p] = 0.0


@kernel
def _contact(overlap, nx, ny, dvx, dvy, w_sum, e_n, e_s, active, was_apart, law, friction,
             cap_n, cap_s):
    """The contact law of a pair in contact (_contact_law: e_n, e_s, f_n, f_s), then the
    force (fx, fy) on i (j gets the opposite), the torque -r f_s both grains get,
    whether an impact begins (the pair had been apart by the collision gap), and the
    caps' flags. Scalars in and out, the caller keeping the pair's history: a helper
    given the pair arrays made the serial step far slower (docs/model.md, "Speed")."""
    e_n, e_s, f_n, f_s, held = _contact_law(overlap, nx, ny, dvx, dvy, w_sum, e_n, e_s,
                                            active, law, friction, cap_n, cap_s)
    # -f_n n - f_s t with t = (-n_y, n_x)
    return (e_n, e_s, f_n, f_s, -f_n * nx + f_s * ny, -f_n * ny - f_s * nx,
            -0.5 * law.d * f_s, active == 0 and was_apart != 0, held)


@inline
def _cap_flags(active, held):
    """The pair's `active` after a contact step and the step's flags for the tally: a
    pair whose contact has reached a cap is active = 2 until the contact ends, so each
    contact counts once among those that reach one."""
    flags = held | (STARTED if active == 0 else 0)
    if held != 0 and active != 2:
        flags |= REACHED
    return (2 if held != 0 or active == 2 else 1), flags


@inline
def _count(tally, i, flags):
    """A contact step of grain i's pair in the cap tally (columns TALLY)."""
    tally[i, CONTACT_STEPS] += 1
    tally[i, HELD_N_STEPS] += (flags & HELD_N) != 0
    tally[i, HELD_S_STEPS] += (flags & HELD_S) != 0
    tally[i, CONTACTS] += (flags & STARTED) != 0
    tally[i, CONTACTS_CAPPED] += (flags & REACHED) != 0


def _steps(n_steps, t0, grains, pairs, work, law, friction, cap_n, cap_s, tally, weight, fluid,
           turb, collisions, bounds, column):
    """Advance up to n_steps with one pair list. Returns (status, steps done, culprit,
    value, rebuild due). `work` (structures.Work) holds the shares the pair list is cut
    into (one in the serial build) and the pairs between them.

    Legend of the arrays, by the local names the loops use (structures.py):
        x, y, vx, vy, w        grains.x, y, vx, vy, omega: position, half-step velocity, spin
        img, xr, yr            grains.image, x_ref, y_ref: seam crossings, the last build's
                               position
        invm, invI             grains.inv_mass, inv_inertia (zero: a fixed grain)
        touched, fdx, fdy      grains.touched, fdx, fdy: what a frame records
        pi, pj                 pairs.i, j, read as unsigned
        en, es, act, apart     pairs.e_n, e_s, active, apart: each pair's history
        fno, fso               pairs.f_n, f_s: the forces of the step that ends the call
        gnx, gny, gov, live    work.nx, ny, overlap, live: a share's contacts of the step
        frc                    work.forces: each grain's contact force (x, y, torque)
        g_start, p_start       work.grain_start, pair_start: each share's first grain, pair
        cross, cross_first     work.cross, cross_first: the pairs between two shares
        into_start, into       work.into_start, into: those whose j each share holds
        xf, xflag              work.cross_forces (x, y, torque on i), cross_flags
        starts                 collisions.count: the impacts each grain began
        tally                  the cap tally (columns TALLY)
        deepest_of             each share's deepest overlap of the step
        flow                   fluid.table: the flow table (columns bedload.flow.U_E, ...)
        xi, zeta, t_next,      turb.xi, zeta, t_next, counter: each grain's draw (eq. 16),
        counter                when it renews, how many it has drawn
        c_ue, c_scale, c_imp   column.ue, scale, impulse: two-way coupling (coupling.py)
    """
    # locals, not attributes, in the loops: names the parallel loops capture once
    x, y, vx, vy, w = grains.x, grains.y, grains.vx, grains.vy, grains.omega
    img, invm, invI = grains.image, grains.inv_mass, grains.inv_inertia
    touched, fdx, fdy, xr, yr = grains.touched, grains.fdx, grains.fdy, grains.x_ref, grains.y_ref
    # unsigned pair indices: see ZERO, ONE
    pi, pj = pairs.i.view(np.uint32), pairs.j.view(np.uint32)
    en, es, act, fno, fso = pairs.e_n, pairs.e_s, pairs.active, pairs.f_n, pairs.f_s
    apart = pairs.apart
    gnx, gny, gov, live, frc = work.nx, work.ny, work.overlap, work.live, work.forces
    g_start, p_start, cross, cross_first = work.grain_start, work.pair_start, work.cross, \
        work.cross_first
    into_start, into, xf, xflag = work.into_start, work.into, work.cross_forces, \
        work.cross_flags
    if collisions is not None:
        starts = collisions.count
    d, dt, width = law.d, law.dt, law.width
    reb2 = 0.25 * law.skin * law.skin
    ov_limit, v2_limit, y_floor = bounds.overlap, bounds.speed2, bounds.floor
    m = np.uint64(pi.size)
    n = np.uint64(x.size)
    nshares = np.uint64(g_start.size - 1)
    ncross = np.uint64(cross.size)
    deepest_of = np.zeros(nshares)  # each share's deepest overlap (a reduction by hand:
    # Numba's parallel reductions cannot follow a value out of an inner loop)
    if fluid is not None:
        flow, y_lo, inv_dy, y0 = fluid.table, fluid.y_lo, fluid.inv_dy, fluid.y0
        c_quad, c_lin, f_gx = fluid.c_quad, fluid.c_lin, fluid.gx
    if turb is not None:
        xi, zeta, t_next, counter, key = turb.xi, turb.zeta, turb.t_next, turb.counter, turb.key
    if column is not None:
        c_ue, c_scale, c_imp = column.ue, column.scale, column.impulse
    for step in range(n_steps):
        t = t0 + step * dt
        last = step == n_steps - 1
        # -- 1-2 of the pairs between two shares (none serially): each one's force kept
        # for the shares of its grains to add in their pair order
        worst = 0.0
        for k in prange(ncross):
            p = cross[k]
            i = pi[p]
            j = pj[p]
            if last:
                fno[p] = 0.0
                fso[p] = 0.0
            dx, dy, dist2 = _separation(x, y, i, j, width)
            flag = 0
            if dist2 < d * d:
                dist = math.sqrt(dist2)
                inv = 1.0 / dist
                overlap = d - dist
                worst = max(worst, overlap)
                e_n, e_s, f_n, f_s, xf[k, 0], xf[k, 1], xf[k, 2], impact, held = _contact(
                    overlap, dx * inv, dy * inv, vx[i] - vx[j], vy[i] - vy[j], w[i] + w[j],
                    en[p], es[p], act[p], apart[p], law, friction, cap_n, cap_s)
                flag = IN_CONTACT
                now = 1
                if tally is not None:  # counted by the share of i (pass 2)
                    now, flags = _cap_flags(act[p], held)
                    flag |= flags
                act[p], en[p], es[p] = now, e_n, e_s  # the pair's history
                if last:
                    fno[p], fso[p] = f_n, f_s
                if collisions is not None:
                    apart[p] = 0
                    if impact:
                        flag |= IMPACT
            else:
                _apart(p, dist2, collisions, apart, act, en, es)
            xflag[k] = flag
        # -- each share, one per thread: its grains' sums in the order of a serial pass
        # over all pairs (pair order): first the pairs from earlier shares, then its own
        for b in prange(nshares):
            g_end = g_start[b + ONE]
            lo = np.uint64(p_start[b])
            hi = np.uint64(p_start[b + ONE])
            # 1, per pair: normal and overlap; the contacts listed in order in `live`
            # (a pair to a later share by its index in `cross`, marked CROSSING)
            nlive = lo
            k = np.uint64(cross_first[b])
            for p in range(lo, hi):
                j = pj[p]
                if j >= g_end:
                    if xflag[k]:
                        live[nlive] = np.uint32(k) | CROSSING
                        nlive += ONE
                    k += ONE
                    continue
                if last:
                    fno[p] = 0.0
                    fso[p] = 0.0
                dx, dy, dist2 = _separation(x, y, pi[p], j, width)
                if dist2 < d * d:
                    dist = math.sqrt(dist2)
                    inv = 1.0 / dist
                    gnx[nlive] = dx * inv
                    gny[nlive] = dy * inv
                    gov[nlive] = d - dist
                    live[nlive] = p
                    nlive += ONE
                else:
                    _apart(p, dist2, collisions, apart, act, en, es)
            # 2, per contact: the forces added to both grains at once
            for c in range(into_start[b], into_start[b + ONE]):
                k = into[c]
                if xflag[k]:
                    j = pj[cross[k]]
                    frc[j, 0] -= xf[k, 0]
                    frc[j, 1] -= xf[k, 1]
                    frc[j, 2] += xf[k, 2]
                    touched[j] = 1
                    if collisions is not None and xflag[k] & IMPACT:
                        starts[j] += 1
            deepest = 0.0
            for q in range(lo, nlive):
                e = live[q]
                if e & CROSSING:
                    k = e & ~CROSSING
                    i = pi[cross[k]]
                    frc[i, 0] += xf[k, 0]
                    frc[i, 1] += xf[k, 1]
                    frc[i, 2] += xf[k, 2]
                    touched[i] = 1
                    if collisions is not None and xflag[k] & IMPACT:
                        starts[i] += 1
                    if tally is not None:
                        _count(tally, i, xflag[k])
                    continue
                i = pi[e]
                j = pj[e]
                overlap = gov[q]
                deepest = max(deepest, overlap)
                e_n, e_s, f_n, f_s, fxp, fyp, tqp, impact, held = _contact(
                    overlap, gnx[q], gny[q], vx[i] - vx[j], vy[i] - vy[j], w[i] + w[j],
                    en[e], es[e], act[e], apart[e], law, friction, cap_n, cap_s)
                now = 1
                if tally is not None:
                    now, flags = _cap_flags(act[e], held)
                    _count(tally, i, flags)
                act[e], en[e], es[e] = now, e_n, e_s  # the pair's history
                if last:
                    fno[e], fso[e] = f_n, f_s
                frc[i, 0] += fxp
                frc[i, 1] += fyp
                frc[i, 2] += tqp
                frc[j, 0] -= fxp
                frc[j, 1] -= fyp
                frc[j, 2] += tqp
                touched[i] = 1
                touched[j] = 1
                if collisions is not None:
                    apart[e] = 0
                    if impact:
                        starts[i] += 1
                        starts[j] += 1
            deepest_of[b] = deepest
        worst = max(worst, deepest_of.max())
        if worst > ov_limit:
            culprit, value = _overlap_culprit(x, y, pi, pj, m, width, d)
            return OVERLAP, step, culprit, value, False
        # -- 3, per grain: the fluid force, kept as output (fdx, fdy)
        if fluid is not None:
            for i in prange(n):
                if invm[i] == 0.0:
                    continue
                k, f = _flow_row((y[i] - y0 - y_lo) * inv_dy, flow.shape[0])
                g = 1.0 - f
                if column is not None:
                    ux = c_ue[i]  # the column's, sampled at the interval's start
                else:
                    ux = g * flow[k, U_E] + f * flow[k + 1, U_E]
                uy = 0.0
                if turb is not None:
                    if t >= t_next[i]:
                        a, b = normal_pair(key, i, counter[i])
                        xi[i] = a
                        zeta[i] = b
                        counter[i] += 1
                        t_next[i] = t + g * flow[k, RENEWAL] + f * flow[k + 1, RENEWAL]
                    gam = g * flow[k, GAMMA] + f * flow[k + 1, GAMMA]
                    root = g * flow[k, ROOT_1MG2] + f * flow[k + 1, ROOT_1MG2]
                    su = g * flow[k, SU_PHI] + f * flow[k + 1, SU_PHI]
                    sv = g * flow[k, SV_PHI] + f * flow[k + 1, SV_PHI]
                    if column is not None:  # the local friction velocity's scale
                        su *= c_scale[i]
                        sv *= c_scale[i]
                    ux += su * xi[i]
                    uy = sv * (-gam * xi[i] + root * zeta[i])
                urx = ux - vx[i]
                ury = uy - vy[i]
                c = c_quad * math.sqrt(urx * urx + ury * ury) + c_lin
                fdx[i] = c * urx
                fdy[i] = c * ury
                if column is not None:
                    c_imp[i] += fdx[i] * dt
        # -- 4, per grain: the sums of pass 2 (cleared for the next step), the update,
        # the bounds
        v2sum = 0.0
        v2max = 0.0
        ymin = np.inf
        moved = 0.0
        for i in prange(n):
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
                fx += f_gx  # its own addition: the drag rounds as without the slope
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


@kernel
def work_arrays(pairs, n, shares):
    """The structures.Work `_steps` works in for one pair list of n grains, cut into
    `shares` shares of consecutive grains with about as many pairs each (the list holds
    its pairs in increasing i, so a share's pairs are consecutive too)."""
    pi, pj = pairs.i, pairs.j
    m = pi.size
    shares = max(1, shares)
    g_start = np.empty(shares + 1, np.uint64)
    p_start = np.empty(shares + 1, np.uint64)
    g_start[0] = 0
    p_start[0] = 0
    for b in range(1, shares):
        at = (b * m) // shares
        g_start[b] = pi[at] if at < m else n
        p_start[b] = np.searchsorted(pi, g_start[b])
    g_start[shares] = n
    p_start[shares] = m
    share_of = np.empty(n, np.int64)
    for b in range(shares):
        share_of[g_start[b]:g_start[b + 1]] = b
    # the pairs to a later share, in pair order; for each share, the first of its own
    # and (`into`, from `into_start`) those whose j it holds
    ncross = 0
    for p in range(m):
        ncross += share_of[pj[p]] != share_of[pi[p]]
    cross = np.empty(ncross, np.uint32)
    into_start = np.zeros(shares + 1, np.uint64)
    k = 0
    for p in range(m):
        if share_of[pj[p]] != share_of[pi[p]]:
            cross[k] = p
            into_start[share_of[pj[p]] + 1] += 1
            k += 1
    cross_first = np.empty(shares, np.uint64)
    for b in range(shares):
        cross_first[b] = np.searchsorted(cross, p_start[b])
        into_start[b + 1] += into_start[b]
    into = np.empty(ncross, np.uint64)
    fill = into_start[:-1].copy()
    for k in range(ncross):
        b = share_of[pj[cross[k]]]
        into[fill[b]] = k
        fill[b] += 1
    return Work(np.empty(m), np.empty(m), np.empty(m), np.empty(m, np.uint32),
                np.zeros((n, 3)), g_start, p_start, cross, cross_first, into_start, into,
                np.zeros((ncross, 3)), np.zeros(ncross, np.uint8))


def _advance(n_steps, t0, grains, pairs, law, friction, cap_n, cap_s, tally, weight, fluid,
             turb, collisions, bounds, shares, column=None):
    """Advance n_steps. Returns (status, steps done, culprit grain, value, pairs,
    rebuilds); the pair list is rebuilt between `_steps` calls once some grain has moved
    half the skin, and f_n, f_s of the pairs hold the forces of the last step. `shares`:
    how many shares passes 1 and 2 are cut into (one per thread). `column`: the two-way
    coupling's structures.Column, None (or left out) in a one-way scene."""
    n = grains.x.size
    rebuilds = 0
    done = 0
    while True:
        status, ran, culprit, value, rebuild = _steps(
            n_steps - done, t0 + done * law.dt, grains, pairs,
            work_arrays(pairs, n, shares), law, friction,
            cap_n, cap_s, tally, weight, fluid, turb, collisions, bounds, column)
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


steps_parallel = stepping_parallel(twin(_steps, "_steps_parallel"))
_steps = stepping(_steps)  # the serial build
advance = kernel(_advance)
advance_parallel = kernel(twin(_advance, "_advance_parallel", _steps=steps_parallel))
