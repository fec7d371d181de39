"""The named structures the kernel takes, one per concern (Numba compiles named tuples
of arrays and scalars in nopython mode, and caches them).

A block a scene switches off (bedload.blocks) is not a structure with empty fields but
None in its place (friction, the caps, the weight, the fluid, the turbulence, the
collision count): Numba prunes the `is None` branches at compile time, so the machine
code that runs the scene does not contain the block.

Legend of the short names left (paper notation where the paper has one):
    i, j         the grains of a pair, i < j; n points from i to j, t = (-n_y, n_x)
    e_n, e_s     the spring forces of a contact (eqs. 7, 9); f_n, f_s its forces (eqs. 5, 6)
    image        how many domain widths a grain has crossed the periodic seam (x unwrapped
                 = x + image width)
    x_ref, y_ref where a grain was at the last pair-list build (rebuild after skin/2)
    fdx, fdy     the fluid force on a grain (eqs. 1, 2)
    xi, zeta     a grain's two standard normals of the turbulence (eq. 16)
"""

from collections import namedtuple

# per grain: position, half-step velocity, spin; inverse mass and inertia (zero for a
# fixed grain: its motion is data, not code); the flags and forces a frame records
Grains = namedtuple("Grains", "x y vx vy omega image inv_mass inv_inertia touched fdx fdy "
                              "x_ref y_ref")
# the pair list with each pair's history: springs, whether it is in contact (`active`: 0
# apart, 1 in contact, 2 in a contact that has reached a spring cap, where the caps are
# counted), the forces of the last step (the contact output), and whether the pair has
# been apart by the collision gap since its last contact (its next contact is an impact)
Pairs = namedtuple("Pairs", "i j e_n e_s active f_n f_s apart")
# where one pair list's step keeps its intermediate values: the unit normal, overlap and
# pair index of each contact, listed by share from the share's first pair (`live`); the
# contact forces (x, y, torque) summed per grain; the shares (kernel.work_arrays) as
# their first grain and first pair (one more entry: the ends); the pairs between two
# shares (`cross`, in pair order), the first of them each share holds as i, those each
# holds as j (`into`, from `into_start`), and their forces and flags of the step
# (kernel.IN_CONTACT and the other flags beside it)
Work = namedtuple("Work", "nx ny overlap live forces grain_start pair_start cross "
                          "cross_first into_start into cross_forces cross_flags")
# the contact law's constants and the geometry it works in; `clip`: the total normal
# force is clipped at zero (contact.normal_rule = "clip")
Law = namedtuple("Law", "d kn eta_n dt width skin clip")
# the tangential spring, dashpot and Coulomb slip (eqs. 9, 10, 12, 13); None with mu = 0
Friction = namedtuple("Friction", "ks eta_s mu")
# the carrier flow (bedload.flow.FlowTable) and the drag law
# 1/2 rho A2 d^2 (C_Dinf |u_r| + 24 nu/d) u_r (eqs. 1, 4) as c_quad |u_r| u_r + c_lin u_r;
# y_lo, inv_dy place the table's rows; y0 is the flow origin; gx the streamwise body force
# on a loose grain (gravity along a slope, N: fluid.drive = "slope"; 0 otherwise and in
# still water)
Fluid = namedtuple("Fluid", "table y_lo inv_dy c_quad c_lin y0 gx")
# two-way coupling (bedload.native.coupling; None in a one-way scene): each grain's fluid
# velocity sampled from the column at the interval's start (in place of the table's
# U_E), its Nezu scale (the local sqrt(R_xz/rho) / u*, multiplying the table's s_u and
# s_v), and the streamwise drag impulse it accumulates over the interval (N s)
Column = namedtuple("Column", "ue scale impulse")
# each grain's draw (xi, zeta), when it renews, its draw counter, and the run's key
# (bedload.native.rng)
Turbulence = namedtuple("Turbulence", "xi zeta t_next counter key")
# the impacts each grain began since the last frame: contacts of pairs that had been
# apart by more than a gap, as the square of the centre distance `reach2` that marks
# it (output.collisions; None where a scene does not count)
Collisions = namedtuple("Collisions", "count reach2")
# The caps are no structure but three arguments side by side, each None where the scene
# has none (Numba prunes a branch on an argument that is None, never on a None field of
# a tuple): cap_n and cap_s, the largest e_n and |e_s| (contact.en_max, es_max), and the
# cap tally, an (n, 5) int64 array, with either cap: per grain i of its pairs, the
# contact steps, the steps a cap held e_n, those it held e_s, the contacts begun and
# those that reached a cap (columns kernel.TALLY). The weight, the submerged weight of a
# grain (eq. 2), is a number, None without gravity.
# the blow-up bounds: deepest overlap (m), squared speed (m2/s2), lowest elevation (m)
Bounds = namedtuple("Bounds", "overlap speed2 floor")
