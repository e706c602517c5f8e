"""The values a step's kernels take from the host: the step dt and the frame's gravity, the paddle's offset and
velocity, each body's pose and velocity.

The host computes them before the step (the wavemaker's motion, the bodies' drift: the thin Python layer) and writes
them into `host`, pinned memory on CUDA; the step's first operation copies them to `device_array`, where the kernels
read them. A captured step therefore replays with each step's own values (a copy node reads the pinned memory when it
runs), and the whole step is one graph with no launch from the host in between.

The host writes only between steps, after the step's read-back has synchronised the device, so no copy still in
flight reads a half-written buffer. Each owner reserves its slots (vec3 each) before the first step."""

from __future__ import annotations

import warp as wp


class StepValues:
    def __init__(self, device):
        self.device = wp.get_device(device)
        self.slots = 0
        self.host = None
        self.device_array = None

    def reserve(self, count: int) -> int:
        """`count` consecutive slots for one owner; returns the first. Only before `allocate`."""
        if self.host is not None:
            raise RuntimeError("StepValues.reserve after allocate: reserve every slot before the first step")
        first = self.slots
        self.slots += count
        return first

    def allocate(self) -> None:
        n = max(1, self.slots)
        self.host = wp.zeros(n, dtype=wp.vec3, device="cpu", pinned=self.device.is_cuda)
        self.device_array = wp.zeros(n, dtype=wp.vec3, device=self.device)
        self._view = self.host.numpy()  # the pinned memory itself

    def set(self, slot: int, value) -> None:
        self._view[slot] = value

    def upload(self) -> None:
        """The copy to the device (capturable)."""
        wp.copy(self.device_array, self.host)
