"""A run on disk: the run loop (frames, diagnostics, checkpoints, progress), the output files (VTK frames with a
.pvd series, results.h5) and checkpoints for restarts."""
