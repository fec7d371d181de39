"""The time-stepping kernel of the native model.

One call advances the system n_steps with the leapfrog (symplectic Euler) scheme:
forces from positions at t and velocities at t - dt/2, then v += a dt, x += v dt.

Every optional block is an argument that is either a tuple of its parameters or
None. Numba compiles one specialisation per combination of types and prunes the
`is None` branches at compile time, so a block a scene switches off is not in the
machine code that runs it (DESIGN.md 3): no drag in a packing-only scene, no
tangential spring without friction, no cap test without caps, no weight without
gravity. A fixed grain is data, not code: its inverse mass and inertia are zero.

A step has two passes, each free of write conflicts so that it runs on threads:
1. per pair (eqs. 5-13): the contact force on i, kept per pair;
2. per grain: the sum of its pairs' forces (in a fixed order: the result does not
   depend on the thread count), the fluid force (eqs. 1, 2, 4, 14-18), the update.
The same source is compiled twice: `advance` (serial) and `advance_parallel`.

Blow-up (overlap, speed, NaN, a grain below the bed) is detected from what the passes
compute anyway and returned as a status code with the culprit grain.
"""

import math
import types

import numpy as np
from numba import njit, prange

from .neighbours import build_pairs, pair_topology
from .rng import normal_pair

OK, NAN, OVERLAP, SPEED, LEFT, ENERGY = 0, 1, 2, 3, 4, 5
STATUS = {NAN: "a non-finite position or velocity", OVERLAP: "an overlap beyond the bound",
          SPEED: "a speed beyond the bound", LEFT: "a grain below the fixed bed",
          ENERGY: "kinetic energy growing without a source"}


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
def _motion_check(v2, y, v2_limit, y_floor):
    """(status, grain, value) after an update: a NaN, a speed past the bound, a grain
    below the bed; OK otherwise."""
    total = v2.sum()
    if not (total == total):  # a NaN anywhere makes the sum NaN
        for i in range(v2.size):
            if not (v2[i] == v2[i]):
                return NAN, i, v2[i]
    fastest = v2.argmax()
    if v2[fastest] > v2_limit:
        return SPEED, fastest, math.sqrt(v2[fastest])
    lowest = y.argmin()
    if y[lowest] < y_floor:
        return LEFT, lowest, y[lowest]
    return OK, -1, 0.0


def _advance(n_steps, t0, x, y, vx, vy, w, img, invm, invI, touched, fdx, fdy,
             xr, yr, pairs, npairs,
             d, kn, eta_n, dt, width, skin, clip, cap_n,
             friction, cap_s, weight, fluid, turb, limits):
    """Advance n_steps. Returns (status, steps done, culprit grain, value, pairs, npairs,
    rebuilds). pairs = (pi, pj, en, es, act, fn, fs); fn, fs hold the forces of the
    last step (the contact output)."""
    n = x.size
    ov_limit, v2_limit, y_floor = limits
    reb2 = 0.25 * skin * skin
    pi, pj, en, es, act, fno, fso = pairs
    cap = pi.size
    pfx, pfy, ptq, pov = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
    istart, jstart, jorder = pair_topology(pi, pj, npairs, n)
    # unpacked once: unpacking arrays inside a loop costs a refcount per pass
    if fluid is not None:
        table, y_lo, inv_dy, c_quad, c_lin, y0 = fluid
    if turb is not None:
        xi, zeta, t_next, counter, key = turb
    v2 = np.empty(n)
    disp2 = np.empty(n)
    rebuilds = 0
    for step in range(n_steps):
        t = t0 + step * dt
        last = step == n_steps - 1
        # -- pass 1, per pair (eqs. 5-13): the force on i (j gets the opposite) in
        # pfx, pfy; the torque -r f_s both grains get in ptq; the overlap in pov
        for p in prange(npairs):
            i = pi[p]
            j = pj[p]
            dx = x[j] - x[i]
            if dx > 0.5 * width:
                dx -= width
            elif dx < -0.5 * width:
                dx += width
            dy = y[j] - y[i]
            dist2 = dx * dx + dy * dy
            pfx[p] = 0.0
            pfy[p] = 0.0
            ptq[p] = 0.0
            pov[p] = 0.0
            if dist2 >= d * d:
                # surfaces apart: the joint opens and its history is dropped
                act[p] = 0
                en[p] = 0.0
                es[p] = 0.0
                fno[p] = 0.0
                fso[p] = 0.0
                continue
            dist = math.sqrt(dist2)
            nx = dx / dist
            ny = dy / dist
            overlap = d - dist
            pov[p] = overlap
            dvx = vx[i] - vx[j]
            dvy = vy[i] - vy[j]
            vn = dvx * nx + dvy * ny  # rate of approach, d(xi_n)/dt
            if act[p]:
                e_n = en[p] + kn * vn * dt  # eq. 7
            else:
                e_n = kn * overlap  # first detection (DESIGN.md 4.2)
                act[p] = 1
            if cap_n is not None:
                e_n = min(e_n, cap_n)
            if e_n < 0.0:
                # no-tension joint (eq. 11): no force, spring history dropped
                en[p] = 0.0
                es[p] = 0.0
                fno[p] = 0.0
                fso[p] = 0.0
                continue
            en[p] = e_n
            f_n = e_n + eta_n * vn  # eqs. 5, 8
            if clip and f_n < 0.0:
                f_n = 0.0
            f_s = 0.0
            if friction is not None:
                ks, eta_s, mu = friction
                vt = -dvx * ny + dvy * nx + 0.5 * d * (w[i] + w[j])  # sliding rate incl. spin
                e_s = es[p] + ks * vt * dt  # eq. 9
                if cap_s is not None:
                    e_s = max(-cap_s, min(e_s, cap_s))
                if abs(e_s) > mu * e_n:
                    e_s = math.copysign(mu * e_n, e_s)  # Coulomb slip, eqs. 12-13
                    f_s = e_s
                else:
                    f_s = e_s + eta_s * vt  # eqs. 6, 10
                es[p] = e_s
                ptq[p] = -0.5 * d * f_s
            if last:
                fno[p] = f_n
                fso[p] = f_s
            # force on i: -f_n n - f_s t with t = (-n_y, n_x)
            pfx[p] = -f_n * nx + f_s * ny
            pfy[p] = -f_n * ny - f_s * nx
        worst = pov[:npairs].argmax() if npairs else 0
        if npairs and pov[worst] > ov_limit:
            return OVERLAP, step, pi[worst], pov[worst], (pi, pj, en, es, act, fno, fso), \
                npairs, rebuilds
        # -- pass 2, per grain: its pairs' forces in a fixed order, fluid, update
        for i in prange(n):
            fx = 0.0
            fy = 0.0
            tq = 0.0
            hit = False
            for p in range(istart[i], istart[i + 1]):
                fx += pfx[p]
                fy += pfy[p]
                tq += ptq[p]
                hit = hit or pov[p] > 0.0
            for q in range(jstart[i], jstart[i + 1]):
                p = jorder[q]
                fx -= pfx[p]
                fy -= pfy[p]
                tq += ptq[p]
                hit = hit or pov[p] > 0.0
            if hit:
                touched[i] = 1
            if invm[i] == 0.0:
                v2[i] = 0.0
                disp2[i] = 0.0
                continue
            if fluid is not None:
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
                fx += c * urx
                fy += c * ury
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
            v2[i] = vx[i] * vx[i] + vy[i] * vy[i]
            ddx = x[i] + img[i] * width - xr[i]
            ddy = y[i] - yr[i]
            disp2[i] = ddx * ddx + ddy * ddy
        status, culprit, value = _motion_check(v2, y, v2_limit, y_floor)
        if status != OK:
            return status, step + 1, culprit, value, (pi, pj, en, es, act, fno, fso), npairs, \
                rebuilds
        if disp2.max() > reb2:
            pi, pj, en, es, act, fno, fso, npairs = build_pairs(
                x, y, invm, width, d + skin, (pi, pj, en, es, act, fno, fso), npairs)
            if pi.size != pfx.size:
                cap = pi.size
                pfx, pfy, ptq, pov = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
            istart, jstart, jorder = pair_topology(pi, pj, npairs, n)
            for i in range(n):
                xr[i] = x[i] + img[i] * width
                yr[i] = y[i]
            rebuilds += 1
    return OK, n_steps, -1, 0.0, (pi, pj, en, es, act, fno, fso), npairs, rebuilds


def _renamed(func, name):
    """The same code under another name: Numba's on-disk cache is keyed by the function's
    name, and the serial and parallel builds must not share an entry."""
    twin = types.FunctionType(func.__code__, func.__globals__, name, func.__defaults__,
                              func.__closure__)
    twin.__qualname__ = name
    return twin


advance = njit(cache=True)(_advance)
advance_parallel = njit(cache=True, parallel=True)(_renamed(_advance, "_advance_parallel"))
