"""Still water (cases/hydrostatic.toml) with any case overrides: the test's figures, for trying a scheme.

    python bench/hydrostatic_check.py [--device cpu] [--set KEY=VALUE ...]

Prints the bottom-wall and bottom-row pressure errors against rho g (h - y), the top row's and the mean height's
drift [l0] and the largest and RMS speeds, as tests/test_hydrostatic.py measures them (window 0.5 s to the end).
"""

from __future__ import annotations

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from mps_warp.analysis.validation import hydrostatic_check  # noqa: E402
from mps_warp.case import load_case  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args()
    case = load_case(os.path.join(os.path.dirname(HERE), "cases", "hydrostatic.toml"), args.set)
    r = hydrostatic_check(Solver(case, args.device), window_start=0.5)
    l0 = case.spacing
    print(f"| {' '.join(args.set) or 'as shipped'} | {100 * r['bottom_wall_error']:+.2f} % | "
          f"{100 * r['bottom_error']:+.2f} % | {r['top_row_drift'] / l0:+.2f} | {r['mean_height_drift'] / l0:+.3f} | "
          f"{r['max_velocity']:.3f} | {r['rms_velocity']:.3f} |")


if __name__ == "__main__":
    main()
