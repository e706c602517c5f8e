"""Particle reordering by grid cell (memory locality): the sort keys, and the gathers that apply a permutation.

perm[k] is the old index of the particle that moves to slot k; inverse[perm[k]] = k maps old indices to new.
"""

from typing import Any

import warp as wp


@wp.kernel
def cell_keys(x: wp.array(dtype=wp.vec3), lower: wp.vec3, inv_h: float, nx: int, ny: int,
              keys: wp.array(dtype=wp.int32), values: wp.array(dtype=wp.int32)):
    """Key: the particle's cell, column-major (cx * ny + cy), clamped into the grid; value: its index."""
    i = wp.tid()
    cx = wp.clamp(int(wp.floor((x[i][0] - lower[0]) * inv_h)), 0, nx - 1)
    cy = wp.clamp(int(wp.floor((x[i][1] - lower[1]) * inv_h)), 0, ny - 1)
    keys[i] = cx * ny + cy
    values[i] = i


@wp.kernel
def invert(perm: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32)):
    k = wp.tid()
    inverse[perm[k]] = k


@wp.kernel
def gather(src: wp.array(dtype=Any), perm: wp.array(dtype=wp.int32), dst: wp.array(dtype=Any)):
    k = wp.tid()
    dst[k] = src[perm[k]]


@wp.kernel
def gather_index(src: wp.array(dtype=wp.int32), perm: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32),
                 dst: wp.array(dtype=wp.int32)):
    """A per-particle array of particle indices (a dummy's parent; -1 for none): moved, and its values renumbered."""
    k = wp.tid()
    j = src[perm[k]]
    if j >= 0:
        j = inverse[j]
    dst[k] = j


@wp.kernel
def renumber(index: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32)):
    """A list of particle indices (a body's particles), renumbered in place."""
    m = wp.tid()
    index[m] = inverse[index[m]]
