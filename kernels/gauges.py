"""Wave gauges: the top of the water column at given x, from the fluid particles near x."""

import warp as wp

from .codes import FLUID
from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


@wp.kernel
def water_top(
    x: wp.array(dtype=wp.vec3),
    kind: wp.array(dtype=wp.int32),
    n: wp.array(dtype=float),
    min_density: float,
    gauge_x: wp.array(dtype=float),
    half_width: float,
    top: wp.array(dtype=float),
):
    """top[g] = max y over fluid particles with |x - gauge_x[g]| < half_width and n >= min_density (so that
    isolated spray does not count). `top` is reset to a very low value before the launch."""
    i = wp.tid()
    if kind[i] != FLUID or n[i] < min_density:
        return
    xi = x[i]
    for g in range(gauge_x.shape[0]):
        if wp.abs(xi[0] - gauge_x[g]) < half_width:
            wp.atomic_max(top, g, xi[1])
