"""Reordering: the particles sorted in memory by the grid cell they are in, and a permutation applied to every
per-particle field of the state (runtime/state.py), whichever owner holds it.

perm[k] is the old index of the particle that moves to slot k. The arrays keep their memory, so captured graphs
and recorded launches stay valid; each owner's `reordered()` then marks what it derived from the old order."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from ..kernels import reorder as rk


class Reordering:
    def __init__(self, count: int, lower: np.ndarray, upper: np.ndarray, cell: float, device):
        """Sorts `count` particles by cells of side `cell` [m] over the box [lower, upper]."""
        self.count = count
        self.device = device
        self.lower = wp.vec3(*lower)
        self.inv_h = 1.0 / cell
        self.nx, self.ny = (max(1, int(math.ceil((upper[d] - lower[d]) / cell))) for d in range(2))
        self._sort = None  # radix-sort buffers, at the first sort
        self._scratch: dict = {}  # one gather buffer per dtype, and the inverse, at the first permutation

    def sort(self, x: wp.array, owners) -> None:
        """Sort by cell, column by column: a particle's neighbours then sit in a few runs of nearby slots."""
        n, d = self.count, self.device
        if self._sort is None:
            self._sort = (wp.zeros(2 * n, dtype=wp.int32, device=d), wp.zeros(2 * n, dtype=wp.int32, device=d))
        keys, values = self._sort
        wp.launch(rk.cell_keys, dim=n, device=d, inputs=[x, self.lower, self.inv_h, self.nx, self.ny, keys, values])
        wp.utils.radix_sort_pairs(keys, values, n, end_bit=max(1, (self.nx * self.ny).bit_length()))
        self.apply(values[:n], owners)

    def apply(self, perm: wp.array, owners) -> None:
        """Move particle perm[k] to slot k in every per-particle field of `owners` (StateOwners) and renumber every
        field of particle indices."""
        n, d = self.count, self.device
        scratch = self._scratch
        if "inverse" not in scratch:
            scratch["inverse"] = wp.empty(n, dtype=wp.int32, device=d)
        inverse = scratch["inverse"]
        wp.launch(rk.invert, dim=n, device=d, inputs=[perm, inverse])
        for owner in owners:
            for field in owner.fields().values():
                a = field.array
                if field.per_particle:
                    if a.dtype not in scratch:
                        scratch[a.dtype] = wp.empty_like(a)
                    moved = scratch[a.dtype]
                    if field.particle_index:
                        wp.launch(rk.gather_index, dim=n, device=d, inputs=[a, perm, inverse, moved])
                    else:
                        wp.launch(rk.gather, dim=n, device=d, inputs=[a, perm, moved])
                    wp.copy(a, moved)
                elif field.particle_index:
                    wp.launch(rk.renumber, dim=a.shape[0], device=d, inputs=[a, inverse])
        for owner in owners:
            owner.reordered()
