"""The physics of a step: the solver and its MPS stages, the neighbour list, the pressure Poisson equation with its
CG and multigrid, the floating bodies, the moving walls and the wavemaker, linear wave theory, the gauges and the
clock."""
