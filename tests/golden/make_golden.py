"""Write the golden states of tests/test_golden.py: each shipped CPU case (and the paper-scale cases at a coarse
spacing) for a few steps on one device, stored small (npz). Run from the repository root:

    python tests/golden/make_golden.py [--device cpu] [--only NAME ...]

A golden file is the record of what the code computed when it was written; it is rewritten only when a change
of the numerics is intended (say so in the commit), never to make a failing test pass."""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
from support import GOLDEN_CASES, golden_run  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--device", default="cpu")
    p.add_argument("--only", nargs="*", default=None)
    args = p.parse_args()
    tag = "cpu" if args.device == "cpu" else "cuda"
    for name, (path, overrides, steps) in GOLDEN_CASES.items():
        if args.only and name not in args.only:
            continue
        data = golden_run(path, overrides, steps, args.device)
        out = os.path.join(HERE, f"{name}_{tag}.npz")
        np.savez_compressed(out, **data)
        print(f"{name}: {steps} steps, {data['x'].shape[0]} particles -> {os.path.relpath(out)} "
              f"({os.path.getsize(out) / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
