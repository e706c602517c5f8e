"""Prescribed wall motion: a rigid group of wall and dummy particles follows a translation."""

import warp as wp

from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


@wp.kernel
def move_group(
    group: wp.array(dtype=wp.int32),
    rest: wp.array(dtype=wp.vec3),
    moving: int,
    step_values: wp.array(dtype=wp.vec3),
    slot: int,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
):
    """Particles of group `moving`: x = rest + offset, v = velocity (they enter the PPE source and viscosity), with
    offset = step_values[slot] and velocity = step_values[slot + 1]."""
    i = wp.tid()
    if group[i] == moving:
        x[i] = rest[i] + step_values[slot]
        v[i] = step_values[slot + 1]
