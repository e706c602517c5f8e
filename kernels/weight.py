"""MPS weight functions, eqs. (3) and (4) of the paper, and the smooth kernel of the PPE's density term."""

import warp as wp

from .codes import WEIGHT_ORIGINAL
from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


# The original kernel (3) is singular at r = 0; distances are floored at this fraction of re.
ORIGINAL_MIN_DISTANCE = wp.constant(1.0e-3)


@wp.struct
class Support:
    """An operator's support: its radius re [m], the weight function (codes.WEIGHTS) and the operator's coefficient
    (D/n0, 2D/(n0 lambda), ... as the kernel's docstring says; 1 where the kernel takes none)."""

    re: float
    weight_kind: int
    coefficient: float


@wp.func
def weight(r: float, re: float, kind: int) -> float:
    """W(r): eq. (4) `re/(0.85 r + 0.15 re) - 1` (kind 0) or eq. (3) `re/r - 1` (kind 1); zero for r >= re."""
    if r >= re:
        return 0.0
    if kind == WEIGHT_ORIGINAL:
        return re / wp.max(r, ORIGINAL_MIN_DISTANCE * re) - 1.0
    return re / (0.85 * r + 0.15 * re) - 1.0


@wp.func
def wendland(r: float, re: float) -> float:
    """Wendland's C2 kernel (1 - q)^4 (1 + 4 q), q = r / re, unnormalised; zero for r >= re. The PPE's density term
    can measure the water's compression with it (ppe.density_weight = "wendland"): smooth up to re, its sum over
    neighbours barely depends on how they are arranged at a given density, unlike eq. (4)'s (docs/wave_tank.md,
    "The mean level in still water")."""
    q = r / re
    if q >= 1.0:
        return 0.0
    a = 1.0 - q
    return a * a * a * a * (1.0 + 4.0 * q)
