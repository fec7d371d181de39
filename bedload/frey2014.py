"""The scene family of Frey's (2014) quasi-2-D flume runs: glass beads in a channel one
grain wide on a steep slope, whose depth profiles the measured data hold (docs/measured.md,
"The scenes").

    Frey, P. (2014). Particle velocity and concentration profiles in bedload experiments
    on a steep slope. Earth Surface Processes and Landforms 39(5), 646-655;
    Maurin, R., Chauchat, J., Chareyre, B. & Frey, P. (2015). A minimal coupled
    fluid-discrete element model for bedload transport. Physics of Fluids 27, 113302.

A run of the family is given by its two measured inputs alone, the flow height above the
channel bottom and the bed thickness (grains per diameter of flume length); everything
else is the experiment's (the beads, the water, the slope, the channel) or follows from a
stated physical argument, fixed before any comparison with the data (`REASONS`). The
shipped frey2014_exp6.toml and frey2014_exp14.toml are this module's `toml(...)` of the
two runs (a test keeps them equal).
"""

from __future__ import annotations

import math

from .scene import TWO_WAY_KEYS, Scene

# -- the experiment (Frey 2014; Maurin et al. 2015, their Table 1) ------------------------
D = 0.006  # m: glass beads
DENSITY = 2500.0  # kg/m3
RESTITUTION = 0.5  # normal restitution of a bead-bead impact in water
FRICTION = 0.4  # bead-bead friction coefficient
CHANNEL = 0.0065  # m: the distance between the glass side walls
SLOPE_ANGLE = 0.1  # rad: the flume's inclination
WATER_DENSITY, WATER_VISCOSITY = 1000.0, 1.0e-6  # kg/m3, m2/s
PHI_BED = 0.51  # the beds' random close packing in the channel (Maurin et al. 2015)
RUNS = {  # the run: (flow height above the channel bottom (m), bed thickness (d))
    "frey2014_exp6": (0.053, 7.08),
    "frey2014_exp14": (0.057, 7.37),
}

# -- choices of the model, each with its argument ------------------------------------------
RIGID = 1.0e4  # kn / (P d): Roux & Combe's (2002) rigid-grain limit, as Maurin et al.
COLUMNS = 40  # d: the periodic length (docs/measured.md, "The periodic length")
DT = 1.0e-5  # s: a quarter of the check's limit (the bed's lattice mode, 4.0e-5 s)
DURATION = 20.0  # s of flow
COUPLING = 1.0e-3  # s between the column's steps
# the same run with the paper's one-way log law (bedload.flow) driven by the slope, in place
# of the column: the column's own keys back at their defaults (a one-way scene refuses
# them), the channel width then Frey's in the comparison (bedload.analysis.measured)
ONE_WAY_KEYS = {"fluid.coupling": "one-way",
                **{k: getattr(Scene().fluid, k.split(".")[1]) for k in TWO_WAY_KEYS}}
REASONS = {
    "particles.inertia": "the beads are spheres",
    "contact.kn": f"the rigid-grain limit kn = {RIGID:g} P d (Roux & Combe 2002, as Maurin "
                  "et al. 2015), P the bed's static pressure at its base, (sigma - rho) "
                  f"phi g cos(slope) thickness d with phi = {PHI_BED}",
    "contact.ks": "kn / 4, the paper's ratio (Table 1: 9.45e6 / 2.36e6)",
    "contact.eta_n": f"e = {RESTITUTION} of a bead pair with the paper's dashpot, "
                     "eta_n = 2 zeta sqrt(m* kn), zeta = -ln e / sqrt(pi^2 + ln^2 e), m* the "
                     "pair's reduced mass with added mass",
    "contact.eta_s": "eta_n / 2, the paper's ratio (Table 1: 0.2 / 0.4)",
    "contact.en_max": "no cap: the caps are the paper's numerical device for its soft "
                      "springs; a rigid bead has none",
    "fluid.channel_width": "the flume's side walls: the slab the solid fraction is taken "
                           "over, and their friction on the water",
    "fluid.slope": f"sin of the flume's {SLOPE_ANGLE} rad (the code tilts gravity by its "
                   "arcsine: along the flow on grains and water, cos across the bed)",
    "fluid.depth": "the measured flow height, from the fixed beads' centre plane",
    "fluid.cell_size": "d / 20, the finest the column's range allows (the flow is 2 d deep "
                       "over the bed)",
    "fluid.coupling_interval": f"{COUPLING:g} s: a bead moves 0.05 d in it at the flow's "
                               "speed; Maurin et al. step their column every 1e-2 s",
    "bed.fixed_heights": "the flume's bottom: beads at random heights, 0 to 11/12 d",
    "bed.columns": "the periodic length in d, measured (docs/measured.md)",
    "bed.grains": "the bed thickness times the periodic length",
    "time.dt": "a quarter of the stability check's limit (the bed's lattice mode), a "
               "thirtieth of a bead pair's contact",
}


def static_pressure(thickness: float) -> float:
    """The bed's weight per unit area at its base (Pa): the submerged beads of a bed
    `thickness` grains per d of length, packed at PHI_BED, across the slope."""
    g_n = 9.81 * math.cos(SLOPE_ANGLE)
    return (DENSITY - WATER_DENSITY) * PHI_BED * thickness * D * g_n


def normal_stiffness(thickness: float) -> float:
    """kn of the rigid-grain limit for a bed of `thickness` (N/m)."""
    return RIGID * static_pressure(thickness) * D


def pair_damping(kn: float, mass: float) -> float:
    """eta_n of the paper's linear dashpot for a pair of beads of `mass` each that
    rebound with RESTITUTION: e = exp(-zeta pi / sqrt(1 - zeta^2)) (the inverse of
    bedload.stability.restitution's "paper" rule)."""
    m_star = 0.5 * mass
    log_e = math.log(RESTITUTION)
    zeta = -log_e / math.sqrt(math.pi ** 2 + log_e ** 2)
    return 2.0 * zeta * math.sqrt(m_star * kn)


def length_keys(thickness: float, columns: int) -> dict:
    """The keys of a run of the family at another periodic length, its bed as thick."""
    grains = round(thickness * columns)
    return {"bed.columns": columns, "bed.layers": math.ceil(grains / columns),
            "bed.grains": grains}


def scene(flow_height: float, thickness: float, seed: int = 1) -> Scene:
    """The flume run with the flow `flow_height` (m) above the channel bottom over a bed
    `thickness` grains per diameter of length (module docstring)."""
    base = Scene().replace(**{
        "particles.diameter": D, "particles.density": DENSITY,
        "particles.inertia": "sphere",
        "fluid.density": WATER_DENSITY, "fluid.viscosity": WATER_VISCOSITY})
    kn = normal_stiffness(thickness)
    eta_n = pair_damping(kn, base.mass)
    bed = Scene().replace(**{
        "particles.diameter": D, "particles.density": DENSITY, "particles.inertia": "sphere",
        "bed.preparation": "deposition", "bed.fixed_heights": "random",
        **length_keys(thickness, COLUMNS),
        "contact.kn": kn, "contact.ks": kn / 4.0, "contact.eta_n": eta_n,
        "contact.eta_s": eta_n / 2.0, "contact.mu": FRICTION,
        "contact.en_max": math.inf, "contact.es_max": math.inf,
        "fluid.density": WATER_DENSITY, "fluid.viscosity": WATER_VISCOSITY,
        "fluid.coupling": "two-way", "fluid.drive": "slope",
        "fluid.slope": math.sin(SLOPE_ANGLE), "fluid.depth": flow_height,
        "fluid.depth_from": "bottom", "fluid.channel_width": CHANNEL,
        "fluid.cell_size": 0.05, "fluid.coupling_interval": COUPLING,
        "time.dt": DT, "time.packing": 60.0,
        "time.duration": DURATION, "output.every": 0.01, "run.seed": seed})
    # the deposition's least packing (bedload check), to the tenth of a second above
    return bed.replace(**{"time.packing": math.ceil(bed.deposition_packing * 10) / 10})


def toml(name: str) -> str:
    """The shipped scene file of run `name` (RUNS): its keys, with the source and the
    reason of each value in comments."""
    height, thickness = RUNS[name]
    lines = [f"# Frey (2014), run {name.split('_')[1].upper()}: flow {height * 100:g} cm above "
             f"the channel bottom over a bed of {thickness:g} grains per d of length.",
             "# Written by bedload.frey2014.toml (Frey 2014, ESPL 39:646; Maurin et al. "
             "2015, Phys. Fluids 27:113302);",
             "# the reasons for each value, fixed before any comparison with the data:"]
    lines += [f"#   {key}: {why}" for key, why in REASONS.items()]
    return "\n".join(lines) + "\n" + scene(height, thickness).to_toml()
