"""Still water's mean level at the wave gauges, and what makes it: the paddle held (wavemaker.kind = "none").

    python bench/mean_level.py [--case cases/wave_tank_coarse.toml] [--end 10] [--every 0.05] [--set KEY=VALUE ...]
                               [--gauges 0.5,1.0,1.25,2.0,2.5] [--flat X0,X1]
                               [--out runs/mean_level.npz]

Every `--every` seconds it takes the fluid particles (in their initial order) and measures, in spacings l0:
- maxK: the shipped gauge's rule at the K-th of --gauges (the highest fluid particle within GAUGE_HALF_WIDTH l0
  with n >= GAUGE_MIN_DENSITY n0, plus l0 / 2, less the still-water depth);
- colsK: the same particles' lattice columns (width l0) whose centres lie in that window, the mean of their tops
  (+ l0 / 2 - h): a mean, not a max; cols8_K the same over +-4 l0;
- volK: the water column's volume over +-4 l0 (its particles times l0^2 over the columns' width, - h);
- over the flat part (--flat, default 0.2 m from the paddle to 0.2 m before the beach's toe): packing (the fluid
  particles times l0^2 over the area under the columns' tops; over 1: the water has lost volume), cols_flat (the
  columns' mean top + l0 / 2 - h), top_drift and top_std (the particles that started in the top row, Lagrangian:
  their mean height's drift and their heights' standard deviation; rowR_drift the same for the row R spacings
  under it, R = 1, 2, 4, 8, half the depth and the bottom row), top_surface (the fraction of them flagged as
  surface), top_n (their mean n / n0), n_interior (the mean n of the particles deeper than 4 l0 over its value
  after the first step), count (fluid particles in the tank) and v_rms (the fluid's RMS speed [mm/s], still water's
  spurious flow).
Prints the means over 0-0.5 s, 0.5-1.5 s, 1-5 s and 5 s to the end (a table) and saves the series (--out, .npz).
"""

from __future__ import annotations

import argparse
import os
import sys
import time as _time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from mps_warp.case import load_case  # noqa: E402
from mps_warp.physics.gauges import GAUGE_HALF_WIDTH, GAUGE_MIN_DENSITY  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402
from mps_warp.physics.wavemaker import still_water_depth  # noqa: E402
from mps_warp.scene.particles import FLUID  # noqa: E402


def column_tops(x, y, x0, x1, l0):
    """Top particle of each lattice column (width l0, edges at whole multiples of l0) whose centre lies in
    [x0, x1], and each column's particle count (NaN top where the column holds none)."""
    first, last = int(np.ceil(x0 / l0 - 0.5 - 1e-9)), int(np.floor(x1 / l0 - 0.5 + 1e-9))
    col = np.floor(x / l0).astype(int) - first
    m = last - first + 1
    inside = (col >= 0) & (col < m)
    top = np.full(m, -np.inf)
    np.maximum.at(top, col[inside], y[inside])
    count = np.bincount(col[inside], minlength=m)
    return np.where(np.isfinite(top), top, np.nan), count


def measure(s, case, gauges, flat, top_ids, y_top0, rows_below, n0_interior):
    l0, h = case.spacing, still_water_depth(case)
    n0 = s.lattice.n0
    kind = s.initial_order(s.state.kind.numpy())
    fluid = kind == FLUID
    xy = s.initial_order(s.state.x.numpy())[:, :2]
    n = s.initial_order(s.state.n.numpy())
    surf = s.initial_order(s.state.surface.numpy())
    x, y = xy[:, 0], xy[:, 1]
    dense = fluid & (n >= GAUGE_MIN_DENSITY * n0)
    row = {}
    for k, xg in enumerate(gauges):
        w = np.abs(x - xg) < GAUGE_HALF_WIDTH * l0
        row[f"max{k}"] = ((y[dense & w].max() + 0.5 * l0 - h) / l0) if (dense & w).any() else np.nan
        tops, _ = column_tops(x[dense], y[dense], xg - GAUGE_HALF_WIDTH * l0, xg + GAUGE_HALF_WIDTH * l0, l0)
        row[f"cols{k}"] = (np.nanmean(tops) + 0.5 * l0 - h) / l0
        tops, _ = column_tops(x[dense], y[dense], xg - 4 * l0, xg + 4 * l0, l0)
        row[f"cols8_{k}"] = (np.nanmean(tops) + 0.5 * l0 - h) / l0
        # the volume of the window's column: its particles times l0^2 over its width
        _, count = column_tops(x[fluid], y[fluid], xg - 4 * l0, xg + 4 * l0, l0)
        row[f"vol{k}"] = (count.sum() * l0 / len(count) - h) / l0
    # flat part: columns
    tops, count = column_tops(x[fluid], y[fluid], flat[0], flat[1], l0)
    area = np.nansum(tops + 0.5 * l0)
    row["packing"] = count.sum() * l0 / area
    row["cols_flat"] = (np.nanmean(tops) + 0.5 * l0 - h) / l0
    ytop = y[top_ids]
    row["top_drift"] = (ytop.mean() - y_top0) / l0
    for r, (ids, y0) in rows_below.items():
        row[f"row{r}_drift"] = (y[ids].mean() - y0) / l0
    row["top_std"] = ytop.std() / l0
    row["top_surface"] = float((surf[top_ids] == 1).mean())
    row["top_n"] = float(n[top_ids].mean() / n0)
    interior = fluid & (y < h - 4 * l0) & (x > flat[0]) & (x < flat[1])
    row["n_interior"] = float(n[interior].mean() / n0_interior)
    row["count"] = int(fluid.sum())
    v = s.initial_order(s.state.v.numpy())[:, :2]
    row["v_rms"] = float(np.sqrt((v[fluid] ** 2).sum(axis=1).mean()) * 1e3)  # mm/s: still water's spurious flow
    return row


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", default=os.path.join(os.path.dirname(HERE), "cases", "wave_tank_coarse.toml"))
    p.add_argument("--end", type=float, default=10.0)
    p.add_argument("--every", type=float, default=0.05)
    p.add_argument("--gauges", default="")
    p.add_argument("--flat", default="", help="x0,x1 [m] of the flat part (default: 0.2 m from the walls and the toe)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--out", default="")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args()
    case = load_case(args.case, ["output.vtk=false", "wavemaker.kind=none", f"time.end={args.end}"] + args.set)
    l0, h = case.spacing, still_water_depth(case)
    s = Solver(case, args.device)
    x0 = s.particles.x
    fluid0 = s.particles.kind == FLUID
    right = (case.beach.toe if case.beach.enabled else case.tank.width) - 0.2
    flat = tuple(float(v) for v in args.flat.split(",")) if args.flat else (0.2, right)
    gauges = [float(v) for v in args.gauges.split(",")] if args.gauges else [g.x for g in case.gauge]
    top_ids = np.flatnonzero(fluid0 & (np.abs(x0[:, 1] - (h - 0.5 * l0)) < 1e-6 * l0)
                             & (x0[:, 0] > flat[0]) & (x0[:, 0] < flat[1]))
    y_top0 = x0[top_ids, 1].mean()
    rows_below = {}  # Lagrangian rows r spacings under the top row, to where the volume changes
    depth_rows = round(h / l0)
    for r in (1, 2, 4, 8, depth_rows // 2, depth_rows - 1):
        ids = np.flatnonzero(fluid0 & (np.abs(x0[:, 1] - (h - (r + 0.5) * l0)) < 1e-6 * l0)
                             & (x0[:, 0] > flat[0]) & (x0[:, 0] < flat[1]))
        rows_below[r] = (ids, x0[ids, 1].mean())
    print(f"{case.case.name}: l0 = {l0} m, h = {h} m, {int(fluid0.sum())} fluid particles, flat part {flat} m, "
          f"{len(top_ids)} top-row particles there, gauges {gauges}, dt = {case.time.dt}, end {case.time.end} s",
          flush=True)
    rows, times, shipped = [], [], []
    every = max(1, round(args.every / case.time.dt))
    started = _time.perf_counter()
    n0_interior = None
    while s.time < case.time.end - 1e-9:
        info = s.step()
        shipped.append([info.time] + [g / l0 for g in info.gauges])
        if n0_interior is None:
            kind = s.initial_order(s.state.kind.numpy())
            n = s.initial_order(s.state.n.numpy())
            y = x0[:, 1]
            interior = (kind == FLUID) & (y < h - 4 * l0) & (x0[:, 0] > flat[0]) & (x0[:, 0] < flat[1])
            n0_interior = float(n[interior].mean())
        if s.step_count % every == 0:
            rows.append(measure(s, case, gauges, flat, top_ids, y_top0, rows_below, n0_interior))
            times.append(s.time)
            if len(rows) % 20 == 0:
                r = rows[-1]
                print(f"t = {s.time:.2f} s ({_time.perf_counter() - started:.0f} s): max {r['max0']:+.3f} cols "
                      f"{r['cols0']:+.3f} top drift {r['top_drift']:+.3f} std {r['top_std']:.3f} packing "
                      f"{r['packing']:.4f} n_int {r['n_interior']:.4f}", flush=True)
    t = np.array(times)
    keys = list(rows[0])
    data = {k: np.array([r[k] for r in rows], dtype=float) for k in keys}
    windows = [(0.0, 0.5), (0.5, 1.5), (1.0, 5.0), (5.0, case.time.end + 1)]
    print(f"\nwall {_time.perf_counter() - started:.0f} s, {s.step_count} steps")
    print("| quantity | " + " | ".join(f"{a:g}-{min(b, case.time.end):g} s" for a, b in windows) + " |")
    print("|---|" + "---|" * len(windows))
    for k in keys:
        print(f"| {k} | " + " | ".join(f"{np.nanmean(data[k][(t >= a) & (t < b)]):+.4f}" for a, b in windows) + " |")
    if args.out:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        np.savez(args.out, t=t, shipped=np.array(shipped, dtype=float), gauges=np.array(gauges), l0=l0, **data)


if __name__ == "__main__":
    main()
