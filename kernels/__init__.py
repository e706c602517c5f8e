"""Warp kernels of mps-warp, one module per concern (installed as `mps_warp.kernels`).

- codes:       the integer codes shared with the Python layer: particle kinds, weights, gradient forms, surface
               methods, PPE sources
- weight:      the MPS weight functions, eqs. (3) and (4); `Support`, an operator's radius, weight and coefficient
- neighbours:  the neighbour list from a sorted cell list and its staleness checks; `Neighbourhood`, the list's view
               the operators read; number density (6)
- operators:   gradient (5) and its forms (`GradientScheme`), divergence, Laplacian (7), viscosity
- surface:     free-surface detection (11), (12)-(13) (`SurfaceRule`)
- pressure:    PPE assembly, source (9)/(10), the matrix-free operator, pressure post-processing
- linalg:      the conjugate gradients' vector kernels and tiled dot products
- multigrid:   the aggregation multigrid's setup and V-cycle
- integration: predictor, corrector, pairwise collision, the per-step health check
- shifting:    particle shifting (`Shifting`)
- body:        placing a body's particles, the fluid's force on them
- walls:       prescribed wall motion (the wavemaker's paddle)
- gauges:      the water's top at the wave gauges
- reorder:     sort keys and gathers of a particle reordering

Kernels take their device from their arrays; nothing here knows which device it runs on. Many-argument kernels take
`@wp.struct` bundles (the neighbourhood, an operator's support and scheme) and are launched with `outputs=` for
what they write.
"""
