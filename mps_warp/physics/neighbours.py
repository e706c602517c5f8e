"""Neighbour list: a sorted cell list's query (kernels/neighbours.py), kept from step to step, stored as
fixed-capacity columns.

`neighbours[m, i]` is the m-th neighbour of particle i, `count[i]` how many there are (the storage has one slot more
than the capacity: the CPU's build stores every candidate and leaves the extra ones there). The capacity
grows when a particle has more neighbours than fit (the build, or the solver's step, is then repeated),
so no neighbour is ever dropped. The list holds every pair within radius = (kernel radius + skin) where it was built;
`update` builds it again only when a particle could have moved, with the step's reach, half the skin (times
SKIN_MARGIN) since: until then every pair within the kernel radius is still in it (kernels filter by distance).
The reach (|v| + a dt) dt does not bound every move inside a step (collisions, the pressure's correction), so `check`
runs where the step's kernels use the list at new positions and flags the list as outrun when the two largest moves
since it was built add up to the skin (only then can a pair it left out have closed in to the kernel radius); the
solver then takes the step again with a new list (the list is a retaker of runtime/capture.py).
Kernels index `[m, i]` (the PPE matvec reads the same storage flat: `flat_view`); the memory layout behind it is a
per-device policy (`column_array`).
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from ..errors import SimulationError
from ..kernels import neighbours as nk
from ..runtime.state import Field, StateOwner

# The list is built again once a particle could have used this share of half the skin (the rest is left for the
# step's pressure correction, which the reach |v| dt + a dt^2 does not bound).
SKIN_MARGIN = 0.9
CHECKS = 2  # `check`s a step may make (the solver's: after the collision or predictor, after the corrector)


def column_array(capacity: int, count: int, dtype, device) -> wp.array:
    """A (capacity, count) array indexed [m, i]. On CUDA it is stored m-major, so that consecutive threads i
    read consecutive addresses; on the CPU, where one thread walks a whole row, i-major (a transposed view),
    which made the PPE matvec 20 % faster (bench/NOTES.md)."""
    device = wp.get_device(device)
    if device.is_cuda:
        return wp.zeros((capacity, count), dtype=dtype, device=device)
    return wp.zeros((count, capacity), dtype=dtype, device=device).transpose()


def flat_view(columns: wp.array) -> tuple[wp.array, int, int]:
    """A `column_array` as one flat array over the same memory and its strides in elements: entry [m, i] is
    flat[m * stride_m + i * stride_i]. A kernel that walks a row reads it so on every device; on the CPU the flat
    index made the PPE matvec a quarter faster than the two-dimensional one (bench/NOTES.md). The view holds a
    reference to `columns` (it does not own the memory)."""
    size = wp.types.type_size_in_bytes(columns.dtype)
    flat = wp.array(ptr=columns.ptr, shape=(columns.shape[0] * columns.shape[1],), dtype=columns.dtype,
                    device=columns.device)
    flat._ref = columns  # the view keeps its storage alive
    return flat, columns.strides[0] // size, columns.strides[1] // size


class NeighbourList(StateOwner):
    def __init__(self, count: int, radius: float, capacity: int, lower: np.ndarray, upper: np.ndarray, device,
                 skin: float = 0.0, reuse: bool = True, spacing: float = 1.0):
        """skin: how much of `radius` is skin (m); reuse: keep the list from update to update while it holds (else
        build it at every update); spacing: l0 [m], for messages."""
        self.radius = float(radius)
        self.spacing = float(spacing)
        self.skin = float(skin)
        self.half_skin = 0.5 * SKIN_MARGIN * self.skin if reuse else 0.0
        self.device = device
        self.cells = self._cell_list(count, lower, upper, device)
        self.count = wp.zeros(count, dtype=wp.int32, device=device)
        self.neighbours = column_array(max(1, capacity) + 1, count, wp.int32, device)  # + the build's spare slot
        # launch policy: the CPU's build stores every candidate (kernels/neighbours.py), CUDA's only the neighbours
        device = wp.get_device(device)
        self._build = nk.build_neighbour_list if device.is_cuda else nk.build_neighbour_list_branch_free
        self.most = wp.zeros(1, dtype=wp.int32, device=device)
        self.grown = 0  # how many times the capacity was raised
        self.built_at = wp.zeros(count, dtype=wp.vec3, device=device)  # the positions of the last build
        self.stale = wp.full(1, 1, dtype=wp.int32, device=device)  # 1: build at the next update
        self.builds = wp.zeros(1, dtype=wp.int32, device=device)  # how many times the list was built
        # per check of a step (CHECKS of them): the largest move since the build among those of half the skin or
        # more, and how many particles moved at least the skin less that (`check`)
        self.moved = wp.zeros(CHECKS, dtype=float, device=device)
        self.hits = wp.zeros(CHECKS, dtype=wp.int32, device=device)
        self._view, self._view_key = None, None

    def view(self, x: wp.array, kind: wp.array) -> nk.Neighbourhood:
        """The list as the kernels read it, with the particles' positions and kinds (kernels/neighbours.py
        `Neighbourhood`); made again only when an array behind it is new (the capacity grew)."""
        key = (x.ptr, kind.ptr, self.neighbours.ptr, self.count.ptr)
        if self._view_key != key:
            view = nk.Neighbourhood()
            view.x, view.kind, view.neighbours, view.count = x, kind, self.neighbours, self.count
            self._view, self._view_key = view, key
        return self._view

    @property
    def capacity(self) -> int:
        """Neighbours a particle can hold (the storage has one spare slot more, the build's)."""
        return self.neighbours.shape[0] - 1

    def build(self, x: wp.array) -> None:
        """Build the list, growing the capacity (and rebuilding) until every neighbour fits: one host read per
        try. The solver's step uses `update` and checks `fits` after the step instead (no read inside it)."""
        while True:
            self.launch(x)
            most = int(self.most.numpy()[0])
            if self.fits(most):
                return
            self.grow(most)

    def launch(self, x: wp.array) -> None:
        """Hash grid and list, with no host read (capturable): a particle with more neighbours than the capacity
        keeps the first `capacity`, and `most` records how many the fullest one has."""
        self._grid(x)
        self._list(x)

    def update(self, x: wp.array, v: wp.array, clock: tuple, acceleration: float) -> None:
        """The step's list, with no host read (capturable): the cell list at x, then the list again only if it is
        stale, i.e. a particle has moved so far since the last build that, with this step's reach (|v| + acceleration
        dt) dt, it could close in on one the list left out (kernels/neighbours.py `list_is_stale`), or if the list
        was invalidated. The cell list is sorted every step, outside the conditional node (the sort's scratch memory
        may be allocated on the fly, which a conditional graph node may not do)."""
        self._grid(x)
        self.moved.zero_()
        self.hits.zero_()
        if self.half_skin > 0.0:
            wp.launch(nk.list_is_stale, dim=x.shape[0], device=self.device,
                      inputs=[x, v, self.built_at, *clock, float(acceleration), self.half_skin], outputs=[self.stale])
        else:
            self.stale.fill_(1)
        wp.capture_if(self.stale, self._list, x=x)

    def _cell_list(self, count: int, lower, upper, device) -> nk.CellList:
        """Cells of the list's radius over the domain [lower, upper] and two cells beyond (world cells, as
        wp.HashGrid numbers them), with the sort's buffers."""
        inv = np.float32(1.0) / np.float32(self.radius)  # in float32, as the kernels compute with it
        cells = nk.CellList()
        cells.inv = float(inv)
        x0, y0 = (int(math.floor(float(np.float32(lower[d]) * inv))) - 2 for d in range(2))
        x1, y1 = (int(math.floor(float(np.float32(upper[d]) * inv))) + 2 for d in range(2))
        cells.x0, cells.y0, cells.nx, cells.ny = x0, y0, x1 - x0 + 1, y1 - y0 + 1
        n_cells = cells.nx * cells.ny
        self._keys = wp.zeros(2 * count, dtype=wp.int32, device=device)
        self._values = wp.zeros(2 * count, dtype=wp.int32, device=device)
        cells.order = self._values[:count]
        cells.start = wp.zeros(n_cells, dtype=wp.int32, device=device)
        cells.end = wp.zeros(n_cells, dtype=wp.int32, device=device)
        self._key_bits = max(1, int(n_cells).bit_length())
        return cells

    def _grid(self, x: wp.array) -> None:
        """The cell list at x (capturable): keys, a stable sort by cell, each cell's range of slots."""
        n, c = x.shape[0], self.cells
        wp.launch(nk.cell_keys, dim=n, device=self.device, inputs=[x, c], outputs=[self._keys, self._values])
        wp.utils.radix_sort_pairs(self._keys, self._values, n, end_bit=self._key_bits)
        c.start.zero_()
        c.end.zero_()
        wp.launch(nk.cell_ranges, dim=n, device=self.device, inputs=[self._keys, n], outputs=[c.start, c.end])

    def _list(self, x: wp.array) -> None:
        self.most.zero_()
        wp.launch(self._build, dim=x.shape[0], device=self.device,
                  inputs=[self.cells, x, self.radius], outputs=[self.neighbours, self.count, self.most])
        wp.copy(self.built_at, x)
        wp.launch(nk.count_build, dim=1, device=self.device, inputs=[self.builds, self.stale])

    def check(self, x: wp.array, slot: int) -> None:
        """Check `slot` of the step (capturable; cleared by `update`): at positions x, do the two largest moves since
        the build add up to the skin? `outrun` reads the answer from the read-back `hits`."""
        n, d = x.shape[0], self.device
        wp.launch(nk.moved_max, dim=n, device=d, inputs=[x, self.built_at, 0.5 * self.skin, slot, self.moved])
        wp.launch(nk.moved_pairs, dim=n, device=d, inputs=[x, self.built_at, self.skin, slot, self.moved, self.hits])

    @staticmethod
    def outrun(hits: np.ndarray) -> bool:
        """From a host copy of `hits`: did a check of the step find the list outrun?"""
        return bool((np.asarray(hits) >= 2).any())

    def invalidate(self) -> None:
        """Build the list at the next update (the particles were renumbered, or the storage is new)."""
        self.stale.fill_(1)

    # -- the state API: where the list was last built, so that a restarted run sums its neighbours in the same order
    # as the run that went straight through (bit for bit) --------------------------------------------------------
    def fields(self) -> dict[str, Field]:
        return {"built_at": Field(self.built_at), "stale": Field(self.stale)}

    def state_loaded(self) -> None:
        """Build the list again where the checkpointed run had built it (unless a build was pending)."""
        if int(self.stale.numpy()[0]) == 0:
            self.build(wp.clone(self.built_at))

    def reordered(self) -> None:
        self.invalidate()  # its indices are the old order's

    # -- the step taken again (a retaker of runtime/capture.py) --------------------------------------------------
    def add_readback(self, readback) -> None:
        readback.add("most", self.most)
        readback.add("moved_hits", self.hits)

    def retake(self, values: dict):
        """After a step: None if the list held, else what to do before the step is taken again from its start (a
        particle has more neighbours than the list holds: grow it; two particles moved the skin together since the
        list was built: build it anew, at the step's start positions)."""
        most = int(values["most"][0])
        if not self.fits(most):
            return lambda: self.grow(most)
        if self.outrun(values["moved_hits"]):
            return self.invalidate
        return None

    def check_retaken(self, values: dict, step: int, time: float) -> None:
        """The retaken step (number `step`, from time `time`) must hold, else the run stops (SimulationError)."""
        where = f"step {step}, t = {time:.6g} s"
        if not self.fits(int(values["most"][0])):
            raise SimulationError(f"{where}: the neighbour list outgrew its new capacity ({self.capacity}) on the "
                                  "retaken step", step=step, time=time)
        if self.outrun(values["moved_hits"]):
            raise SimulationError(
                f"{where}: two particles moved the neighbour skin ({self.skin / self.spacing:.3g} l0) between them "
                f"within one step, with the list built at the step's start (a collision or the pressure's correction "
                f"moved them further than their speed says); lower time.dt or raise mps.neighbour_skin",
                step=step, time=time)

    def fits(self, most: int) -> bool:
        return most <= self.capacity

    def grow(self, most: int) -> None:
        """New storage for at least `most` neighbours per particle (then build again)."""
        self.neighbours = column_array(int(most * 1.25) + 5, self.count.shape[0], wp.int32, self.device)
        self.grown += 1
        self.invalidate()

