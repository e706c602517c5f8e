"""The scene: the particles of a case on its lattice (water, walls, dummies, beach, bodies), polygons and the
bodies' shapes and mass properties, and the lattice constants of the MPS operators. Host-side numpy only."""

from .lattice import LatticeConstants
from .particles import Particles, build_particles, fluid_height

__all__ = ["LatticeConstants", "Particles", "build_particles", "fluid_height"]
