"""The particle lattice: site counts along a length (`cells`, `aligned`), and the constants of the MPS operators
on it, n0, lambda (8) and |F|0, from a full initial lattice.

Computed in float64 with numpy from a square (2D) or cubic (3D) lattice of the case's spacing, with the
same weight functions as the kernels (`weight` below mirrors kernels/weight.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CaseError
from ..kernels.codes import WEIGHTS


def weight(r: np.ndarray, re: float, kind: str = "non_singular") -> np.ndarray:
    """Numpy twin of kernels/weight.py: eq. (4) or eq. (3), zero for r >= re."""
    r = np.asarray(r, dtype=float)
    if kind == "original":
        w = re / np.maximum(r, 1.0e-3 * re) - 1.0
    elif kind == "non_singular":
        w = re / (0.85 * r + 0.15 * re) - 1.0
    else:
        raise ValueError(f"unknown weight {kind!r}, expected one of {tuple(WEIGHTS)}")
    return np.where(r < re, w, 0.0)


def wendland(r: np.ndarray, re: float) -> np.ndarray:
    """Numpy twin of kernels/weight.py `wendland`: (1 - q)^4 (1 + 4 q), q = r / re, zero for r >= re."""
    q = np.asarray(r, dtype=float) / re
    return np.where(q < 1.0, (1.0 - q) ** 4 * (1.0 + 4.0 * q), 0.0)


def cells(length: float, spacing: float, what: str) -> int:
    """`length / spacing` as an integer, or a CaseError naming `what`."""
    n = length / spacing
    k = int(round(n))
    if k < 1 or abs(n - k) > 1e-6 * max(1.0, n):
        raise CaseError(f"{what} = {length:g} m is not a whole multiple of particles.spacing = {spacing:g} m "
                        f"({n:.4f} spacings); change one of them")
    return k


def aligned(value: float, spacing: float, what: str) -> int:
    """A coordinate on the lattice's cell faces, as a cell index (a whole multiple of the spacing, 0 included)."""
    if abs(value) <= 1e-12:
        return 0
    return int(math.copysign(cells(abs(value), spacing, what), value))


def lattice_offsets(spacing: float, radius: float, dimensions: int) -> np.ndarray:
    """Offsets r_j - r_i of every lattice site within `radius` of a site, the site itself excluded."""
    m = int(math.ceil(radius / spacing)) + 1
    axis = np.arange(-m, m + 1) * spacing
    grids = np.meshgrid(*([axis] * dimensions), indexing="ij")
    offsets = np.stack([g.ravel() for g in grids], axis=1)
    d = np.linalg.norm(offsets, axis=1)
    return offsets[(d > 0) & (d < radius)]


@dataclass(frozen=True)
class LatticeConstants:
    """The constants the operators need, for one spacing, dimension count and set of radii."""

    dimensions: int
    spacing: float
    re_density: float  # radius of the number density (the PPE's density term) and surface detection [m]
    re_laplacian: float  # radius of the Laplacian (viscosity and PPE) [m]
    re_gradient: float  # radius of the pressure gradient and the velocity divergence [m]
    n0: float  # number density of a full lattice at re_density, eq. (6)
    n0_laplacian: float  # the same at re_laplacian
    n0_gradient: float  # the same at re_gradient
    lam: float  # lambda of eq. (8) at re_laplacian [m^2]
    f0: float  # |F| of eq. (12) for a particle on a flat free surface of the lattice [1/1]
    lattice_neighbours: int  # sites within the neighbour-list radius (for sizing the list)
    # The PPE's density term (n* - n0) / n0: its weight ("mps": eq. (6)'s n itself, at re_density; "wendland":
    # kernels/weight.py `wendland` at re_density_term) and its n0 on the full lattice
    density_term_weight: str = "mps"
    re_density_term: float = 0.0  # [m]; re_density for "mps"
    n0_density_term: float = 0.0
    density_surface_boost: float = 1.0  # the Wendland lattice sum over its part under a flat surface's top row

    @classmethod
    def compute(
        cls, dimensions: int, spacing: float, re_density: float, re_laplacian: float, list_radius: float,
        weight_kind: str = "non_singular", re_gradient: float | None = None, density_term_weight: str = "mps",
        re_density_term: float | None = None,
    ) -> "LatticeConstants":
        """re_gradient: the gradient's and divergence's radius; None, the density's. density_term_weight and
        re_density_term: the PPE density term's measure ("mps" takes eq. (6)'s n at re_density; None: re_density)."""
        off_n = lattice_offsets(spacing, re_density, dimensions)
        n0 = float(weight(np.linalg.norm(off_n, axis=1), re_density, weight_kind).sum())
        re_gradient = re_density if re_gradient is None else re_gradient
        off_g = lattice_offsets(spacing, re_gradient, dimensions)
        n0_g = float(weight(np.linalg.norm(off_g, axis=1), re_gradient, weight_kind).sum())
        off_l = lattice_offsets(spacing, re_laplacian, dimensions)
        d_l = np.linalg.norm(off_l, axis=1)
        w_l = weight(d_l, re_laplacian, weight_kind)
        n0_l = float(w_l.sum())
        lam = float((w_l * d_l**2).sum() / w_l.sum())
        # Flat surface: keep the half-lattice below the particle (last coordinate <= 0).
        half = off_n[off_n[:, -1] <= 1e-12 * spacing]
        d_h = np.linalg.norm(half, axis=1)
        f = (-half / d_h[:, None] * weight(d_h, re_density, weight_kind)[:, None]).sum(axis=0)
        f0 = dimensions / n0 * float(np.linalg.norm(f))
        count = len(lattice_offsets(spacing, list_radius, dimensions))
        boost = 1.0
        if density_term_weight == "mps":
            re_t, n0_t = re_density, n0
        elif density_term_weight == "wendland":
            re_t = re_density if re_density_term is None else re_density_term
            off_t = lattice_offsets(spacing, re_t, dimensions)
            w_t = wendland(np.linalg.norm(off_t, axis=1), re_t)
            n0_t = float(w_t.sum())
            # the row under a flat surface: the lattice's sites up to one spacing above it
            boost = n0_t / float(w_t[off_t[:, -1] <= 1.0000001 * spacing].sum())
        else:
            raise ValueError(f"unknown density term weight {density_term_weight!r}, expected 'mps' or 'wendland'")
        return cls(dimensions, spacing, re_density, re_laplacian, re_gradient, n0, n0_l, n0_g, lam, f0, count,
                   density_term_weight, re_t, n0_t, boost)

    @property
    def surface_coefficient(self) -> float:
        """D/n0 of eq. (12) (the surface's asymmetry vector), at the density radius."""
        return self.dimensions / self.n0

    @property
    def pressure_gradient_coefficient(self) -> float:
        """D/n0 of eq. (5) and the divergence, with n0 at the gradient's radius."""
        return self.dimensions / self.n0_gradient

    @property
    def laplacian_coefficient(self) -> float:
        """2D/(n0 lambda) of eq. (7)."""
        return 2.0 * self.dimensions / (self.n0_laplacian * self.lam)
