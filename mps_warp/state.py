"""The particle state: one struct of device arrays, passed explicitly to every stage."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .geometry import Particles

FIELDS = ("x", "v", "p", "n", "surface", "kind", "parent", "id")


@dataclass
class ParticleState:
    """Device arrays of one particle set. Positions are vec3 (z = 0 in 2D) in float32.

    x, v: position [m] and velocity [m/s]; p: pressure [Pa]; n: number density at re_density;
    surface: 1 where P = 0 was imposed; kind: kernels/kinds.py codes; parent: a dummy's wall particle;
    id: the particle's index in the initial set (geometry.Particles), which reordering (kernels/reorder.py) keeps.
    """

    x: wp.array
    v: wp.array
    p: wp.array
    n: wp.array
    surface: wp.array
    kind: wp.array
    parent: wp.array
    id: wp.array

    @classmethod
    def from_particles(cls, particles: Particles, device) -> "ParticleState":
        count = particles.count
        return cls(
            x=wp.array(particles.x.astype(np.float32), dtype=wp.vec3, device=device),
            v=wp.zeros(count, dtype=wp.vec3, device=device),
            p=wp.zeros(count, dtype=float, device=device),
            n=wp.zeros(count, dtype=float, device=device),
            surface=wp.zeros(count, dtype=wp.int32, device=device),
            kind=wp.array(particles.kind, dtype=wp.int32, device=device),
            parent=wp.array(particles.parent, dtype=wp.int32, device=device),
            id=wp.array(np.arange(count, dtype=np.int32), dtype=wp.int32, device=device),
        )

    @property
    def count(self) -> int:
        return self.x.shape[0]

    @property
    def device(self):
        return self.x.device

    def to_numpy(self) -> dict[str, np.ndarray]:
        """Host copies of every field (a synchronising copy). Copies on the CPU device too, where `numpy()` is a view
        of the solver's memory that the next steps overwrite (the VTK writer thread holds them a while)."""
        return {name: getattr(self, name).numpy().copy() for name in FIELDS}
