"""The pressure stage: assemble the PPE (source (9)/(10), Laplacian (7) weights), solve it by CG, store P.

The operator is matrix-free: per step it keeps one Laplacian weight per neighbour-list entry (`coef`)
and the row sums (`diag`); `matvec` gathers over the neighbour list (kernels/pressure.py).
The preconditioner (`ppe.preconditioner`) is Jacobi, or the aggregation multigrid of mps_warp/multigrid.py,
set up after each assembly.
"""

from __future__ import annotations

import warp as wp

import numpy as np

from .cg import ConjugateGradient, SolveResult
from .errors import CaseError
from .kernels import pressure as pk
from .lattice import LatticeConstants
from .multigrid import Multigrid
from .neighbours import NeighbourList, column_array
from .state import ParticleState

# Launch policy: on CUDA the whole solve is captured in a graph (its two loops become conditional nodes). It
# needs the allocation-free dot product of mps_warp/cg.py: wp.utils.array_inner allocates on CUDA, which a
# conditional graph body refuses ("unsupported operation (memory allocation)", H100, warp 1.19.0).
# Benchmarks switch it off to compare (bench/bench_step.py --no-capture).
CAPTURE_SOLVE = True
PRECISIONS = {"float64": wp.float64, "float32": wp.float32}
SOURCES = {"mixed": pk.SOURCE_MIXED, "density": pk.SOURCE_DENSITY}
# The stored Laplacian weights W_ij: float32 whatever ppe.precision is. They are computed in float32
# (kernels/weight.py), so storing them wider kept no more information and cost a third more bytes per matvec entry
# (int32 index + weight). The matvec widens them exactly, so a float64 solve is the same solve bit for bit.
COEF_DTYPE = wp.float32


# Without the domain bounds (`lower`, `upper`), the multigrid grid covers the particles of the first assembly,
# widened by these fractions of their extent (x on both sides, y below and above: water rises, never sinks
# much); particles beyond it are aggregated into the edge cells, which stays correct, only less effective.
FALLBACK_MARGIN = {"x": 0.25, "below": 0.1, "above": 1.0}


class PressureSolver:
    def __init__(self, case, lattice: LatticeConstants, count: int, device, weight_kind: int,
                 lower=None, upper=None):
        """lower, upper: corners of the domain (geometry.Particles), which size the multigrid's grid."""
        ppe = case.ppe
        self.dtype = PRECISIONS[ppe.precision]
        self.device = device
        self.lattice = lattice
        self.weight_kind = weight_kind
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
        self.row = column_array(1, count, wp.int32, device)
        self.coef = column_array(1, count, COEF_DTYPE, device)
        self.cg = ConjugateGradient(count, self.dtype, device, ppe.tolerance, ppe.max_iterations)
        self.spacing = case.spacing
        self.multigrid: Multigrid | None = None
        self._use_multigrid = ppe.preconditioner == "multigrid"
        self.multigrid_every = ppe.multigrid_every
        if self._use_multigrid and lower is not None and upper is not None:
            self.multigrid = self._make_multigrid(count, lower, upper)
        self._graph = None
        self._graph_key = None

    def _make_multigrid(self, count: int, lower, upper) -> Multigrid:
        return Multigrid(count, self.dtype, self.device, lower, upper, self.spacing, self.lattice.re_laplacian,
                         rebuild_every=self.multigrid_every)

    def invalidate_preconditioner(self) -> None:
        """Build the multigrid's coarse operators at the next assembly (ppe.multigrid_every keeps them otherwise)."""
        if self.multigrid is not None:
            self.multigrid.invalidate()

    def kept_preconditioner(self) -> dict:
        """What a checkpoint needs of the multigrid kept from step to step (host copies); empty if nothing is kept."""
        if self.multigrid is None or self.multigrid.every == 1:
            return {}
        return self.multigrid.kept()

    def restore_preconditioner(self, kept: dict | None) -> None:
        """Take up a checkpoint's kept multigrid (`kept_preconditioner`); None: build it at the next assembly.
        (A multigrid made at the first assembly, without the domain's bounds, does not exist yet here: it builds
        its own, over the particles of that assembly. The Solver always passes the bounds.)"""
        if self.multigrid is None or self.multigrid.every == 1:
            return
        if not kept:
            self.multigrid.invalidate()
            return
        missing = [name for name in self.multigrid.KEPT if name not in kept]
        if missing:
            raise CaseError(f"the checkpoint's multigrid group lacks {', '.join(missing)}: it was not written by this "
                            "version for this case")
        try:
            self.multigrid.restore(kept)
        except ValueError as error:
            raise CaseError(f"the checkpoint does not fit this case: {error}") from None

    def save_schedule(self) -> None:
        """The multigrid's build counter before a step (capturable; see Multigrid.save_schedule)."""
        if self.multigrid is not None and self.multigrid.every > 1:
            self.multigrid.save_schedule()

    def restore_schedule(self) -> None:
        if self.multigrid is not None and self.multigrid.every > 1:
            self.multigrid.restore_schedule()

    def _fallback_multigrid(self, state: ParticleState) -> Multigrid:
        """The multigrid over the particles' bounding box, widened (FALLBACK_MARGIN): one host read."""
        x = state.x.numpy().astype(float)
        lo, hi = x.min(axis=0), x.max(axis=0)
        extent = np.maximum(hi - lo, self.spacing)
        m, pad = FALLBACK_MARGIN, 4.0 * self.spacing
        lower = [lo[0] - m["x"] * extent[0] - pad, lo[1] - m["below"] * extent[1] - pad, 0.0]
        upper = [hi[0] + m["x"] * extent[0] + pad, hi[1] + m["above"] * extent[1] + pad, 0.0]
        return self._make_multigrid(state.count, lower, upper)

    # -- the linear operator seen by CG -------------------------------------------------------------
    def matvec(self, x, y, z, alpha, beta) -> None:
        wp.launch(pk.matvec, dim=x.shape[0], device=self.device,
                  inputs=[self.row, self.row_count, self.coef, self.diag, x, y, alpha, beta, z])

    # -- stages -------------------------------------------------------------------------------------
    def assemble(self, state: ParticleState, nlist: NeighbourList, div: wp.array, dt: float) -> None:
        """PPE assembly: Laplacian weights, diagonal and right-hand side at the predicted positions."""
        if self.coef.shape[0] != nlist.capacity:
            self.row = column_array(nlist.capacity, state.count, wp.int32, self.device)
            self.coef = column_array(nlist.capacity, state.count, COEF_DTYPE, self.device)
        L = self.lattice
        wp.launch(pk.assemble, dim=state.count, device=self.device,
                  inputs=[state.x, state.kind, state.surface, nlist.neighbours, nlist.count, L.re_laplacian,
                          self.weight_kind, L.n0_laplacian, self.air, self.row, self.row_count, self.coef, self.diag])
        wp.launch(pk.source, dim=state.count, device=self.device,
                  inputs=[state.kind, state.surface, state.n, div, self.source_kind, self.compression_only, self.gamma,
                          self.rho, dt, L.n0, L.laplacian_coefficient, self.b])
        if self._use_multigrid:
            if self.multigrid is None:
                self.multigrid = self._fallback_multigrid(state)
            self.multigrid.setup(self, state.x, state.kind, state.surface)

    def solve(self, state: ParticleState) -> None:
        """CG solve, then P = x (clamped if asked) and the dummies' pressure copied from their walls.

        Launch policy: on CUDA the whole solve is captured once in a graph (its loops become conditional
        nodes, so no host synchronisation) and replayed; it is captured again when an array it uses is
        reallocated. On the CPU the same calls run directly. Inside a capture of the whole step (solver.py) the
        calls are simply recorded into it."""
        capturable = CAPTURE_SOLVE and self.device.is_cuda and not self.device.is_capturing
        if capturable and wp.is_conditional_graph_supported():
            key = tuple(a.ptr for a in (state.kind, state.surface, state.p, state.parent, state.x, self.coef, self.row))
            if self._graph is None or self._graph_key != key:
                with wp.ScopedCapture(device=self.device) as capture:
                    self._solve(state)
                self._graph, self._graph_key = capture.graph, key
            wp.capture_launch(self._graph)
        else:
            self._solve(state)

    def _solve(self, state: ParticleState) -> None:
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
