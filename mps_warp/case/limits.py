"""Checks of a case that need only its water's height: the time-step limits (Courant, viscous diffusion, gravity
number), checked before the run, and the advice on a scheme known to fail at the case's depth.

The gravity number dt sqrt(g / l0) bounds the step where the Courant check, which only looks at a velocity
scale, does not: still water (`cases/hydrostatic.toml`, l0 = 0.01 m, velocity_scale 1 m/s) passed the Courant
check at dt = 2 ms (0.063) and blew up at step 18 (bench/extreme.py, docs/extreme.md); the coarse wave tank
blew up at 0.038 and ran at 0.019; every shipped case runs at 0.016-0.031 (the paper: 0.02). Default 0.04."""

from __future__ import annotations

import math

from ..errors import CaseError


def velocity_scale(case, fluid_height: float) -> float:
    """`time.velocity_scale`, or 2 sqrt(g H) for a fluid of height H (the front speed of a dam break, Ritter)."""
    if case.time.velocity_scale > 0:
        return case.time.velocity_scale
    g = math.hypot(*case.physics.gravity)
    return 2.0 * math.sqrt(g * fluid_height)


def step_limits(case, fluid_height: float) -> dict[str, float]:
    """The largest stable dt by each criterion [s]."""
    l0 = case.particles.spacing
    limits = {"courant": case.time.courant * l0 / max(velocity_scale(case, fluid_height), 1e-30)}
    nu = case.physics.viscosity
    limits["diffusion"] = case.time.diffusion_number * l0 * l0 / nu if nu > 0 else math.inf
    g = math.hypot(*case.physics.gravity) + abs(case.tank.sway_amplitude) * (2 * math.pi / case.tank.sway_period) ** 2
    limits["gravity"] = case.time.gravity_number * math.sqrt(l0 / g) if g > 0 else math.inf
    return limits


def check_time_step(case, fluid_height: float) -> None:
    """Refuse a dt above the Courant or diffusion limit, or a neighbour skin too thin for the Courant number."""
    t = case.time
    if case.mps.neighbour_skin < 2.0 * t.courant - 1e-12:
        raise CaseError(f"mps.neighbour_skin = {case.mps.neighbour_skin:g} l0 is too thin for time.courant = "
                        f"{t.courant:g}: a particle pair can close by 2 * courant * l0 in one step; set "
                        f"neighbour_skin >= {2 * t.courant:g}")
    if t.dt > t.end:
        raise CaseError(f"time.dt = {t.dt:g} s is longer than time.end = {t.end:g} s")
    u = velocity_scale(case, fluid_height)
    for name, limit in step_limits(case, fluid_height).items():
        if name == "courant" and t.adaptive:
            continue  # the step follows the measured velocity instead
        if t.dt > limit * (1 + 1e-9):
            if name == "courant":
                why = (f"the Courant limit time.courant * l0 / velocity_scale = {t.courant:g} * "
                       f"{case.particles.spacing:g} / {u:.4g} m/s")
            elif name == "gravity":
                why = (f"the gravity-number limit time.gravity_number * sqrt(l0 / g) = {t.gravity_number:g} * "
                       f"sqrt({case.particles.spacing:g} / {math.hypot(*case.physics.gravity):g})")
            else:
                why = (f"the diffusion limit time.diffusion_number * l0^2 / nu = {t.diffusion_number:g} * "
                       f"{case.particles.spacing:g}^2 / {case.physics.viscosity:g}")
            fix = " or set time.adaptive = true" if name == "courant" else ""
            raise CaseError(f"time.dt = {t.dt:g} s is above {why} = {limit:.4g} s; lower time.dt to at most "
                            f"{limit:.4g} s{fix}")


# The paper's symmetric gradient with a density or gradient radius under the Laplacian's (the usual pair: 2.1 l0 for
# the density and gradient, 4.0 l0 for the Laplacian) blew up in 90 and 225 spacings of water and ran at 45
# (docs/numerics.md): cases deeper than this get a warning at the start.
DEEP_WATER_SPACINGS = 60


def deep_water_warnings(case, fluid_height: float) -> list[str]:
    """Advice printed at the start of a run for a scheme known to fail at the case's depth."""
    mps, rows = case.mps, fluid_height / case.spacing
    smaller = min(mps.re_density, mps.re_gradient)
    if mps.gradient == "symmetric" and smaller < mps.re_laplacian and rows > DEEP_WATER_SPACINGS:
        return [f"the water is {rows:.0f} spacings deep and mps.gradient = 'symmetric' has a density or gradient "
                f"radius under the Laplacian's (re_density {mps.re_density:g}, re_gradient {mps.re_gradient:g}, "
                f"re_laplacian {mps.re_laplacian:g} l0): 2.1 / 2.1 / 4.0 blew up at 90 and 225 spacings "
                f"(docs/numerics.md); one radius (3.1 l0 for all three) ran the paper's 225-spacing tank to 10 s"]
    return []


def check_density_term(case) -> None:
    """ppe.density_surface_row works on the Wendland measure only: refused with ppe.density_weight = 'mps'."""
    ppe = case.ppe
    if ppe.density_surface_row and ppe.density_weight != "wendland":
        raise CaseError(f"ppe.density_surface_row = true needs ppe.density_weight = 'wendland' (it is "
                        f"{ppe.density_weight!r}): the row under the surface is compared on the Wendland measure")
