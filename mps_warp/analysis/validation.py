"""Post-processing of particle fields: dam-break surge front, still-water level and pressure profile, the water's
packing by columns."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..kernels.codes import FLUID, WALL
from ..scene.polygons import clip_below, polygon_moments, rotate

REFERENCE = Path(__file__).resolve().parent / "data"  # reference data shipped with the package


def surge_front(x: np.ndarray, kind: np.ndarray, n: np.ndarray, n0: float, spacing: float,
                min_density: float = 0.3) -> float:
    """Leading edge of the water along x: the largest x of a fluid particle that is not isolated spray
    (number density >= min_density n0), plus half a spacing (the particle's own extent)."""
    fluid = (kind == FLUID) & (n >= min_density * n0)
    return float(x[fluid, 0].max() + 0.5 * spacing)


def column_packing(x: np.ndarray, spacing: float, x_range: tuple[float, float]) -> tuple[float, float]:
    """A volume measure that does not use the number density: over x_range, in columns of width l0, the fluid
    particles times l0^2 over the columns' wetted area (each column's top particle + l0 / 2, the lattice's rule).

    x: fluid positions (N x 2 or more). Returns (packing, mean column top [m]). On the initial lattice the
    packing is 1; over 1, the particles sit closer than l0: the water has lost volume. A column with no particle
    counts as dry (top 0)."""
    edges = np.arange(x_range[0], x_range[1] + 0.5 * spacing, spacing)
    col = np.digitize(x[:, 0], edges) - 1
    inside = (col >= 0) & (col < len(edges) - 1)
    count = np.bincount(col[inside], minlength=len(edges) - 1)
    top = np.full(len(edges) - 1, -0.5 * spacing)
    np.maximum.at(top, col[inside], x[inside, 1])
    top = top + 0.5 * spacing
    return float(count.sum() * spacing / top.sum()), float(top.mean())


def martin_moyce(quantity: str = "front") -> np.ndarray:
    """Martin & Moyce (1952), n^2 = 2: rows of (T, Z) for the front (T = t sqrt(2g/a), Z = x/a) or (tau, H) for
    the column height (tau = t sqrt(g/a), H = h/(2a))."""
    rows = []
    with open(REFERENCE / "martin_moyce_1952.csv") as f:
        for line in f:
            if line.startswith("#") or line.startswith("quantity"):
                continue
            q, t, v = line.strip().split(",")
            if q == quantity:
                rows.append((float(t), float(v)))
    return np.array(rows)


def hydrostatic_check(solver, window_start: float, progress=None) -> dict:
    """Run a still-water solver to its end time and compare the pressure with rho g (h - y).

    h is the initial water depth (the top of the fluid blocks). Over the window [window_start, end] it
    averages, per initial row of fluid particles (Lagrangian), the pressure and the height; it reports the
    relative error of the bottom fluid row and of the bottom wall (the wall layer under the water, y = -l0/2,
    the pressure the tank's bottom carries), the profile, the drift of the top row and of the fluid's mean height
    (a volume measure), and the largest and RMS fluid speeds.
    """
    case = solver.case
    rho = case.physics.density
    g = float(np.hypot(*case.physics.gravity))
    l0 = case.spacing
    kind = solver.particles.kind
    fluid = kind == FLUID
    y0 = solver.particles.x[:, 1]
    h = max(block.y[1] for block in case.fluid)
    rows = np.round((y0[fluid] - 0.5 * l0) / l0).astype(int)
    nrows = rows.max() + 1
    p_sum = np.zeros(nrows)
    y_sum = np.zeros(nrows)
    x0 = solver.particles.x
    bottom_wall = (kind == WALL) & (np.abs(x0[:, 1] + 0.5 * l0) < 1e-9) & (x0[:, 0] > 0) & (x0[:, 0] < case.tank.width)
    wall_p = 0.0
    samples = 0
    speeds = []
    while solver.time < case.time.end - 1e-9 * case.time.end:
        info = solver.step()
        speeds.append(info.max_velocity)
        if progress:
            progress(info)
        if solver.time >= window_start:
            p_all = solver.initial_order(solver.state.p.numpy())
            p = p_all[fluid]
            y = solver.initial_order(solver.state.x.numpy())[fluid, 1]
            p_sum += np.bincount(rows, p, nrows)
            y_sum += np.bincount(rows, y, nrows)
            wall_p += p_all[bottom_wall].mean()
            samples += 1
    per_row = np.bincount(rows, minlength=nrows) * samples
    p_mean, y_mean = p_sum / per_row, y_sum / per_row
    exact = rho * g * (h - y_mean)
    v = solver.initial_order(solver.state.v.numpy())[fluid]
    y_end = solver.initial_order(solver.state.x.numpy())[fluid, 1]
    return {
        "depth": h,
        "bottom_error": float(p_mean[0] / exact[0] - 1.0),
        "bottom_wall_error": float(wall_p / samples / (rho * g * (h + 0.5 * l0)) - 1.0),
        "profile_y": y_mean, "profile_p": p_mean, "profile_exact": exact,
        "top_row_drift": float(y_mean[-1] - y0[fluid][rows == nrows - 1].mean()),
        "mean_height_drift": float(y_end.mean() - y0[fluid].mean()),
        "max_velocity": float(max(speeds[len(speeds) // 2:])),
        "rms_velocity": float(np.sqrt((v**2).sum(axis=1).mean())),
        "samples": samples,
    }


def dam_break_front(solver, T_end: float, progress=None) -> np.ndarray:
    """Run a dam-break solver to the non-dimensional time T_end = t sqrt(2 g / a) and return rows (T, Z) of the
    surge front after every step, Z = x_front / a, with a the initial column width (first fluid block)."""
    case = solver.case
    a = case.fluid[0].x[1] - case.fluid[0].x[0]
    g = float(np.hypot(*case.physics.gravity))
    scale = np.sqrt(2 * g / a)
    rows = []
    while solver.time * scale < T_end and solver.time < case.time.end - 1e-9 * case.time.end:
        info = solver.step()
        if progress:
            progress(info)
        st = solver.state
        front = surge_front(st.x.numpy(), st.kind.numpy(), st.n.numpy(), solver.lattice.n0, case.spacing)
        rows.append((solver.time * scale, front / a))
    return np.array(rows)


def compare_front(front: np.ndarray, T_max: float = 2.5) -> dict:
    """Front against Martin & Moyce for T <= T_max: relative errors at the measured times, the front speed dZ/dT
    fitted over T in [1.4, T_max] for both, and the time shift that best aligns the two curves."""
    mm = martin_moyce("front")
    mm = mm[mm[:, 0] <= T_max]
    sim = np.interp(mm[:, 0], front[:, 0], front[:, 1])
    late = mm[:, 0] >= 1.4
    speed_mm = np.polyfit(mm[late, 0], mm[late, 1], 1)[0]
    sel = (front[:, 0] >= 1.4) & (front[:, 0] <= T_max)
    speed_sim = np.polyfit(front[sel, 0], front[sel, 1], 1)[0]
    shifts = np.linspace(-0.5, 0.8, 131)
    misfit = [np.mean((np.interp(mm[:, 0] - s, front[:, 0], front[:, 1]) - mm[:, 1]) ** 2) for s in shifts]
    shift = float(shifts[int(np.argmin(misfit))])
    aligned = np.interp(mm[:, 0] - shift, front[:, 0], front[:, 1])
    return {"T": mm[:, 0], "Z_mm": mm[:, 1], "Z_sim": sim, "relative_error": sim / mm[:, 1] - 1,
            "speed_mm": float(speed_mm), "speed_sim": float(speed_sim), "time_shift": shift,
            "aligned_error": aligned / mm[:, 1] - 1}


def hydrostatic_heel_moment(polygon: np.ndarray, cog, angle: float, level: float, rho: float, g: float):
    """Buoyancy force [N/m] and its moment about cog [N m/m] on a polygon (upright outline) turned by `angle`
    [rad] about cog, in still water with its surface at y = level: rho g times the submerged area, acting
    upwards at the submerged area's centroid."""
    cog = np.asarray(cog, dtype=float)
    turned = cog + rotate(np.asarray(polygon, dtype=float) - cog, angle)
    wet = clip_below(turned, level)
    if len(wet) < 3:
        return 0.0, 0.0
    area, centroid, _ = polygon_moments(wet)
    force = rho * g * area
    return force, (centroid[0] - cog[0]) * force
