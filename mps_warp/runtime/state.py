"""The solver's state, in one place: the particle fields, and the state API every part of the solver that holds
state follows.

A part that holds state is a `StateOwner`. It declares its device arrays as `Field`s, each saying how the three
generic operations treat it, and its host values through `host_state` / `load_host_state`:

- the rollback of a failed step (runtime/capture.py `LastGood`) copies every `rollback` field on the device as the
  step's first launch and puts them and the host values back when the step fails;
- a checkpoint (io/checkpoint.py) writes `state_dict()` of every owner and a restart reads it back with
  `load_state_dict()`;
- a reordering (runtime/reorder.py) moves every `per_particle` field with the particles and renumbers every
  `particle_index` field.

A new piece of state is declared once, in its owner's `fields()` or `host_state()`, and all three follow."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..errors import CaseError


@dataclass(frozen=True)
class Field:
    """A device array of the state. The array is allocated once and never replaced (graphs hold its address)."""

    array: wp.array
    per_particle: bool = False  # one entry per particle, in memory order: moved by a reordering
    particle_index: bool = False  # its values are particle indices: renumbered by a reordering
    rollback: bool = False  # a step changes it: copied before the step, put back if the step fails
    checkpoint: bool = True  # written to checkpoints (else derived from the rest, or rebuilt)


class StateOwner:
    """The state API. Subclasses override `fields`, and `host_state` / `load_host_state` where they hold host
    values, and may react to `state_loaded` (after a restart or rollback put their state back) and `reordered`."""

    def fields(self) -> dict[str, Field]:
        return {}

    def host_state(self) -> dict:
        """Host values (JSON-compatible: numbers, strings, lists, dicts)."""
        return {}

    def load_host_state(self, state: dict) -> None:
        pass

    def state_loaded(self) -> None:
        """Called after `load_state_dict` (a restart)."""

    def reordered(self) -> None:
        """Called after a reordering moved the particles in memory (derived structures are stale)."""

    def state_dict(self) -> dict:
        """Host copies of every checkpointed field (numpy arrays) and the host values."""
        out = {name: f.array.numpy().copy() for name, f in self.fields().items() if f.checkpoint}
        out.update(copy.deepcopy(self.host_state()))
        return out

    def load_state_dict(self, state: dict, where: str = "the state") -> None:
        """Put back what `state_dict` gave; a field of the wrong shape is a CaseError naming it."""
        fields = self.fields()
        for name, f in fields.items():
            if not f.checkpoint:
                continue
            if name not in state:
                raise CaseError(f"{where} lacks {name}: it was not written by this version for this case")
            value = np.asarray(state[name])
            if value.shape != tuple(f.array.shape) and value.shape != f.array.numpy().shape:
                raise CaseError(f"{where}: {name} has shape {value.shape}, this case's is {tuple(f.array.shape)}: "
                                "the checkpoint does not fit this case")
            f.array.assign(wp.array(value, dtype=f.array.dtype, device="cpu"))
        self.load_host_state({k: v for k, v in state.items() if k not in fields})
        self.state_loaded()


# The particle fields and their treatment. x, v, p, n and surface change every step; kind, parent and id only
# move with the particles when they are reordered.
PARTICLE_FIELDS = {
    "x": dict(per_particle=True, rollback=True),
    "v": dict(per_particle=True, rollback=True),
    "p": dict(per_particle=True, rollback=True),
    "n": dict(per_particle=True, rollback=True),
    "surface": dict(per_particle=True, rollback=True),
    "kind": dict(per_particle=True),
    "parent": dict(per_particle=True, particle_index=True),
    "id": dict(per_particle=True),
}
FIELDS = tuple(PARTICLE_FIELDS)


@dataclass
class ParticleState(StateOwner):
    """Device arrays of one particle set. Positions are vec3 (z = 0 in 2D) in float32.

    x, v: position [m] and velocity [m/s]; p: pressure [Pa]; n: number density at re_density;
    surface: 1 where P = 0 was imposed; kind: kernels/codes.py codes; parent: a dummy's wall particle;
    id: the particle's index in the initial set (scene.Particles), which reordering keeps.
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
    def from_particles(cls, particles, device) -> "ParticleState":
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

    def fields(self) -> dict[str, Field]:
        return {name: Field(getattr(self, name), **flags) for name, flags in PARTICLE_FIELDS.items()}

    def to_numpy(self) -> dict[str, np.ndarray]:
        """Host copies of every field (a synchronising copy). Copies on the CPU device too, where `numpy()` is a view
        of the solver's memory that the next steps overwrite (the VTK writer thread holds them a while)."""
        return {name: getattr(self, name).numpy().copy() for name in FIELDS}

    def initial_order(self, values: np.ndarray) -> np.ndarray:
        """A host copy of a per-particle array, put back in the initial order (scene.Particles's)."""
        out = np.empty_like(values)
        out[self.id.numpy()] = values
        return out
