"""Probe runs of the paper tank side by side: each gauge's first-harmonic height against linear theory over the same
windows (each gauge's steady window, cut at a common end), as a Markdown table.

    python bench/probe_table.py --end 7.0 shipped=docs/data/wave_tank_shift_probes_h200_gauges.npz:A10_dt0.4 \
        tol1e-8=/tmp/probes/000.h5 ...

A source is a results.h5 (its gauges) or NPZ:PREFIX (arrays PREFIX_time and PREFIX_<gauge name>). The wave and the
windows are those of the case (--case, default cases/wave_tank.toml, with --set KEY=VALUE): only its wave and beach
matter.
"""

import argparse
import sys

import h5py
import numpy as np

from mps_warp.analysis.report import analyse_gauge, steady_window
from mps_warp.case import load_case
from mps_warp.physics.wavemaker import regular_wave


def gauges_of(source: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    if ".npz:" in source:
        path, prefix = source.split(":", 1)
        d = np.load(path)
        names = [k[len(prefix) + 1:] for k in d.files if k.startswith(prefix + "_") and k != prefix + "_time"]
        return d[prefix + "_time"], {n: d[f"{prefix}_{n}"] for n in names}
    with h5py.File(source, "r") as f:
        return f["gauges/time"][:], {n: f["gauges"][n][:] for n in f["gauges"] if n != "time"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", metavar="LABEL=SOURCE")
    ap.add_argument("--end", type=float, required=True, help="the windows' common end [s]")
    ap.add_argument("--case", default="cases/wave_tank.toml")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="the case's keys for the wave, e.g. wavemaker.period=0.6 wavemaker.height=0.0163")
    args = ap.parse_args()
    case = load_case(args.case, args.set)
    wave = regular_wave(case)
    xs = {g.name: g.x for g in case.gauge}
    names = sorted(xs, key=xs.get)
    print("| run | " + " | ".join(f"{xs[n]:g} m" for n in names) + " | mean |")
    print("|---" * (len(names) + 2) + "|")
    for item in args.runs:
        label, source = item.split("=", 1)
        t, gauges = gauges_of(source)
        row = []
        for n in names:
            window = steady_window(case, wave, xs[n], min(args.end, t[-1]))
            if n not in gauges or window[1] - window[0] < wave.period:
                row.append(np.nan)
                continue
            r = analyse_gauge(t, np.asarray(gauges[n], dtype=float), xs[n], wave, window, n)
            row.append(100 * (r.harmonic_height / wave.height - 1))
        cells = " | ".join("" if np.isnan(v) else f"{v:+.1f} %" for v in row)
        print(f"| {label} | {cells} | {np.nanmean(row):+.1f} % |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
