"""The static heel at several angles and schemes: the restoring moment against hydrostatics (docs/bodies.md).

    python bench/static_heel.py --angles 0 1 2 5 10 15 20 --scheme symmetric difference [--end 1.0]
                                [--set KEY=VALUE ...] [--save DIR]

For each (scheme, angle) it runs cases/static_heel.toml with the box held at that heel and prints, over the held
interval (the last half of the run unless --hold is given): the mean buoyancy and pressure moment (torque_pressure),
the moment's std over the interval, the standard error of its mean from batch means (10 batches), hydrostatics
(mps_warp/analysis/validation.py hydrostatic_heel_moment at the still-water level 0.3 m, and at the level measured
from the water's top row away from the box) and the error. --save writes each run's per-step body rows and the
per-particle mean torque over the interval and every step's hull (WALL) pressures (npz; bench/static_heel_forms.py
evaluates other forms of the hull's force on them). Every run also gives the hull's pressure integral of the same
pressures ([[body]].pressure_force = 'hull', kernels/body.py hull_force_on_body), computed after each step from the
hull particles' pressures (exact: the body is held, so the form of its force does not change the water).

Schemes: 'symmetric' (eq. (5), the case as it was until 2026-12-17) and 'difference' (cases/rolling_box.toml's:
the difference gradient with the corrective matrix, shifting coefficient 10 with minimum speed 0.1 m/s, collision
from 0.8 l0, one radius of 3.1 l0), 'case' (the case file as it is).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from mps_warp.analysis.validation import hydrostatic_heel_moment  # noqa: E402
from mps_warp.case import load_case  # noqa: E402
from mps_warp.errors import SimulationError  # noqa: E402
from mps_warp.kernels.codes import FLUID, WALL  # noqa: E402
from mps_warp.physics.schemes import support  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402
from mps_warp.kernels import body as bk  # noqa: E402
import warp as wp  # noqa: E402

CASE = os.path.join(os.path.dirname(HERE), "cases", "static_heel.toml")
SCHEMES = {
    "case": [],
    "symmetric": ["mps.gradient=symmetric", "mps.gradient_correction=none", "shifting.enabled=false",
                  "collision.distance=0.5"],
    "difference": ["mps.gradient=difference", "mps.gradient_correction=all", "shifting.enabled=true",
                   "shifting.coefficient=10", "shifting.minimum_speed=0.1", "collision.distance=0.8"],
}


def batch_sem(series: np.ndarray, batches: int = 10) -> float:
    """Standard error of the mean from the means of `batches` consecutive batches (correlated samples)."""
    n = len(series) // batches
    if n < 2:
        return float("nan")
    means = series[: n * batches].reshape(batches, n).mean(axis=1)
    return float(means.std(ddof=1) / math.sqrt(batches))


def water_level(solver, x: np.ndarray, kind: np.ndarray, away: float = 0.25) -> float:
    """The mean height of the water's top (top particle + l0/2) in l0-wide columns farther than `away` from the
    box's centre and 0.05 m from the side walls."""
    l0 = solver.case.spacing
    fluid = kind == FLUID
    xf = x[fluid]
    cx = solver.bodies[0].q[0]
    sel = (np.abs(xf[:, 0] - cx) > away) & (xf[:, 0] > 0.05) & (xf[:, 0] < solver.case.tank.width - 0.05)
    col = np.floor(xf[sel, 0] / l0).astype(int)
    tops = {}
    for c, y in zip(col, xf[sel, 1]):
        tops[c] = max(tops.get(c, -1.0), y)
    return float(np.mean(list(tops.values())) + 0.5 * l0)


def run_one(angle: float, scheme: str, end: float, hold: float | None, extra: list[str], device: str = "cpu"):
    overrides = SCHEMES[scheme] + [f"body[0].angle={angle}", f"time.end={end}", "output.vtk=false"] + extra
    case = load_case(CASE, overrides)
    s = Solver(case, device)
    b = s.bodies[0]
    start = end / 2 if hold is None else end - hold
    rows, torque_sum, force_sum, samples, levels = [], None, None, 0, []
    hull_rows, p_sum = [], None
    hull_force = wp.zeros(b.count, dtype=wp.vec3, device=s.device)
    hull_torque = wp.zeros(b.count, dtype=wp.vec2, device=s.device)
    no_viscosity = support(1.0, 0, 0.0)
    faces = b.geometry.faces  # the hull's outline pieces, whatever the body's own force form
    face_area = wp.array(faces.area.astype(np.float32), dtype=wp.vec3, device=s.device)
    face_offset = wp.array(faces.offset.astype(np.float32), dtype=wp.vec4, device=s.device)
    face_arm = wp.array(faces.arm.astype(np.float32), dtype=wp.vec2, device=s.device)
    slot = s.bodies.slots[0]
    walls = b.geometry.kind == WALL
    p_series = []
    t0 = time.perf_counter()
    failed = ""
    while s.time < end - 1e-9:
        try:
            info = s.step()
        except SimulationError as e:
            failed = str(e)
            break
        rows.append((info.time, *info.bodies[0]))
        pb = s.state.p.numpy()[b.index.numpy()].astype(np.float64)
        # the hull's pressure integral of the same pressures (exact after the step: it reads only the hull's P)
        wp.launch(bk.hull_force_on_body, dim=b.count, device=s.device,
                  inputs=[b.index, s.nlist.view(s.state.x, s.state.kind), s.state.v, s.state.p, face_area,
                          face_offset, face_arm, case.physics.density, no_viscosity,
                          s.upload.device_array, slot, s.bodies.gravity_slot],
                  outputs=[hull_force, hull_torque])
        fh = hull_force.numpy().astype(np.float64).sum(axis=0)
        th = hull_torque.numpy().astype(np.float64).sum(axis=0)
        hull_rows.append((fh[0], fh[1], th[0]))
        p_series.append(pb[walls].astype(np.float32))
        if s.time > start + 1e-9:
            tq = b.particle_torque.numpy().astype(np.float64)
            fc = b.particle_force.numpy().astype(np.float64)
            torque_sum = tq if torque_sum is None else torque_sum + tq
            force_sum = fc if force_sum is None else force_sum + fc
            samples += 1
            p_sum = pb if p_sum is None else p_sum + pb
            if samples % 50 == 1:
                levels.append(water_level(s, s.state.x.numpy(), s.state.kind.numpy()))
    wall = time.perf_counter() - t0
    rows = np.array(rows)
    hull_rows = np.array(hull_rows)
    held = rows[:, 0] > start + 1e-9
    g = b.geometry
    rho, grav = case.physics.density, abs(case.physics.gravity[1])
    force0, moment0 = hydrostatic_heel_moment(g.polygon, g.cog, g.angle, 0.3, rho, grav)
    level = float(np.mean(levels))
    force1, moment1 = hydrostatic_heel_moment(g.polygon, g.cog, g.angle, level, rho, grav)
    m = rows[held, 10]
    fy = rows[held, 8]
    out = dict(angle=angle, scheme=scheme, overrides=overrides, start=start, mean=float(m.mean()), std=float(m.std()), sem=batch_sem(m),
               buoyancy=float(fy.mean()), hydro=moment0, hydro_force=force0, level=level, hydro_level=moment1,
               hydro_force_level=force1, wall=wall, steps=len(rows), particles=s.state.count, failed=failed,
               hull_mean=float(hull_rows[held, 2].mean()), hull_std=float(hull_rows[held, 2].std()),
               hull_sem=batch_sem(hull_rows[held, 2]), hull_force=float(hull_rows[held, 1].mean()))
    extra_data = dict(rows=rows, hull=hull_rows, p_walls=np.array(p_series), p_body=p_sum / max(samples, 1), torque=torque_sum / samples, force=force_sum / samples,
                      rest=g.rest, kind=s.particles.kind[s.particles.body_index[0]],
                      x_end=s.initial_order(s.state.x.numpy()), kind_all=s.particles.kind,
                      p_end=s.initial_order(s.state.p.numpy()), surface_end=s.initial_order(s.state.surface.numpy()))
    return out, extra_data


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--angles", type=float, nargs="+", default=[0, 1, 2, 5, 10, 15, 20])
    p.add_argument("--scheme", nargs="+", default=["symmetric", "difference"], choices=list(SCHEMES))
    p.add_argument("--end", type=float, default=1.0)
    p.add_argument("--hold", type=float, default=None, help="the held interval's length [s] (default: half the run)")
    p.add_argument("--set", action="append", default=[], dest="extra")
    p.add_argument("--save", default=None)
    p.add_argument("--tag", default="")
    p.add_argument("--device", default="cpu")
    a = p.parse_args(argv)
    print("scheme angle | buoyancy hydro | moment std sem | hydro(0.3) err | level hydro(level) err | wall")
    for scheme in a.scheme:
        for angle in a.angles:
            r, data = run_one(angle, scheme, a.end, a.hold, a.extra, a.device)
            err = (r["mean"] / r["hydro"] - 1) * 100 if r["hydro"] else float("nan")
            err1 = (r["mean"] / r["hydro_level"] - 1) * 100 if r["hydro_level"] else float("nan")
            print(f"{scheme} {angle:g} | {r['buoyancy']:.2f} {r['hydro_force']:.2f} | {r['mean']:+.4f} "
                  f"{r['std']:.4f} {r['sem']:.4f} | {r['hydro']:+.4f} {err:+.2f}% | {r['level']:.5f} "
                  f"{r['hydro_level']:+.4f} {err1:+.2f}% | {r['wall']:.0f} s", flush=True)
            herr = (r["hull_mean"] / r["hydro"] - 1) * 100 if r["hydro"] else float("nan")
            print(f"    hull integral: force {r['hull_force']:.2f} moment {r['hull_mean']:+.4f} std {r['hull_std']:.4f} "
                  f"sem {r['hull_sem']:.4f} err {herr:+.2f}% {r['failed']}", flush=True)
            if a.save:
                os.makedirs(a.save, exist_ok=True)
                np.savez_compressed(os.path.join(a.save, f"{scheme}{a.tag}_{angle:g}.npz"), summary=np.array([r]),
                                    **data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
