"""Aggregation multigrid preconditioner for the PPE conjugate gradients (kernels/multigrid.py).

Levels: 0 the particles (the matrix-free PPE operator), 1 a Cartesian grid of square cells of side
`cell * l0` over the domain [lower, upper] (each unknown particle belongs to the cell holding its position at
setup), then 2 x 2 aggregation of cells until at most `coarsest_cells` remain. Prolongation P is piecewise
constant, restriction R = P^T, coarse operators R A P (Galerkin) as dense stencils (float32, STENCIL_DTYPE).

One application z = M r is a symmetric V-cycle: one damped-Jacobi sweep (weight `omega`) before and the same
after, the coarse correction scaled by `correction` (over-correction: piecewise-constant prolongation
under-estimates smooth errors), and an exact solve on the coarsest grid (at most `coarsest_cells` cells) through
its dense inverse, built at setup by a one-thread Cholesky factorisation and one thread per column, and applied
as a dense matvec with one thread per cell. The defaults (omega 0.9, correction 1.8, cells of 2 l0, a coarsest grid
of 32 cells) come from a sweep on a deep tank (bench/NOTES.md). Written out,
M = S (2 I - A S) + (I - S A) P (c B) P^T (I - A S) with S = omega D^-1 and B the coarse cycle: symmetric, and
positive definite because omega < 2 / lambda_max(D^-1 A) (the PPE matrix is diagonally dominant, so
lambda_max <= 2) and B is positive semi-definite. CG needs exactly that: a fixed SPD operator.

Launch policy: a cell level's down and up passes are one launch each, one thread per cell; the small levels (at
most TAIL_CELLS cells, below) run together in one launch of one block, the coarsest solve included; the cycle's
launches are recorded once and replayed. All cell levels live in one set of buffers for that. On the CPU the
V-cycle's kernels are the variant that skips exact zeros (`skip_zeros`: zero stencil terms, empty cells'
residuals), where one thread runs the cells in turn; on CUDA every load is unconditional. The same values either
way (tests/test_multigrid.py).

Kept coarse operators (`rebuild_every` = k > 1, the case key `ppe.multigrid_every`): the cell levels' Galerkin
stencils, their smoothers and the coarsest inverse are built again only every k setups (and after `invalidate`);
the setups between keep them and redo only the particle level: the unknowns' cells (the sort) and the smoother
omega / diag of the current operator. M keeps its form with the current A at the particle level and a coarse cycle
B of an operator a few steps old: still a fixed symmetric positive definite operator for each solve (B is the
symmetric V-cycle of symmetric positive definite stencils), so CG's convergence is untouched; only B approximates
(P^T A P)^-1 a little less well, and where water fills cells that were empty at the build the kept level holds
identity rows (its correction there is too strong): more iterations, the same converged answer (the measured cost
per case: bench/NOTES.md). The decision is on the device (`coarse_due`, a `wp.capture_if`), so a captured step stays
one graph.

Allocation: everything is allocated at construction (sizes from the domain bounds and the spacing), so
`apply` allocates nothing and can be captured in a CUDA graph inside `wp.capture_while`. `setup` (once per
step, after the PPE assembly) sorts the unknowns by cell with the stable `wp.utils.radix_sort_pairs` and, when
due, builds the coarse operators by gathers: deterministic run to run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..kernels import multigrid as mk
from ..runtime.state import Field


# Launch policy of the V-cycle's small levels: the levels of at most TAIL_CELLS cells (of half-width 1) run in one
# launch of one block of TAIL_BLOCK threads (kernels/multigrid.py `tail_cycle`): a launch per small level costs its
# launch latency however few its cells (bench/NOTES.md).
TAIL_CELLS = 1024
TAIL_BLOCK = 256

# The cell levels' stencils are stored in float32 and widened where they are used (sums and the smoother in the
# solve's precision). Their Galerkin sums are exact in float64 (sums of float32 weights, then of float32 stencils),
# so a coupling and its transpose are the same number before rounding and the same float32 after: the V-cycle stays
# exactly symmetric. It halves the bytes of level 1's passes, which are bandwidth-bound (25 entries a cell).
STENCIL_DTYPE = wp.float32


@dataclass
class Level:
    nx: int
    ny: int
    s: int  # stencil half-width
    offset: int  # of its cells in the cell buffers
    stencil_offset: int  # of its stencil in the flat stencil buffer
    stencil: wp.array  # (cells, (2 s + 1)^2) in STENCIL_DTYPE, a view of the flat stencil buffer
    flat: wp.array  # the same stencil, flat (the V-cycle kernels' view)
    wd: wp.array  # omega / stencil centre (the smoother; centre 1 on empty cells)
    active: wp.array  # 1 where the cell holds unknowns
    r: wp.array
    z: wp.array

    @property
    def cells(self) -> int:
        return self.nx * self.ny


def grid_shape(lower, upper, h: float) -> tuple[int, int]:
    return (max(1, int(math.ceil((upper[0] - lower[0]) / h))), max(1, int(math.ceil((upper[1] - lower[1]) / h))))


class Multigrid:
    def __init__(self, count: int, dtype, device, lower, upper, spacing: float, radius: float, cell: float = 2.0,
                 omega: float = 0.9, correction: float = 1.8, coarsest_cells: int = 32, tail_cells: int = TAIL_CELLS,
                 rebuild_every: int = 1):
        """count unknowns (particles), `radius` the Laplacian support [m] (stencil reach of level 1); the levels of
        at most `tail_cells` cells (and half-width 1) run in one launch (0: one launch per level); the coarse
        operators are built at every `rebuild_every`-th setup (1: at each)."""
        if not 0.0 < omega < 1.0:
            raise ValueError(f"omega must lie in (0, 1) for a positive V-cycle, got {omega}")
        if rebuild_every < 1:
            raise ValueError(f"rebuild_every must be >= 1, got {rebuild_every}")
        self.count = count
        self.dtype = dtype
        self.device = wp.get_device(device)
        self.skip_zeros = not self.device.is_cuda  # the launch policy's V-cycle variant (kernels/multigrid.py)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.h = float(cell * spacing)
        self.omega = dtype(omega)
        self.correction = dtype(correction)
        nx, ny = grid_shape(self.lower, self.upper, self.h)
        s = max(1, int(math.ceil(radius / self.h - 1e-9)))
        shapes = []
        while True:
            shapes.append((nx, ny, s))
            if nx * ny <= coarsest_cells or (nx == 1 and ny == 1):
                break
            nx, ny, s = (nx + 1) // 2, (ny + 1) // 2, (s + 1) // 2  # s as kernels/multigrid.py's level_kernels
        self.levels = self._allocate_levels(shapes)
        self.tail = self._tail_start(tail_cells)
        cells = self.levels[0].cells
        n = self.levels[-1].cells  # the coarsest grid: solved exactly through a dense inverse
        self.factor, self.inverse, self.work = (wp.zeros((n, n), dtype=dtype, device=self.device) for _ in range(3))
        self.cell_of = wp.zeros(count, dtype=wp.int32, device=self.device)
        self.keys = wp.zeros(2 * count, dtype=wp.int32, device=self.device)
        self.order = wp.zeros(2 * count, dtype=wp.int32, device=self.device)
        self.start = wp.zeros(cells, dtype=wp.int32, device=self.device)
        self.end = wp.zeros(cells, dtype=wp.int32, device=self.device)
        self.key_bits = max(1, int(cells).bit_length())  # keys run 0..cells
        self.t = wp.zeros(count, dtype=dtype, device=self.device)
        self.wd = wp.zeros(count, dtype=dtype, device=self.device)  # omega / diag of the particles
        self.every = int(rebuild_every)
        self.since = wp.full(1, self.every, dtype=wp.int32, device=self.device)  # setups since the coarse build
        self.due = wp.zeros(1, dtype=wp.int32, device=self.device)
        self.coarse_builds = wp.zeros(1, dtype=wp.int32, device=self.device)  # how many times they were built
        self._operator = None
        self._commands = None
        self._commands_key = None

    def _allocate_levels(self, shapes) -> list[Level]:
        """Every cell level's arrays as views of one set of buffers (a stencil buffer, and wd, active, r, z), so
        that one kernel can run several levels (kernels/multigrid.py `tail_cycle`)."""
        d, dt = self.device, self.dtype
        cells = [nx * ny for nx, ny, _ in shapes]
        widths = [(2 * s + 1) ** 2 for _, _, s in shapes]
        offsets = np.concatenate([[0], np.cumsum(cells)]).astype(int)
        stencil_offsets = np.concatenate([[0], np.cumsum(np.multiply(cells, widths))]).astype(int)
        self.cell_stencil = wp.zeros(int(stencil_offsets[-1]), dtype=STENCIL_DTYPE, device=d)
        self.cell_wd = wp.ones(int(offsets[-1]), dtype=dt, device=d)
        self.cell_active = wp.zeros(int(offsets[-1]), dtype=wp.int32, device=d)
        self.cell_r = wp.zeros(int(offsets[-1]), dtype=dt, device=d)
        self.cell_z = wp.zeros(int(offsets[-1]), dtype=dt, device=d)
        levels = []
        for (nx, ny, s), n, w, o, so in zip(shapes, cells, widths, offsets, stencil_offsets):
            o, so = int(o), int(so)
            flat = self.cell_stencil[so : so + n * w]
            levels.append(Level(nx, ny, s, o, so, flat.reshape((n, w)), flat, self.cell_wd[o : o + n],
                                self.cell_active[o : o + n], self.cell_r[o : o + n], self.cell_z[o : o + n]))
        return levels

    def _tail_start(self, tail_cells: int) -> int | None:
        """The first level of the tail run in one launch: all levels from it down have half-width 1 and at most
        `tail_cells` cells, and there are at least two of them. None: no tail."""
        k = len(self.levels)
        while k > 0 and self.levels[k - 1].s == 1 and self.levels[k - 1].cells <= tail_cells:
            k -= 1
        if len(self.levels) - k < 2:
            return None
        self.tail_meta = wp.array([[L.nx, L.ny, L.offset, L.stencil_offset] for L in self.levels], dtype=wp.int32,
                                  device=self.device)
        return k

    def describe(self) -> str:
        return " > ".join(f"{L.nx}x{L.ny}(s={L.s})" for L in self.levels)

    # -- setup, once per assembled operator ---------------------------------------------------------
    def setup(self, operator, x: wp.array, kind: wp.array, surface: wp.array) -> None:
        """Aggregate the unknowns by position and, when due (`rebuild_every`), build the coarse operators of
        `operator` (row, row_count, coef, diag as assembled by kernels/pressure.py; `matvec(x, y, z, alpha, beta,
        record=True)` returning the recorded launch; `operator_key()`, what that launch depends on). Capturable."""
        self._operator = operator
        n, d, L1 = self.count, self.device, self.levels[0]
        wp.launch(mk.assign_cells, dim=n, device=d,
                  inputs=[x, kind, surface, wp.vec3(*self.lower), 1.0 / self.h, L1.nx, L1.ny, self.cell_of,
                          self.keys, self.order])
        wp.utils.radix_sort_pairs(self.keys, self.order, n, end_bit=self.key_bits)
        self.start.zero_()
        self.end.zero_()
        wp.launch(mk.cell_ranges, dim=n, device=d, inputs=[self.keys, n, L1.cells, self.start, self.end])
        wp.launch(mk.weighted_inverse, dim=n, device=d, inputs=[operator.diag, self.omega, self.wd])
        if self.every == 1:
            self._coarse_operators(operator)
        else:
            wp.launch(mk.coarse_due, dim=1, device=d, inputs=[self.since, self.every, self.due])
            wp.capture_if(self.due, self._coarse_operators, operator=operator)

    def invalidate(self) -> None:
        """Build the coarse operators at the next setup (after a renumbering, or a restart without kept ones)."""
        self.since.fill_(self.every)

    def fields(self) -> dict[str, Field]:
        """What the setups between two coarse builds keep (checkpointed) and the build counter (also put back when
        a step fails: the step taken again then decides as the first attempt did, and if that one built the coarse
        operators, the retry builds them again from the same operator, to the same values)."""
        return {"cell_stencil": Field(self.cell_stencil), "cell_wd": Field(self.cell_wd),
                "cell_active": Field(self.cell_active), "inverse": Field(self.inverse),
                "since": Field(self.since, rollback=True)}

    def _coarse_operators(self, operator) -> None:
        """The cell levels' Galerkin stencils and smoothers, and the coarsest grid's dense inverse."""
        d, L1 = self.device, self.levels[0]
        wp.launch(mk.level_kernels_for(L1.s).galerkin_particles, dim=L1.cells, device=d,
                  inputs=[self.order, self.start, self.end, self.cell_of, operator.row, operator.row_count,
                          operator.coef, operator.diag, L1.ny, self.omega, L1.stencil, L1.wd, L1.active])
        wp.launch(mk.count_build, dim=1, device=d, inputs=[self.coarse_builds])
        for fine, coarse in zip(self.levels, self.levels[1:]):
            wp.launch(mk.level_kernels_for(fine.s).galerkin_cells, dim=coarse.cells, device=d,
                      inputs=[fine.stencil, fine.active, fine.nx, fine.ny, coarse.ny, self.omega, coarse.stencil,
                              coarse.wd, coarse.active])
        C = self.levels[-1]
        wp.launch(mk.coarsest_factor, dim=1, device=d, inputs=[C.stencil, C.active, C.nx, C.ny, C.s, self.factor])
        wp.launch(mk.coarsest_inverse, dim=C.cells, device=d, inputs=[self.factor, self.inverse, self.work])

    # -- the V-cycle: z = M r, allocation-free ------------------------------------------------------
    # The cycle's first launch is z = wd r and its last z += wd t (t = r - A z): with ends=False `apply` leaves both
    # to the caller, which fuses them into its own passes (mps_warp/cg.py).
    split_ends = True

    def apply(self, r: wp.array, z: wp.array, ends: bool = True) -> None:
        """z = M r. ends=False: z holds wd r on entry and the last sweep, z += wd t, is left to the caller. Launch
        policy: the cycle's launches are recorded once per (r, z, operator arrays) and replayed (a recorded launch
        costs 4 us on the CPU against 41 us for wp.launch, warp 1.19.0)."""
        A = self._operator
        key = (r.ptr, z.ptr, *A.operator_key())
        if self._commands is None or self._commands_key != key:
            self._commands = self._record(r, z)
            self._commands_key = key
        for command in self._commands if ends else self._commands[1:-1]:
            command.launch()

    def _record(self, r: wp.array, z: wp.array) -> list:
        A, d, n, w, c = self._operator, self.device, self.count, self.omega, self.correction
        levels = self.levels
        out = []

        def launch(kernel, dim, inputs):
            out.append(wp.launch(kernel, dim=dim, device=d, inputs=inputs, record_cmd=True))

        L1 = levels[0]
        one = self.dtype(1.0)
        launch(mk.scale_by, n, [self.wd, r, z])
        out.append(A.matvec(z, r, self.t, -one, one, record=True))  # t = r - A z
        launch(mk.restrict_particles, L1.cells, [self.order, self.start, self.end, self.t, L1.r])
        last = len(levels) - 1
        tail = last if self.tail is None else self.tail  # the levels from `tail` down: one launch (or the coarsest)
        for fine, coarse in zip(levels[:tail], levels[1 : tail + 1]):
            down_cells = mk.level_kernels_for(fine.s, self.skip_zeros).down_cells
            launch(down_cells, coarse.cells, [fine.flat, fine.active, fine.wd, fine.nx, fine.ny, w, fine.r,
                                              coarse.ny, coarse.r])
        if self.tail is None:
            C = levels[-1]
            launch(mk.coarsest_apply, C.cells, [self.inverse, C.r, C.z])
        else:
            tail_cycle = mk.level_kernels_for(1, self.skip_zeros).tail_cycle
            out.append(wp.launch_tiled(tail_cycle, dim=[1], block_dim=TAIL_BLOCK, device=d, record_cmd=True,
                                       inputs=[self.cell_stencil, self.cell_active, self.cell_wd, self.cell_r,
                                               self.cell_z, self.tail_meta, tail, last, self.inverse, w, c]))
        for fine, coarse in reversed(list(zip(levels[:tail], levels[1 : tail + 1]))):
            up_cells = mk.level_kernels_for(fine.s, self.skip_zeros).up_cells
            launch(up_cells, fine.cells, [fine.flat, fine.active, fine.wd, fine.nx, fine.ny, coarse.z, coarse.ny,
                                          c, fine.r, fine.z])
        launch(mk.prolong_particles, n, [self.cell_of, L1.z, c, z])
        out.append(A.matvec(z, r, self.t, -one, one, record=True))
        launch(mk.add_scaled, n, [self.wd, self.t, z])
        return out
