"""Wave gauges: the free-surface elevation at each [[gauge]] x, every step.

The water's top is the highest fluid particle within GAUGE_HALF_WIDTH spacings of the gauge whose number density is
at least GAUGE_MIN_DENSITY n0 (a particle on a flat surface has about 0.67 n0, an isolated droplet of a few
particles less than 0.4 n0), plus half a spacing; the elevation is that minus the still-water level. The owner
contributes the `gauges` stage and its read-back; without gauges it contributes nothing."""

from __future__ import annotations

import numpy as np
import warp as wp

from ..errors import CaseError
from ..kernels import gauges as gk
from ..kernels.codes import FLUID
from ..runtime.state import StateOwner
from .wavemaker import still_water_depth

GAUGE_HALF_WIDTH = 1.0
GAUGE_MIN_DENSITY = 0.5
NO_WATER = -1.0e30


def check_gauges(case, particles) -> None:
    """Each gauge inside the tank with water under it at the start (not over the dry part of a beach): fluid
    particles within its reading half-width. CaseError naming the gauge otherwise."""
    fluid_x = particles.x[particles.kind == FLUID, 0]
    half = 0.5 * case.spacing
    for k, g in enumerate(case.gauge):
        if not 0 < g.x < case.tank.width:
            raise CaseError(f"gauge[{k}].x = {g.x:g} m is outside the tank (0, {case.tank.width:g}) m")
        if not (np.abs(fluid_x - g.x) <= GAUGE_HALF_WIDTH * case.spacing).any():
            raise CaseError(f"gauge[{k}].x = {g.x:g} m has no water under it at the start; the water spans "
                            f"x = {fluid_x.min() - half:.6g} .. {fluid_x.max() + half:.6g} m "
                            "(a gauge over the dry beach reads nothing)")


class Gauges(StateOwner):
    def __init__(self, case, particles, state, lattice, device):
        self.case = case
        self.state = state
        self.lattice = lattice
        self.device = device
        self.names = [g.name or f"g{k}" for k, g in enumerate(case.gauge)]
        check_gauges(case, particles)
        self.x = wp.array([g.x for g in case.gauge], dtype=float, device=device)
        self.top = wp.zeros(len(case.gauge), dtype=float, device=device)
        self.still_level = still_water_depth(case)

    def stages(self) -> list:
        return [("gauges", self.measure)] if self.names else []

    def add_readback(self, readback) -> None:
        if self.names:
            readback.add("gauge_top", self.top)

    def measure(self, dt) -> None:
        s = self.state
        self.top.fill_(NO_WATER)
        wp.launch(gk.water_top, dim=s.count, device=self.device,
                  inputs=[s.x, s.kind, s.n, GAUGE_MIN_DENSITY * self.lattice.n0, self.x,
                          GAUGE_HALF_WIDTH * self.case.spacing], outputs=[self.top])

    def elevations(self, values: dict) -> tuple:
        """Each gauge's elevation from the step's read-back [m], NaN where no water was found."""
        if not self.names:
            return ()
        top = values["gauge_top"].astype(float)
        return tuple(np.where(top > -1e29, top + 0.5 * self.case.spacing - self.still_level, np.nan))
