"""Forms of the hull's pressure force evaluated on a saved static-heel run (bench/static_heel.py --save): the held
body's water does not depend on how its force is formed, so every form can be compared on one run's hull
pressures. Each hull (WALL) particle's pressure is carried to its pieces of the outline (as kernels/body.py
hull_force_on_body, sampled at 16 points a spacing) and, in the variants, the free surface's half-spacing offset
rho |g| l0 / 2 is added back.

    python bench/static_heel_forms.py RUN.npz [RUN.npz ...]
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
from scipy.spatial import cKDTree

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from mps_warp.analysis.validation import hydrostatic_heel_moment  # noqa: E402
from mps_warp.case import load_case  # noqa: E402
from mps_warp.kernels.codes import WALL  # noqa: E402
from mps_warp.scene.particles import build_particles  # noqa: E402

CASE = os.path.join(os.path.dirname(HERE), "cases", "static_heel.toml")


def outline_samples(rest, kind, polygon, cog, l0, per=16):
    """Points, outward normals and lengths of the outline's pieces (upright, about the cog) and each one's WALL."""
    poly = np.asarray(polygon, float) - np.asarray(cog, float)
    twice = np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    sign = 1.0 if twice > 0 else -1.0
    walls = np.flatnonzero(kind == WALL)
    tree = cKDTree(rest[walls])
    points, normals, lengths, owners = [], [], [], []
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        e = b - a
        length = float(np.hypot(*e))
        m = int(math.ceil(length / l0 * per))
        pts = a + ((np.arange(m) + 0.5) / m)[:, None] * e
        points.append(pts)
        normals.append(np.tile(sign * np.array([e[1], -e[0]]) / length, (m, 1)))
        lengths.append(np.full(m, length / m))
        owners.append(tree.query(pts)[1])
    return np.concatenate(points), np.concatenate(normals), np.concatenate(lengths), np.concatenate(owners), walls


def main(paths) -> None:
    for path in paths:
        d = np.load(path, allow_pickle=True)
        s = d["summary"][0]
        case = load_case(CASE, list(s.get("overrides", [f"body[0].angle={s['angle']}"])))
        b = build_particles(case).bodies[0]
        l0, rho = case.spacing, case.physics.density
        g = np.array(case.physics.gravity, dtype=float)
        pts, nrm, ds, own, walls = outline_samples(b.rest, b.kind, b.polygon, b.cog, l0)
        c, sn = math.cos(b.angle), math.sin(b.angle)
        rot = np.array([[c, -sn], [sn, c]])
        delta = pts - b.rest[walls][own]
        cross = (pts[:, 0] * nrm[:, 1] - pts[:, 1] * nrm[:, 0]) * ds
        rows = d["rows"]
        held = rows[:, 0] > float(s.get("start", 0.5 * rows[-1, 0])) + 1e-9
        pj = d["p_walls"].astype(np.float64)[held][:, own]
        carried = pj + rho * (delta @ (rot.T @ g))[None, :]
        wet = pj > 0
        offset = 0.5 * rho * float(np.hypot(*g)) * l0
        forms = {
            "hull (as built)": np.where(wet, carried, 0.0),
            "+ offset, min(P_j, offset)": np.where(wet, carried + np.minimum(pj, offset), 0.0),
            "+ offset, per piece max(0, P + offset)": np.where(wet, np.maximum(carried + offset, 0.0), 0.0),
        }
        force, moment = hydrostatic_heel_moment(b.polygon, b.cog, b.angle, 0.3, rho, float(np.hypot(*g)))
        print(f"{s['angle']:g} deg ({os.path.basename(path)}): hydrostatics {force:.2f} N/m, {moment:+.4f} N m/m")
        for name, p in forms.items():
            m = -(p * cross[None, :]).sum(axis=1)
            fy = (-(p[:, :, None] * (nrm * ds[:, None])[None]).sum(axis=1) @ rot.T)[:, 1]
            err = f"{(m.mean() / moment - 1) * 100:+.2f} %" if moment else f"{m.mean():+.4f}"
            print(f"   {name:40s} buoyancy {fy.mean():7.2f} ({fy.mean() / force - 1:+.2%}), moment {m.mean():+.4f} "
                  f"({err}), std {m.std():.4f}")


if __name__ == "__main__":
    main(sys.argv[1:])
