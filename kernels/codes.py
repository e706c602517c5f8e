"""The integer codes shared by the kernels and the Python layer, each with its name in the case file: one source
for every code (the Python layer maps a case's strings to codes through the tables here).

Particle kinds are written to every output frame as `kind`."""

import warp as wp

# Particle kinds.
FLUID = wp.constant(0)  # water particle: moves, solves the PPE
WALL = wp.constant(1)  # first wall layers: fixed or prescribed motion, solves the PPE
DUMMY = wp.constant(2)  # outer wall layers: fill the number density, pressure copied from a wall particle
KIND_NAMES = {FLUID: "fluid", WALL: "wall", DUMMY: "dummy"}

# Weight functions (mps.weight).
WEIGHT_NON_SINGULAR = wp.constant(0)  # eq. (4)
WEIGHT_ORIGINAL = wp.constant(1)  # eq. (3)
WEIGHTS = {"non_singular": WEIGHT_NON_SINGULAR, "original": WEIGHT_ORIGINAL}

# Pressure-gradient forms (mps.gradient).
GRADIENT_SYMMETRIC = wp.constant(0)  # eq. (5): (P_j + P_i), conserves momentum
GRADIENT_MINIMUM = wp.constant(1)  # Koshizuka & Oka (1996): (P_j - min P), first-order consistent
GRADIENT_SYMMETRIC_RELATIVE = wp.constant(2)  # (P_j + P_i - 2 min P): eq. (5) relative to the local minimum
GRADIENT_CAPPED = wp.constant(3)  # (P_j - P_i + 2 min(P_i, cap)): eq. (5) where P_i <= cap, its repulsion capped
GRADIENT_DIFFERENCE = wp.constant(4)  # (P_j - P_i): no pairwise repulsion (needs particle shifting)
GRADIENTS = {"symmetric": GRADIENT_SYMMETRIC, "minimum": GRADIENT_MINIMUM,
             "symmetric_relative": GRADIENT_SYMMETRIC_RELATIVE, "capped": GRADIENT_CAPPED,
             "difference": GRADIENT_DIFFERENCE}

# Where the gradient's first-order correction matrix replaces D/n0 (mps.gradient_correction).
CORRECTION_NONE = wp.constant(0)
CORRECTION_SURFACE = wp.constant(1)  # at free-surface particles only
CORRECTION_ALL = wp.constant(2)
CORRECTIONS = {"none": CORRECTION_NONE, "surface": CORRECTION_SURFACE, "all": CORRECTION_ALL}

# Free-surface detection (surface.method).
SURFACE_BY_DENSITY = wp.constant(0)  # eq. (11)
SURFACE_BY_ASYMMETRY = wp.constant(1)  # eqs. (12)-(13)
SURFACE_METHODS = {"density": SURFACE_BY_DENSITY, "asymmetry": SURFACE_BY_ASYMMETRY}

# PPE source terms (ppe.source).
SOURCE_DENSITY = wp.constant(0)  # eq. (9)
SOURCE_MIXED = wp.constant(1)  # eq. (10)
SOURCES = {"density": SOURCE_DENSITY, "mixed": SOURCE_MIXED}


@wp.func
def step_dt(clock: wp.array(dtype=wp.vec3), slot: int) -> float:
    """The step's dt from the clock's upload slots (mps_warp/runtime/upload.py): clock[slot] = (dt, 0, 0) and
    clock[slot + 1] = the frame's gravity at the step's middle."""
    return clock[slot][0]


@wp.func
def carries_pressure(kind: int) -> bool:
    """Fluid and wall particles take part in the pressure Poisson equation."""
    return kind == FLUID or kind == WALL
