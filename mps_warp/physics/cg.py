"""Preconditioned conjugate gradients (Jacobi by default), matrix-free, with its loop state on the device.

Why not `warp.optim.linear.cg`: on the CPU its tiled dot product costs hundreds of times what a plain reduction
does, more than the matvec itself (bench/NOTES.md), and its loop judges the recursive residual, not the true one.
Our dot product (`Dot`) allocates nothing, unlike `wp.utils.array_inner` on CUDA, so the solve can be captured.

The operator is any object with `matvec(x, y, z, alpha, beta)` computing `z = alpha A x + beta y` and a
`diag` array. The preconditioner is Jacobi (z = D^-1 r, fused into the update kernels) unless `solve` is given
an object with `apply(r, z)` computing z = M r for a fixed symmetric positive definite M (physics/multigrid.py);
`apply` must allocate nothing for the solve to be capturable. Convergence is judged on the *true* residual: when the
recursive residual says converged, r = b - A x is recomputed and the iteration restarts if it is still
above tolerance. Both loops are `wp.capture_while` loops, so on CUDA the solve can be captured in a graph
with no host synchronisation; on the CPU the same code reads the condition from memory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from ..kernels import linalg as lk


# Launch policy of the dot product: threads per block of its tiled passes (kernels/linalg.py); tiles keep a
# thread's loads independent (strided partial sums were latency-bound: bench/NOTES.md).
DOT_BLOCK = 256


def pass_blocks(count: int) -> list[int]:
    """Blocks of each pass of a dot product over `count` elements: tiles of the elements, then of the partial
    sums, down to one; the last is 1."""
    tile = int(lk.DOT_TILE)
    blocks = [max(1, -(-count // tile))]
    while blocks[-1] > 1:
        blocks.append(-(-blocks[-1] // tile))
    return blocks


class Dot:
    """Deterministic dot products into slots of a device array, allocation-free (capturable)."""

    def __init__(self, count: int, dtype, device):
        self.device = device
        self.blocks = pass_blocks(count)
        tile = int(lk.DOT_TILE)
        # Pass k (but the last) writes its partial sums to its own buffer, in rows of strides[k] entries (room for
        # two dot products): zeros past the partial sums, so the next pass's tiles may run over them.
        self.strides = [-(-b // tile) * tile for b in self.blocks[:-1]]
        self.scratch = [wp.zeros(2 * s, dtype=dtype, device=device) for s in self.strides]
        self._recorded: dict[tuple, list] = {}

    def __call__(self, a: wp.array, b: wp.array, out: wp.array, slot: int, c: wp.array | None = None) -> None:
        """out[slot] = a.b and, if c is given, out[slot + 1] = a.c. Launch policy: the passes are recorded once per
        argument set and replayed (a recorded launch skips Warp's per-call argument handling: 112 against 61 us per
        dot product on the CPU at 2,000 unknowns before they were, warp 1.20.1)."""
        key = tuple((v.ptr, v.shape[0]) if v is not None else None for v in (a, b, c, out)) + (slot,)
        commands = self._recorded.get(key)
        if commands is None:
            commands = self._recorded[key] = self._record(a, b, out, slot, c)
        for command in commands:
            command.launch()

    def add_then_pair(self, wd: wp.array, t: wp.array, z: wp.array, r: wp.array, out: wp.array, slot: int) -> None:
        """z += wd t, then out[slot] = r.z and out[slot + 1] = r.r: the V-cycle's last sweep fused into the first
        pass of the pair (kernels/linalg.py `add_scaled_dot_pair`); the same sums as `self(r, z, out, slot, c=r)`
        after the sweep, bit for bit."""
        key = ("add", wd.ptr, t.ptr, z.ptr, r.ptr, out.ptr, slot, r.shape[0])
        commands = self._recorded.get(key)
        if commands is None:
            first = (lk.add_scaled_dot_pair, [wd, t, z, r])
            commands = self._recorded[key] = self._record(r, z, out, slot, r, first=first)
        for command in commands:
            command.launch()

    def _record(self, a, b, out, slot: int, c, first=None) -> list:
        """The passes; `first` = (kernel, leading inputs) replaces the first pass of a pair (`add_then_pair`)."""
        pairs = 1 if c is None else 2
        last = len(self.blocks) - 1
        dst, offset, stride = (out, slot, 1) if last == 0 else (self.scratch[0], 0, self.strides[0])
        if first is not None:
            kernel, inputs = first
            commands = [wp.launch_tiled(kernel, dim=[self.blocks[0]], inputs=[*inputs, dst, offset, stride],
                                        block_dim=DOT_BLOCK, device=self.device, record_cmd=True)]
        elif c is None:
            commands = [wp.launch_tiled(lk.dot_tiles, dim=[self.blocks[0]], inputs=[a, b, dst, offset],
                                        block_dim=DOT_BLOCK, device=self.device, record_cmd=True)]
        else:
            commands = [wp.launch_tiled(lk.dot_tiles_pair, dim=[self.blocks[0]], inputs=[a, b, c, dst, offset, stride],
                                        block_dim=DOT_BLOCK, device=self.device, record_cmd=True)]
        for k in range(1, len(self.blocks)):
            dst, offset, stride = (out, slot, 1) if k == last else (self.scratch[k], 0, self.strides[k])
            commands.append(wp.launch_tiled(lk.sum_tiles, dim=[pairs, self.blocks[k]], block_dim=DOT_BLOCK,
                                            device=self.device, record_cmd=True,
                                            inputs=[self.scratch[k - 1], self.strides[k - 1], dst, offset, stride]))
        return commands


@dataclass
class SolveResult:
    iterations: int
    residual: float  # true relative residual |b - A x| / |b|
    converged: bool


class ConjugateGradient:
    def __init__(self, count: int, dtype, device, tolerance: float, max_iterations: int):
        self.dtype = dtype
        self.device = device
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.r, self.z, self.p, self.ap = (wp.zeros(count, dtype=dtype, device=device) for _ in range(4))
        self.dots = wp.zeros(lk.N_DOTS, dtype=dtype, device=device)
        self.flags = wp.zeros(lk.N_FLAGS, dtype=wp.int32, device=device)
        self.dot = Dot(count, dtype, device)
        self._tol2 = dtype(self.tolerance**2)
        self._one = dtype(1.0)
        self._zero = dtype(0.0)

    def _launch(self, kernel, inputs, dim=None) -> None:
        wp.launch(kernel, dim=self.r.shape[0] if dim is None else dim, inputs=inputs, device=self.device)

    def solve(self, operator, b: wp.array, x: wp.array, preconditioner=None) -> None:
        """Solve A x = b in place, from the initial guess in x. Results stay on the device (see `result`).
        preconditioner: None for Jacobi (fused), or an object with `apply(r, z)`."""
        self._operator, self._b, self._x, self._m = operator, b, x, preconditioner
        self.dot(b, b, self.dots, lk.BB)
        self._launch(lk.begin, [self.flags], dim=1)
        wp.capture_while(self.flags[lk.OUTER : lk.OUTER + 1], self._restart_and_iterate)
        self._launch(lk.zero_if_flagged, [self.flags, x])

    def _restart_and_iterate(self) -> None:
        """r = b - A x and its norm; only if that is still above tolerance, the preconditioned restart and the
        inner loop (so a converged solve ends without a V-cycle it would not use)."""
        A, b, x = self._operator, self._b, self._x
        A.matvec(x, b, self.r, alpha=-self._one, beta=self._one)  # r = b - A x
        self.dot(self.r, self.r, self.dots, lk.RR)
        self._launch(lk.check_true_residual, [self.dots, self.flags, self._tol2, self.max_iterations], dim=1)
        wp.capture_if(self.flags[lk.INNER : lk.INNER + 1], self._restart)
        wp.capture_while(self.flags[lk.INNER : lk.INNER + 1], self._iterate)

    def _restart(self) -> None:
        """p = z = M r and r.z, from the recomputed residual."""
        if self._m is None:
            self._launch(lk.jacobi_restart, [self.r, self._operator.diag, self.z, self.p])
        else:
            self._m.apply(self.r, self.z)
            self._launch(lk.copy, [self.z, self.p])
        self.dot(self.r, self.z, self.dots, lk.RZ)

    def _iterate(self) -> None:
        A = self._operator
        A.matvec(self.p, self.ap, self.ap, alpha=self._one, beta=self._zero)
        self.dot(self.p, self.ap, self.dots, lk.PAP)
        m = self._m
        if m is None:
            self._launch(lk.update_solution, [self.dots, self.p, self.ap, A.diag, self._x, self.r, self.z])
            self.dot(self.r, self.z, self.dots, lk.RZ_NEW, c=self.r)  # r.z and r.r
        elif getattr(m, "split_ends", False):
            # a cycle that starts with z = wd r and ends with z += wd t (mps_warp/multigrid.py): those two sweeps
            # ride on the update and on the r.z / r.r pass, two launches and two vector passes fewer, the same
            # numbers bit for bit
            self._launch(lk.update_solution_residual_scaled, [self.dots, self.p, self.ap, self._x, self.r, m.wd,
                                                              self.z])
            m.apply(self.r, self.z, ends=False)
            self.dot.add_then_pair(m.wd, m.t, self.z, self.r, self.dots, lk.RZ_NEW)
        else:
            self._launch(lk.update_solution_residual, [self.dots, self.p, self.ap, self._x, self.r])
            m.apply(self.r, self.z)
            self.dot(self.r, self.z, self.dots, lk.RZ_NEW, c=self.r)  # r.z and r.r
        self._launch(lk.update_direction, [self.dots, self.z, self.p])
        self._launch(lk.advance, [self.dots, self.flags, self._tol2, self.max_iterations], dim=1)

    def result(self) -> SolveResult:
        """Iterations and true relative residual of the last solve (a host read)."""
        return self.result_of(self.flags.numpy(), self.dots.numpy())

    def result_of(self, flags: np.ndarray, dots: np.ndarray) -> SolveResult:
        """The result from host copies of `flags` and `dots` (mps_warp/readback.py)."""
        dots = dots.astype(np.float64)
        if flags[lk.ZERO_RHS]:
            return SolveResult(int(flags[lk.ITERATIONS]), 0.0, True)
        residual = float(np.sqrt(max(dots[lk.RR], 0.0) / dots[lk.BB]))
        return SolveResult(int(flags[lk.ITERATIONS]), residual, residual <= self.tolerance)
