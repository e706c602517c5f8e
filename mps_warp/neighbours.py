"""Neighbour list: a `wp.HashGrid` query once per step, stored as fixed-capacity columns.

`neighbours[m, i]` is the m-th neighbour of particle i, `count[i]` how many there are. The capacity
grows when a particle has more neighbours than fit (the build, or the solver's step, is then repeated),
so no neighbour is ever dropped. Kernels always index `[m, i]`; the memory layout behind it is a per-device policy
(`column_array`).
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from .kernels import neighbours as nk


def column_array(capacity: int, count: int, dtype, device) -> wp.array:
    """A (capacity, count) array indexed [m, i]. On CUDA it is stored m-major, so that consecutive threads i
    read consecutive addresses; on the CPU, where one thread walks a whole row, i-major (a transposed view),
    which made the PPE matvec 20 % faster (bench/NOTES.md)."""
    device = wp.get_device(device)
    if device.is_cuda:
        return wp.zeros((capacity, count), dtype=dtype, device=device)
    return wp.zeros((count, capacity), dtype=dtype, device=device).transpose()


class NeighbourList:
    # The list whose hash grid was built last in this process. Warp (1.19) copies a grid's descriptor to the device
    # from one host-side struct shared by every grid, and a captured graph's copy reads it at replay: a graph that
    # builds this list's grid is valid only while no other grid was built since (mps_warp/solver.py checks).
    last_built: "NeighbourList | None" = None

    def __init__(self, count: int, radius: float, capacity: int, lower: np.ndarray, upper: np.ndarray, device):
        self.radius = float(radius)
        self.device = device
        dims = [max(1, int(math.ceil((upper[d] - lower[d]) / radius)) + 1) for d in range(2)]
        self.grid = wp.HashGrid(dims[0], dims[1], 1, device=device)
        self.grid.reserve(count)
        self.count = wp.zeros(count, dtype=wp.int32, device=device)
        self.neighbours = column_array(max(1, capacity), count, wp.int32, device)
        self.most = wp.zeros(1, dtype=wp.int32, device=device)
        self.grown = 0  # how many times the capacity was raised

    @property
    def capacity(self) -> int:
        return self.neighbours.shape[0]

    def build(self, x: wp.array) -> None:
        """Build the list, growing the capacity (and rebuilding) until every neighbour fits: one host read per
        try. The solver's step uses `launch` and checks `fits` after the step instead (no read inside it)."""
        while True:
            self.launch(x)
            most = int(self.most.numpy()[0])
            if self.fits(most):
                return
            self.grow(most)

    def launch(self, x: wp.array) -> None:
        """Hash grid and list, with no host read (capturable): a particle with more neighbours than the capacity
        keeps the first `capacity`, and `most` records how many the fullest one has."""
        self.grid.build(x, self.radius)
        NeighbourList.last_built = self
        self.most.zero_()
        wp.launch(nk.build_neighbour_list, dim=x.shape[0], device=self.device,
                  inputs=[wp.uint64(self.grid.id), x, self.radius, self.neighbours, self.count, self.most])

    def fits(self, most: int) -> bool:
        return most <= self.capacity

    def grow(self, most: int) -> None:
        """New storage for at least `most` neighbours per particle (then build again)."""
        self.neighbours = column_array(int(most * 1.25) + 4, self.count.shape[0], wp.int32, self.device)
        self.grown += 1
