"""The values a step's kernels take from the host: the paddle's offset and velocity, each body's pose and velocity.

The host computes them before the step (the wavemaker's motion, the bodies' drift: the thin Python layer) and writes
them into `host`, pinned memory on CUDA; the step's first operation copies them to `device_array`, where the kernels
read them. A captured step therefore replays with each step's own values (a copy node reads the pinned memory when it
runs), and the whole step is one graph with no launch from the host in between (until 2026-12-16 these stages were
plain launches between two graphs: bench/NOTES.md).

The host writes only between steps, after the step's read-back has synchronised the device, so no copy still in
flight reads a half-written buffer.
"""

from __future__ import annotations

import warp as wp

# The slots: the paddle's offset and velocity, then each body's (cog x, cog y, angle) and (velocity x, velocity y,
# angular velocity).
PADDLE_SLOT = 0


def body_slot(k: int) -> int:
    return 2 + 2 * k


class StepValues:
    def __init__(self, slots: int, device):
        self.device = wp.get_device(device)
        self.host = wp.zeros(max(1, slots), dtype=wp.vec3, device="cpu", pinned=self.device.is_cuda)
        self.device_array = wp.zeros(max(1, slots), dtype=wp.vec3, device=self.device)
        self._view = self.host.numpy()  # the pinned memory itself

    def set(self, slot: int, value) -> None:
        self._view[slot] = value

    def upload(self) -> None:
        """The copy to the device (capturable)."""
        wp.copy(self.device_array, self.host)
