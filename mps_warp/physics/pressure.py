"""The pressure stage: assemble the PPE (source (9)/(10), Laplacian (7) weights), solve it by CG, store P.

The operator is matrix-free: per step it keeps one Laplacian weight per neighbour-list entry (`coef`)
and the row sums (`diag`); `matvec` gathers over the neighbour list (kernels/pressure.py).
The preconditioner (`ppe.preconditioner`) is Jacobi, or the aggregation multigrid of physics/multigrid.py,
set up after each assembly. Its state (runtime/state.py) is the multigrid's kept coarse operators and their build
counter; everything else is rebuilt at every step.
"""

from __future__ import annotations

import warp as wp

import numpy as np

from ..kernels import pressure as pk
from ..kernels.codes import SOURCES
from ..runtime.state import Field, ParticleState, StateOwner
from ..scene.lattice import LatticeConstants
from .cg import ConjugateGradient, SolveResult
from .multigrid import Multigrid
from .neighbours import NeighbourList, column_array, flat_view
from .schemes import support

PRECISIONS = {"float64": wp.float64, "float32": wp.float32}
# The stored Laplacian weights W_ij: float32 whatever ppe.precision is. They are computed in float32
# (kernels/weight.py), so storing them wider kept no more information and cost a third more bytes per matvec entry
# (int32 index + weight). The matvec widens them exactly, so a float64 solve is the same solve bit for bit.
COEF_DTYPE = wp.float32


class PressureSolver(StateOwner):
    def __init__(self, case, lattice: LatticeConstants, count: int, device, weight_kind: int, lower, upper):
        """lower, upper: corners of the region the multigrid's grid covers (particles outside are clamped into its
        edge cells, which keeps the preconditioner valid, only less effective)."""
        ppe = case.ppe
        self.dtype = PRECISIONS[ppe.precision]
        self.device = device
        self.lattice = lattice
        self.weight_kind = weight_kind
        self.support = support(lattice.re_laplacian, weight_kind)
        self.source_kind = SOURCES[ppe.source]
        self.compression_only = int(ppe.density_term == "compression")
        self.gamma = ppe.gamma
        self.rho = case.physics.density
        self.warm = ppe.warm_start
        self.air = int(ppe.air_ghosts)
        self.clamp = 1 if ppe.negative_pressure == "clamp" else 0
        self.dummy_pressure = case.walls.dummy_pressure in ("wall", "hydrostatic")
        g = case.physics.gravity if case.walls.dummy_pressure == "hydrostatic" else (0.0, 0.0)
        self.dummy_rho_g = wp.vec3(self.rho * g[0], self.rho * g[1], 0.0)
        self.b = wp.zeros(count, dtype=self.dtype, device=device)
        self.x = wp.zeros(count, dtype=self.dtype, device=device)
        self.diag = wp.ones(count, dtype=self.dtype, device=device)
        self.row_count = wp.zeros(count, dtype=wp.int32, device=device)
        self._columns(1, count)
        self.cg = ConjugateGradient(count, self.dtype, device, ppe.tolerance, ppe.max_iterations)
        self.spacing = case.spacing
        self.multigrid: Multigrid | None = None
        if ppe.preconditioner == "multigrid":
            self.multigrid = Multigrid(count, self.dtype, device, lower, upper, self.spacing, lattice.re_laplacian,
                                       rebuild_every=ppe.multigrid_every)

    def invalidate_preconditioner(self) -> None:
        """Build the multigrid's coarse operators at the next assembly (ppe.multigrid_every keeps them otherwise)."""
        if self.multigrid is not None:
            self.multigrid.invalidate()

    def reordered(self) -> None:
        self.invalidate_preconditioner()  # its cells hold the old order's particles

    def fields(self) -> dict[str, Field]:
        """The multigrid's kept coarse operators and their build counter (nothing is kept when they are built at
        every step)."""
        if self.multigrid is None or self.multigrid.every == 1:
            return {}
        return self.multigrid.fields()

    def _columns(self, capacity: int, count: int) -> None:
        """The operator's rows (row, coef: [m, i], an entry a neighbour-list slot) and their flat views."""
        self.row = column_array(capacity, count, wp.int32, self.device)
        self.coef = column_array(capacity, count, COEF_DTYPE, self.device)
        (self._row_flat, stride_m, stride_i), (self._coef_flat, *_) = map(flat_view, (self.row, self.coef))
        # one of the two strides is 1 (column_array's layout): the kernel built for it knows so
        self._matvec, self._stride = (pk.matvec_rows, stride_i) if stride_m == 1 else (pk.matvec, stride_m)

    # -- the linear operator seen by CG and the multigrid ---------------------------------------------
    def matvec(self, x, y, z, alpha, beta, record: bool = False):
        """z = alpha A x + beta y; record=True returns the launch recorded (wp.Launch) instead of launching it."""
        return wp.launch(self._matvec, dim=x.shape[0], device=self.device, record_cmd=record,
                         inputs=[self._row_flat, self.row_count, self._coef_flat, self._stride, self.diag, x, y, alpha,
                                 beta, z])

    def operator_key(self) -> tuple:
        """What a recorded `matvec` depends on (its arrays' addresses and the flat views' stride): a recorded matvec
        stays valid while the key is the same."""
        return self.row.ptr, self.row_count.ptr, self.coef.ptr, self.diag.ptr, self._stride

    # -- stages -------------------------------------------------------------------------------------
    def assemble(self, state: ParticleState, nlist: NeighbourList, div: wp.array, n_term: wp.array,
                 clock: tuple) -> None:
        """PPE assembly: Laplacian weights, diagonal and right-hand side at the predicted positions; n_term: the
        density term's number density (state.n, or its own measure: LatticeConstants.density_term_weight), against
        the lattice's n0_density_term; clock = (values, slot) where the kernels read the step dt (kernels/codes.py
        step_dt)."""
        if self.coef.shape[0] != nlist.capacity:
            self._columns(nlist.capacity, state.count)
        L = self.lattice
        wp.launch(pk.assemble, dim=state.count, device=self.device,
                  inputs=[nlist.view(state.x, state.kind), state.surface, self.support, L.n0_laplacian, self.air],
                  outputs=[self.row, self.row_count, self.coef, self.diag])
        wp.launch(pk.source, dim=state.count, device=self.device,
                  inputs=[state.kind, state.surface, n_term, div, self.source_kind, self.compression_only, self.gamma,
                          self.rho, *clock, L.n0_density_term, L.laplacian_coefficient], outputs=[self.b])
        if self.multigrid is not None:
            self.multigrid.setup(self, state.x, state.kind, state.surface)

    def solve(self, state: ParticleState) -> None:
        """CG solve, then P = x (clamped if asked) and the dummies' pressure copied from their walls (capturable)."""
        if self.warm:
            wp.launch(pk.warm_start, dim=state.count, device=self.device,
                      inputs=[state.kind, state.surface, state.p, self.x])
        else:
            self.x.zero_()
        self.cg.solve(self, self.b, self.x, self.multigrid)
        wp.launch(pk.store_pressure, dim=state.count, device=self.device, inputs=[self.x, self.clamp, state.p])
        if self.dummy_pressure:
            wp.launch(pk.copy_dummy_pressure, dim=state.count, device=self.device,
                      inputs=[state.kind, state.parent, state.x, self.dummy_rho_g, state.p])

    def result(self) -> SolveResult:
        return self.cg.result()
