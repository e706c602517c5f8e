"""The step's diagnostics read back to the host in one go: one synchronisation per step instead of one per array.

Each registered device array has a host mirror (pinned memory on CUDA, so the copies are asynchronous); `fetch`
queues every copy, waits for the device once and returns the host values. On the CPU the copies are memcpy.
"""

from __future__ import annotations

import numpy as np
import warp as wp


class Readback:
    def __init__(self, device):
        self.device = wp.get_device(device)
        self._arrays: dict[str, tuple[wp.array, wp.array]] = {}

    def add(self, name: str, array: wp.array) -> None:
        """Read `array` at every fetch (the same array object: its memory must not be reallocated)."""
        host = wp.empty(array.shape, dtype=array.dtype, device="cpu", pinned=self.device.is_cuda)
        self._arrays[name] = (array, host, host.numpy())  # the numpy view of the host memory, made once

    def fetch(self) -> dict[str, np.ndarray]:
        """Copies of the registered arrays' current values (they stay valid after the next fetch)."""
        for array, host, _ in self._arrays.values():
            wp.copy(host, array)
        wp.synchronize_device(self.device)
        return {name: view.copy() for name, (_, _, view) in self._arrays.items()}
