"""The cell-level V-cycle kernel up_cells with its stencil half-width at run time (as shipped) against the same
kernel with the half-width a compile-time constant (loops the compiler can unroll), on a level-1 and a level-2 grid
of the coarse tank's size, random data (stencil entries pointing off the grid zeroed, as Galerkin gives).

    python bench/bench_cell_kernels.py [cpu|cuda]

Measured 2026-12-14 on the CPU (one thread): 911 against 930 us (s = 2, 144 x 44), 98 against 97 us (s = 1,
72 x 22): no gain. On CUDA the kernels are latency-bound (bench/NOTES.md); to be measured there.
"""
import sys, time
import numpy as np, warp as wp
from typing import Any
from mps_warp.kernels import multigrid as mk

def make_up(S):
    def up_const(stencil: wp.array2d(dtype=Any), active: wp.array(dtype=wp.int32), wd: wp.array(dtype=Any), nyf: int,
                 e: wp.array(dtype=Any), ny: int, scale: Any, r: wp.array(dtype=Any), z: wp.array(dtype=Any)):
        f = wp.tid()
        yf = mk.smoothed_cell(f, active, r, wd, nyf, e, ny, scale)
        acc = r[f]
        if active[f] == 0:
            acc -= yf
        else:
            fi = f / nyf
            fj = f - fi * nyf
            for dx in range(-S, S + 1):
                base = (fi + dx) * nyf + fj
                for dy in range(-S, S + 1):
                    a = stencil[f, (dx + S) * (2 * S + 1) + dy + S]
                    if a != stencil.dtype(0.0):
                        acc -= a * mk.smoothed_cell(base + dy, active, r, wd, nyf, e, ny, scale)
        z[f] = yf + wd[f] * acc
    return wp.Kernel(up_const, key=f"up_const_{S}", module=wp.get_module(f"unroll_{S}"))

dev = sys.argv[1] if len(sys.argv) > 1 else "cpu"
for S, nx, ny in [(2, 144, 44), (1, 72, 22)]:
    n = nx * ny; w = (2 * S + 1) ** 2
    rng = np.random.default_rng(0)
    stencil = rng.normal(size=(n, w))
    ci, cj = np.divmod(np.arange(n), ny)
    for dx in range(-S, S + 1):
        for dy in range(-S, S + 1):
            off = (ci + dx < 0) | (ci + dx >= nx) | (cj + dy < 0) | (cj + dy >= ny)
            stencil[off, (dx + S) * (2 * S + 1) + dy + S] = 0.0
    st = wp.array(stencil, dtype=wp.float64, device=dev)
    active = wp.array((rng.random(n) < 0.7).astype(np.int32), device=dev)
    wd = wp.array(rng.random(n), dtype=wp.float64, device=dev)
    r = wp.array(rng.normal(size=n), dtype=wp.float64, device=dev)
    nc = ((nx + 1) // 2) * ((ny + 1) // 2)
    e = wp.array(rng.normal(size=nc), dtype=wp.float64, device=dev)
    z1 = wp.zeros(n, dtype=wp.float64, device=dev); z2 = wp.zeros(n, dtype=wp.float64, device=dev)
    k = make_up(S)
    for kern, args, z in [(mk.up_cells, [st, active, wd, ny, S, e, (ny + 1) // 2, wp.float64(1.8), r, z1], z1),
                          (k, [st, active, wd, ny, e, (ny + 1) // 2, wp.float64(1.8), r, z2], z2)]:
        wp.launch(kern, dim=n, inputs=args, device=dev); wp.synchronize_device(dev)
        best = 1e9
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(20):
                wp.launch(kern, dim=n, inputs=args, device=dev)
            wp.synchronize_device(dev)
            best = min(best, (time.perf_counter() - t0) / 20)
        print(S, nx, ny, kern.key, f"{1e6*best:.1f} us")
    print("same:", np.allclose(z1.numpy(), z2.numpy()))
