"""Issue 5's accuracy check on stored series: the roll of two runs of a case (docs/data/*_body.npz) compared by
the first harmonic at the wave's frequency, as `mps-warp compare` does for run folders.

    python bench/compare_body_series.py docs/data/rolling_box_diffs_h200_body.npz \
        docs/data/rolling_box_diffs_capture_h200_body.npz --period 0.8 --start 4.49
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from mps_warp.analysis.compare import compare_series


def main(argv=None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("a", help="the plain run's series (A)")
    p.add_argument("b", help="the optimised run's series (B)")
    p.add_argument("--period", type=float, required=True, help="the wave period [s]")
    p.add_argument("--start", type=float, default=0.0, help="compare from this time [s]")
    p.add_argument("--amplitude", type=float, default=0.05)
    p.add_argument("--phase", type=float, default=10.0)
    args = p.parse_args(argv)
    a, b = np.load(args.a), np.load(args.b)
    c = compare_series("roll", a["time"], np.degrees(a["angle"]), b["time"], np.degrees(b["angle"]), args.start,
                       2 * math.pi / args.period)
    ok = c.agrees(args.amplitude, args.phase)
    print(f"roll first harmonic {c.amplitude_a:.4g} deg (A), B/A {c.amplitude_ratio:.4f} "
          f"({100 * (c.amplitude_ratio - 1):+.2f} %), B behind A {c.phase:+.2f} deg, RMS(B - A) {c.rms:.3f} of A's "
          f"amplitude, {c.samples} samples: {'agree' if ok else 'DIFFERENT'} (bounds {100 * args.amplitude:g} %, "
          f"{args.phase:g} deg)")
    return 0 if ok else 4


if __name__ == "__main__":
    raise SystemExit(main())
