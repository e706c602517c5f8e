"""How the solver runs on a device: the particle state and the state API every stateful part follows, reordering,
the step's launch policy (one CUDA graph, the rollback and the retaken step), the host-to-device upload slots and
the read-back of the step's diagnostics."""
