"""Moving walls: the piston wavemaker's paddle (the tank's left wall above the bottom, motion group PISTON) follows
the case's paddle motion (physics/wavemaker.py).

The owner contributes the `walls` stage (the paddle's particles at their offset and velocity at t + dt), two upload
slots (offset, velocity; runtime/upload.py), its particles' group and rest positions to the state (they move with
the particles when these are reordered), and the paddle's position to each step's diagnostics. Without a
wavemaker it contributes nothing."""

from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels import walls as wk
from ..runtime.state import Field, StateOwner
from ..scene.particles import PISTON, stroke_margin
from .wavemaker import paddle_motion


class MovingWalls(StateOwner):
    def __init__(self, case, particles, state, upload, device):
        self.case = case
        self.state = state
        self.upload = upload
        self.device = device
        self.motion = paddle_motion(case)  # None without a wavemaker
        self.active = self.motion is not None
        self.slot = upload.reserve(2) if self.active else -1
        n = particles.count if self.active else 0
        self.group = wp.array(particles.group[:n], dtype=wp.int32, device=device)
        self.rest = wp.array(particles.x[:n].astype(np.float32), dtype=wp.vec3, device=device)

    def fields(self) -> dict[str, Field]:
        if not self.active:
            return {}
        return {"group": Field(self.group, per_particle=True), "rest": Field(self.rest, per_particle=True)}

    def unused_margin(self) -> float:
        """The part of the domain's margin behind the paddle (scene/particles.py stroke_margin) that the paddle
        never reaches [m]; 0 without a wavemaker."""
        if not self.active:
            return 0.0
        margin = stroke_margin(self.case)
        return margin - min(self.motion.reach(), margin)

    def stages(self) -> list:
        return [("walls", self.move)] if self.active else []

    def prepare(self, t: float, dt: float) -> None:
        """The host's part before the step: the paddle's offset and velocity at t + dt, written for the kernels."""
        if self.active:
            self.upload.set(self.slot, (self.motion.position(t + dt), 0.0, 0.0))
            self.upload.set(self.slot + 1, (self.motion.velocity(t + dt), 0.0, 0.0))

    def move(self, dt) -> None:
        s = self.state
        wp.launch(wk.move_group, dim=s.count, device=self.device,
                  inputs=[self.group, self.rest, PISTON, self.upload.device_array, self.slot], outputs=[s.x, s.v])

    def position(self, t: float) -> float:
        """The paddle's offset from its rest position at t [m]; NaN without a wavemaker."""
        return self.motion.position(t) if self.active else float("nan")
