"""Free-surface detection: number density (11) and the neighbour-asymmetry vector (12)-(13)."""

import warp as wp

from .codes import SURFACE_BY_DENSITY, carries_pressure
from .neighbours import Neighbourhood
from .options import MODULE_OPTIONS
from .weight import Support, weight

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class SurfaceRule:
    """Which particles are free surface: method (codes.SURFACE_METHODS), n0, the bounds low and high (times n0)
    and alpha, the threshold on |F| of eq. (13) (alpha |F|0, in the units of F)."""

    method: int
    n0: float
    low: float
    high: float
    alpha: float


@wp.func
def asymmetry(i: int, nb: Neighbourhood, support: Support) -> float:
    """|F_i| of eq. (12): F_i = D/n0 sum (r_i - r_j)/|r_i - r_j| W, support.coefficient = D/n0."""
    x = nb.x
    xi = x[i]
    f = wp.vec3(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        r = xi - x[j]
        d = wp.length(r)
        w = weight(d, support.re, support.weight_kind)
        if w > 0.0:
            f += r / d * w
    return support.coefficient * wp.length(f)


@wp.kernel
def free_surface(nb: Neighbourhood, n: wp.array(dtype=float), support: Support, rule: SurfaceRule,
                 surface: wp.array(dtype=wp.int32)):
    """surface = 1 where P = 0 is imposed. Density method (11): n_i < high*n0. Asymmetry method (13): below
    low*n0 always, above high*n0 never, in between where |F_i| > alpha. Only fluid and wall particles."""
    i = wp.tid()
    s = int(0)
    if carries_pressure(nb.kind[i]):
        ni = n[i]
        if ni < rule.low * rule.n0:
            s = 1
        elif ni < rule.high * rule.n0:
            if rule.method == SURFACE_BY_DENSITY:
                s = 1
            elif asymmetry(i, nb, support) > rule.alpha:
                s = 1
    surface[i] = s
