"""Constants of the model and of its numerics, each with its unit and source.

Physical constants come from the paper (Gotoh, H. & Sakai, T. (2000), Behavior of
bed-material particles as a granular material in a bed-load transport process, Journal
of Hydroscience and Hydraulic Engineering 18(1), 141-151; equation numbers as printed)
and the works it cites; numerical constants are choices of this implementation,
explained in docs/model.md. Scene defaults (Table 1) live beside their scene keys in
bedload/scene.py, not here.
"""

import math

# -- geometry of a sphere (eqs. 1-2) ------------------------------------------------------
A2 = math.pi / 4.0  # 1: frontal area / d^2 of a sphere (eq. 1)
A3 = math.pi / 6.0  # 1: volume / d^3 of a sphere (eqs. 1, 2)

HEX_LAYER = math.sqrt(3.0) / 2.0  # d: spacing of the layers of a hexagonal packing of
#                                    equal disks (a packed 5-wide periodic bed is one)

# -- the carrier flow ---------------------------------------------------------------------
KAPPA = 0.4  # 1: von Karman constant of the rough-wall log law U = (u*/kappa) ln(30 y/k_s)
KS_OVER_Z0 = 30.0  # 1: the rough-wall log law is zero at y0 = k_s / 30
# Nezu (1977), as used by the paper's eqs. 17-18: s_u/u* = 2.30 exp(-y/h),
# s_v/u* = 1.27 exp(-y/h), gamma = 0.342 (1 - y/h) exp(2y/h)
NEZU_U = 2.30  # 1
NEZU_V = 1.27  # 1
NEZU_GAMMA = 0.342  # 1
FLOW_TABLE_STEP = 1.0 / 200.0  # d: rows of the tabulated flow (bedload.flow.FlowTable)

# -- neighbours ---------------------------------------------------------------------------
SKIN = 0.3  # d: Verlet skin of the pair list (native, YADE, LIGGGHTS); a packed bed has no
#             second neighbour within 1.3 d, and the list is rebuilt after a move of skin/2

# -- blow-up bounds (docs/model.md, "Blow-up detection") ----------------------------------
OVERLAP_LIMIT = 0.1  # d: an overlap deeper than this is a blow-up
SPEED_FLOOR = 1.0  # m/s: the speed bound is SPEED_FACTOR x the largest of this, the start
SPEED_FACTOR = 10.0  # speeds and U(h) + TURBULENT_SIGMAS s_u
TURBULENT_SIGMAS = 5.0  # 1: a grain is carried at most this many s_u past the mean flow
ENERGY_SLACK = 0.05  # 1: where nothing feeds energy in, the mechanical energy may not rise
#                      above its start by more than this fraction of its scale
SETTLED_SPEED = 1e-3  # m/s: a bed has settled (no rearrangement) when no loose grain has
SETTLED_TIME = 0.01  # s    moved faster for this long (EnergyGuard in native/run.py)
SETTLED_SLACK = 1.0  # 1: a settled bed may gain at most this fraction of the kinetic and
#                       spring energy it held when it settled
REST_SPEED = 1e-4  # m/s: a packed bed is at rest when no loose grain moves faster: the
#                    paper bed packed 0.3 s at dt = 1e-6 s ends at 4e-7 to 8e-6 m/s (seeds
#                    1-3), one packed at 1.0x its critical step still vibrates at 2e-4 m/s

# -- scene validation ---------------------------------------------------------------------
MAX_JITTER = 0.25  # d: largest initial displacement; keeps the lattice rows apart
# d: a packed bed written out as bodies overlaps by ~1e-7 d under its own weight, which a
# new contact takes up exactly (e_n = kn overlap); a larger start overlap is a mistake
OVERLAP_TOLERANCE = 1e-4
ROW_GAP = 0.01  # d between the rows of the initial lattice, on top of the jitter margin
# bed.fixed_heights = "random": each fixed grain's centre raised by k d / FIXED_HEIGHT_STEPS,
# k drawn uniformly from 0 .. FIXED_HEIGHT_STEPS - 1, as the bottom of Frey's (2014)
# quasi-2-D flume (6 mm beads glued at random heights from 0 to 11/12 d in steps of d/12)
FIXED_HEIGHT_STEPS = 12

# -- bed preparation by deposition (docs/model.md, "Bed and packing") --------------------
# 1: height of the column the grains are rained from, over the lattice bed's layers d:
# their area fraction there is pi / (4 x this), 0.26, far below the 0.547 at which random
# sequential placement jams, so that every grain finds room in a few draws and falls alone
DEPOSITION_COLUMN = 3.0
# sqrt(d/g): the least packing of a deposition is the fall through its column (at the
# settling velocity, or freely without drag), then this many sqrt(d/g) to come to rest:
# the paper's grains, wet or dry, took up to 21 after the fall (0.47 s; docs/model.md)
DEPOSITION_SETTLE = 25.0
