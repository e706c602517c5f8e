"""The step's diagnostics read back to the host in one go: one synchronisation per step instead of one per array.

Each registered device array has a host mirror (pinned memory on CUDA, so the copies are asynchronous); `enqueue`
queues every copy on the solver's stream, `wait` waits for that stream once and returns the host values (`fetch`
does both). On the CPU the copies are memcpy.
"""

from __future__ import annotations

import numpy as np
import warp as wp


class Readback:
    def __init__(self, device, stream=None):
        """stream: the CUDA stream the step runs on (None: the device's current stream)."""
        self.device = wp.get_device(device)
        self.stream = stream
        self._arrays: dict[str, tuple[wp.array, wp.array]] = {}

    def add(self, name: str, array: wp.array) -> None:
        """Read `array` at every fetch (the same array object: its memory must not be reallocated)."""
        host = wp.empty(array.shape, dtype=array.dtype, device="cpu", pinned=self.device.is_cuda)
        self._arrays[name] = (array, host, host.numpy())  # the numpy view of the host memory, made once

    def enqueue(self) -> None:
        """Queue the copies behind the step's launches (no wait)."""
        for array, host, _ in self._arrays.values():
            wp.copy(host, array, stream=self.stream)

    def wait(self) -> dict[str, np.ndarray]:
        """Wait for the queued copies; copies of the values (they stay valid after the next read-back)."""
        if self.stream is not None:
            wp.synchronize_stream(self.stream)
        else:
            wp.synchronize_device(self.device)
        return {name: view.copy() for name, (_, _, view) in self._arrays.items()}

    def fetch(self) -> dict[str, np.ndarray]:
        self.enqueue()
        return self.wait()
