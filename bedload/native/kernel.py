"""The time-stepping kernel of the native model.

One call advances the system n_steps with the leapfrog (symplectic Euler) scheme:
forces from positions at t and velocities at t - dt/2, then v += a dt, x += v dt.

Every optional block is an argument that is either a tuple of its parameters or
None. Numba compiles one specialisation per combination of types and prunes the
`is None` branches at compile time, so a block a scene switches off is not in the
machine code that runs it (DESIGN.md 3): no drag in a packing-only scene, no
tangential spring without friction, no cap test without caps, no weight without
gravity. A fixed grain is data, not code: its inverse mass and inertia are zero.

Blow-up is detected inside the loops the step makes anyway (overlap, speed, NaN,
a grain below the bed) and returned as a status code with the culprit grain.
"""

import math

import numpy as np
from numba import njit

from .neighbours import build_pairs
from .rng import next_normal_pair

OK, NAN, OVERLAP, SPEED, LEFT, ENERGY = 0, 1, 2, 3, 4, 5
STATUS = {NAN: "a non-finite position or velocity", OVERLAP: "an overlap beyond the bound",
          SPEED: "a speed beyond the bound", LEFT: "a grain below the fixed bed",
          ENERGY: "kinetic energy growing without a source"}


@njit(cache=True)
def _flow_row(table, s, nrow):
    """Row index and weight of elevation s (in table steps) for linear interpolation."""
    if s <= 0.0:
        return 0, 0.0
    if s >= nrow - 1.0:
        return nrow - 2, 1.0
    k = int(s)
    return k, s - k


@njit(cache=True)
def advance(n_steps, t0, x, y, vx, vy, w, img, invm, invI, touched, fdx, fdy,
            xr, yr, pairs, npairs,
            d, kn, eta_n, dt, width, skin, clip, cap_n,
            friction, cap_s, weight, fluid, turb, limits):
    """Advance n_steps. Returns (status, steps done, culprit grain, value, pairs, npairs,
    rebuilds). pairs = (pi, pj, en, es, act, fn, fs); fn, fs hold the forces of the
    last step (the contact output)."""
    pi, pj, en, es, act, fno, fso = pairs
    n = x.size
    half = 0.5 * width
    r = 0.5 * d
    d2 = d * d
    ov_limit, v2_limit, y_floor = limits
    reb2 = 0.25 * skin * skin
    fx = np.zeros(n)
    fy = np.zeros(n)
    tq = np.zeros(n)
    rebuilds = 0
    for step in range(n_steps):
        t = t0 + step * dt
        fx[:] = 0.0
        fy[:] = 0.0
        tq[:] = 0.0
        # -- contacts (eqs. 5-13) ------------------------------------------------------
        for p in range(npairs):
            i = pi[p]
            j = pj[p]
            dx = x[j] - x[i]
            if dx > half:
                dx -= width
            elif dx < -half:
                dx += width
            dy = y[j] - y[i]
            dist2 = dx * dx + dy * dy
            if dist2 >= d2:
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
            if overlap > ov_limit:
                return OVERLAP, step, i, overlap, (pi, pj, en, es, act, fno, fso), npairs, rebuilds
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
            touched[i] = 1
            touched[j] = 1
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
                tx = -ny
                ty = nx
                vt = dvx * tx + dvy * ty + r * (w[i] + w[j])  # sliding rate incl. spin
                e_s = es[p] + ks * vt * dt  # eq. 9
                if cap_s is not None:
                    if e_s > cap_s:
                        e_s = cap_s
                    elif e_s < -cap_s:
                        e_s = -cap_s
                if abs(e_s) > mu * e_n:
                    e_s = math.copysign(mu * e_n, e_s)  # Coulomb slip, eqs. 12-13
                    f_s = e_s
                else:
                    f_s = e_s + eta_s * vt  # eqs. 6, 10
                es[p] = e_s
                fx[i] -= f_s * tx
                fy[i] -= f_s * ty
                fx[j] += f_s * tx
                fy[j] += f_s * ty
                tq[i] -= r * f_s
                tq[j] -= r * f_s
            fno[p] = f_n
            fso[p] = f_s
            fx[i] -= f_n * nx
            fy[i] -= f_n * ny
            fx[j] += f_n * nx
            fy[j] += f_n * ny
        # -- fluid forces (eqs. 1, 2, 4, 14-18) ---------------------------------------
        if fluid is not None:
            table, y_lo, inv_dy, c_quad, c_lin, y0 = fluid
            nrow = table.shape[0]
            for i in range(n):
                if invm[i] == 0.0:
                    continue
                k, f = _flow_row(table, (y[i] - y0 - y_lo) * inv_dy, nrow)
                g = 1.0 - f
                ux = g * table[k, 0] + f * table[k + 1, 0]
                uy = 0.0
                if turb is not None:
                    xi, zeta, t_next, state = turb
                    if t >= t_next[i]:
                        a, b = next_normal_pair(state)
                        xi[i] = a
                        zeta[i] = b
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
                fx[i] += c * urx
                fy[i] += c * ury
        # -- integrate ----------------------------------------------------------------
        disp2 = 0.0
        for i in range(n):
            if weight is not None:
                fy[i] -= weight
            vx[i] += fx[i] * invm[i] * dt
            vy[i] += fy[i] * invm[i] * dt
            w[i] += tq[i] * invI[i] * dt
            x[i] += vx[i] * dt
            y[i] += vy[i] * dt
            if x[i] >= width:
                x[i] -= width
                img[i] += 1
            elif x[i] < 0.0:
                x[i] += width
                img[i] -= 1
            v2 = vx[i] * vx[i] + vy[i] * vy[i]
            if not (v2 <= v2_limit):  # also catches NaN
                code = SPEED if v2 == v2 else NAN
                return code, step + 1, i, math.sqrt(v2), (pi, pj, en, es, act, fno, fso), npairs, rebuilds
            if y[i] < y_floor:
                return LEFT, step + 1, i, y[i], (pi, pj, en, es, act, fno, fso), npairs, rebuilds
            ddx = x[i] + img[i] * width - xr[i]
            ddy = y[i] - yr[i]
            disp2 = max(disp2, ddx * ddx + ddy * ddy)
        if disp2 > reb2:
            pi, pj, en, es, act, fno, fso, npairs = build_pairs(
                x, y, invm, width, d + skin, (pi, pj, en, es, act, fno, fso), npairs)
            for i in range(n):
                xr[i] = x[i] + img[i] * width
                yr[i] = y[i]
            rebuilds += 1
    return OK, n_steps, -1, 0.0, (pi, pj, en, es, act, fno, fso), npairs, rebuilds
