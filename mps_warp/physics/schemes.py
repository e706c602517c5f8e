"""The case's choices of operators as the kernels' parameter structs: each operator's support (radius, weight,
coefficient), the pressure gradient's form, the free-surface rule and the shifting's parameters. Made once per
solver from the case and its lattice constants; the kernels take them whole (kernels/weight.py `Support`,
kernels/operators.py `GradientScheme`, kernels/surface.py `SurfaceRule`, kernels/shifting.py `Shifting`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..kernels.codes import CORRECTIONS, GRADIENTS, SURFACE_METHODS, WEIGHTS
from ..kernels.operators import GradientScheme
from ..kernels.shifting import Shifting
from ..kernels.surface import SurfaceRule
from ..kernels.weight import Support


def support(re: float, weight_kind: int, coefficient: float = 1.0) -> Support:
    s = Support()
    s.re = float(re)
    s.weight_kind = int(weight_kind)
    s.coefficient = float(coefficient)
    return s


@dataclass
class Schemes:
    """Every operator's parameters for one case."""

    density: Support  # number density (6) at re_density
    surface: Support  # the asymmetry vector (12) at re_density, D/n0
    gradient: Support  # gradient (5) and divergence at re_gradient, D/n0 (at that radius)
    laplacian: Support  # Laplacian (7) at re_laplacian, 2D/(n0 lambda)
    viscosity: Support  # nu times the Laplacian
    shifting_support: Support  # the shift's concentration gradient at re_density, D/n0
    gradient_scheme: GradientScheme
    surface_rule: SurfaceRule
    shifting: Shifting

    @classmethod
    def of(cls, case, lattice) -> "Schemes":
        L, mps, l0 = lattice, case.mps, case.spacing
        wk = WEIGHTS[mps.weight]
        g = float(math.hypot(*case.physics.gravity))
        scheme = GradientScheme()
        scheme.form = GRADIENTS[mps.gradient]
        scheme.dummies_have_pressure = int(case.walls.dummy_pressure in ("wall", "hydrostatic"))
        scheme.corrected = CORRECTIONS[mps.gradient_correction]
        scheme.cap = float(case.physics.density * g * mps.repulsion_cap * l0)  # P_cap = rho |g| repulsion_cap l0
        c = case.surface
        rule = SurfaceRule()
        rule.method = SURFACE_METHODS[c.method]
        rule.n0 = L.n0
        rule.low, rule.high = (c.beta, c.beta) if c.method == "density" else (c.lower, c.upper)
        rule.alpha = c.alpha * L.f0
        sh = case.shifting
        shifting = Shifting()
        shifting.strength = sh.coefficient * l0
        shifting.near_surface = sh.near_surface * L.n0
        shifting.max_shift = sh.max_displacement * l0
        shifting.minimum_speed = sh.minimum_speed
        return cls(density=support(L.re_density, wk), surface=support(L.re_density, wk, L.surface_coefficient),
                   gradient=support(L.re_gradient, wk, L.pressure_gradient_coefficient),
                   laplacian=support(L.re_laplacian, wk, L.laplacian_coefficient),
                   viscosity=support(L.re_laplacian, wk, case.physics.viscosity * L.laplacian_coefficient),
                   shifting_support=support(L.re_density, wk, L.surface_coefficient),
                   gradient_scheme=scheme, surface_rule=rule, shifting=shifting)
