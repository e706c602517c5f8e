"""The run's clock: simulated time, step count and the last step's largest speed, and the choice of the next step.

The step is `time.dt`, or with `time.adaptive` the Courant limit of the current largest speed (never above dt),
shortened near the end time so that the run reaches it without a sliver of a step; a step that would move a
particle more than half the neighbour skin stops the run (SimulationError)."""

from __future__ import annotations

import math

from ..errors import SimulationError
from ..runtime.state import StateOwner


def adaptive_dt(case, max_speed: float, gravity: float) -> float:
    """The step for the next move: dt_max, or less so that (|v| + g dt) dt <= courant l0."""
    l0 = case.particles.spacing
    dt = case.time.dt
    # Solve (v + g dt) dt = C l0 for dt (the predictor adds g dt to the velocity).
    c = case.time.courant * l0
    if gravity > 0:
        limit = (-max_speed + math.sqrt(max_speed**2 + 4 * gravity * c)) / (2 * gravity)
    else:
        limit = c / max(max_speed, 1e-30)
    return min(dt, limit)


class Clock(StateOwner):
    def __init__(self, case):
        self.case = case
        self.g = float(math.hypot(*case.physics.gravity))
        self.time = 0.0
        self.step_count = 0
        self.max_speed = 0.0  # the largest fluid speed after the last step [m/s]

    def host_state(self) -> dict:
        return {"time": self.time, "step": self.step_count, "max_speed": self.max_speed}

    def load_host_state(self, state: dict) -> None:
        self.time = float(state["time"])
        self.step_count = int(state["step"])
        self.max_speed = float(state["max_speed"])

    @property
    def done(self) -> bool:
        end = self.case.time.end
        return self.time >= end - 1e-9 * end

    def where(self, ahead: int = 1) -> str:
        """'step N, t = T s' of the step about to be taken (ahead = 1) or just taken (0), for messages."""
        return f"step {self.step_count + ahead}, t = {self.time:.6g} s"

    def next_dt(self) -> float:
        """The step about to be taken; raises if the fixed step would break the neighbour list's skin."""
        case = self.case
        dt = adaptive_dt(case, self.max_speed, self.g) if case.time.adaptive else case.time.dt
        # Reach the end time without a sliver of a step: the PPE's density term scales with 1/dt^2, so a step
        # much shorter than the others gives a pressure far off the others (measured: +6 % on a time average).
        remaining = case.time.end - self.time
        if remaining <= 1e-12 * case.time.end:
            raise SimulationError(f"the run is at its end time, t = {self.time:.6g} s: no step left to take",
                                  step=self.step_count, time=self.time)
        if remaining < dt * (1 + 1e-6):
            dt = max(remaining, 1e-12)
        elif remaining < 2 * dt:
            dt = 0.5 * remaining
        reach = (self.max_speed + self.g * dt) * dt / case.spacing
        if reach > 0.5 * case.mps.neighbour_skin:
            raise SimulationError(
                f"{self.where()}: runaway velocity: max |v| = "
                f"{self.max_speed:.4g} m/s moves a particle {reach:.3g} l0 in one step, more than half the "
                f"neighbour skin ({case.mps.neighbour_skin:g} l0); lower time.dt, raise mps.neighbour_skin or "
                f"set time.adaptive = true", step=self.step_count + 1, time=self.time)
        return dt

    def advance(self, dt: float) -> None:
        self.time += dt
        self.step_count += 1
