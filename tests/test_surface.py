"""Free-surface flags on a block of particles: the edge rows are surface, the interior is not."""

import numpy as np
import pytest
import warp as wp

from support import lattice_block
from mps_warp.kernels import neighbours as nk
from mps_warp.kernels import surface as sk
from mps_warp.kernels.codes import SURFACE_METHODS
from mps_warp.scene.lattice import LatticeConstants
from mps_warp.kernels.surface import SurfaceRule
from mps_warp.physics.neighbours import NeighbourList
from mps_warp.physics.schemes import support

L0 = 0.01


def flags(device, method, x, low=0.8, high=0.97, alpha=0.9):
    lat = LatticeConstants.compute(2, L0, 2.1 * L0, 4.0 * L0, 4.5 * L0)
    nl = NeighbourList(len(x), 4.5 * L0, 120, x.min(0) - L0, x.max(0) + L0, device)
    xa = wp.array(x.astype(np.float32), dtype=wp.vec3, device=device)
    nl.build(xa)
    n = wp.zeros(len(x), dtype=float, device=device)
    kind = wp.zeros(len(x), dtype=wp.int32, device=device)
    nb = nl.view(xa, kind)
    wp.launch(nk.number_density, len(x), inputs=[nb, support(lat.re_density, 0)], outputs=[n], device=device)
    surface = wp.zeros(len(x), dtype=wp.int32, device=device)
    rule = SurfaceRule()
    rule.method, rule.n0, rule.low, rule.high, rule.alpha = SURFACE_METHODS[method], lat.n0, low, high, alpha * lat.f0
    wp.launch(sk.free_surface, len(x), inputs=[nb, n, support(lat.re_density, 0, lat.surface_coefficient), rule],
              outputs=[surface], device=device)
    return surface.numpy()


@pytest.mark.parametrize("method", ["asymmetry", "density"])
def test_block_edges_are_surface(device, method):
    nx, ny = 14, 12
    x = lattice_block(nx, ny, L0)
    s = flags(device, method, x, high=0.97)
    i = np.round(x[:, 0] / L0 - 0.5).astype(int)
    j = np.round(x[:, 1] / L0 - 0.5).astype(int)
    edge = (i == 0) | (j == 0) | (i == nx - 1) | (j == ny - 1)
    deep = (i >= 2) & (j >= 2) & (i <= nx - 3) & (j <= ny - 3)
    assert s[edge].all(), "every outermost particle is on the surface"
    assert not s[deep].any(), "no particle two or more rows inside is on the surface"


def test_asymmetry_flags_the_second_row_less_than_density(device):
    # With beta near 1 the density criterion (11) also flags the second row (n < n0 there: the 2 l0
    # neighbour is missing); the asymmetry vector (12)-(13) does not, which is why the paper uses it.
    nx, ny = 14, 12
    x = lattice_block(nx, ny, L0)
    j = np.round(x[:, 1] / L0 - 0.5).astype(int)
    i = np.round(x[:, 0] / L0 - 0.5).astype(int)
    second_row = (j == ny - 2) & (i >= 2) & (i <= nx - 3)
    dens = flags(device, "density", x, high=0.995)
    asym = flags(device, "asymmetry", x, low=0.8, high=0.995)
    assert dens[second_row].all()
    assert not asym[second_row].any()
