"""Free-surface detection: number density (11) and the neighbour-asymmetry vector (12)-(13)."""

import warp as wp

from .codes import SURFACE_BY_DENSITY, carries_pressure
from .weight import weight

wp.set_module_options({"enable_backward": False})


@wp.func
def asymmetry(
    i: int,
    x: wp.array(dtype=wp.vec3),
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    re: float,
    weight_kind: int,
    coefficient: float,
) -> float:
    """|F_i| of eq. (12): F_i = D/n0 sum (r_i - r_j)/|r_i - r_j| W, coefficient = D/n0."""
    xi = x[i]
    f = wp.vec3(0.0)
    for m in range(count[i]):
        j = neighbours[m, i]
        r = xi - x[j]
        d = wp.length(r)
        w = weight(d, re, weight_kind)
        if w > 0.0:
            f += r / d * w
    return coefficient * wp.length(f)


@wp.kernel
def free_surface(
    x: wp.array(dtype=wp.vec3),
    kind: wp.array(dtype=wp.int32),
    n: wp.array(dtype=float),
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    re: float,
    weight_kind: int,
    method: int,
    n0: float,
    low: float,
    high: float,
    f_coefficient: float,
    alpha: float,
    surface: wp.array(dtype=wp.int32),
):
    """surface = 1 where P = 0 is imposed. Density method (11): n_i < high*n0. Asymmetry method (13): below
    low*n0 always, above high*n0 never, in between where |F_i| > alpha. Only fluid and wall particles."""
    i = wp.tid()
    s = int(0)
    if carries_pressure(kind[i]):
        ni = n[i]
        if ni < low * n0:
            s = 1
        elif ni < high * n0:
            if method == SURFACE_BY_DENSITY:
                s = 1
            elif asymmetry(i, x, neighbours, count, re, weight_kind, f_coefficient) > alpha:
                s = 1
    surface[i] = s
