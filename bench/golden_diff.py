"""How far a device's run of each golden case lies from the CPU golden state (tests/golden/*_cpu.npz): the numbers
behind tests/test_golden.py's CUDA tolerances. Writes the device's own golden files with --write DIR.

    python bench/golden_diff.py --device cuda [--write /tmp/golden_cuda]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tests"))
from support import GOLDEN, GOLDEN_CASES, golden_run, golden_spacing  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--device", default="cuda")
    p.add_argument("--write", default=None)
    args = p.parse_args()
    print("| case | max dx / l0 | max dv / max v | max dp / max p | surface flags differing | CG iterations "
          "(max diff) | bodies (max rel) | gauges (max abs, m) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (path, overrides, steps) in GOLDEN_CASES.items():
        ours = golden_run(path, overrides, steps, args.device)
        with np.load(os.path.join(GOLDEN, f"{name}_cpu.npz")) as f:
            gold = dict(f)
        l0 = golden_spacing(path, overrides)
        dx = float(np.abs(ours["x"] - gold["x"]).max()) / l0
        dv = float(np.abs(ours["v"] - gold["v"]).max()) / max(float(np.abs(gold["v"]).max()), 1e-9)
        dp = float(np.abs(ours["p"] - gold["p"]).max()) / max(float(np.abs(gold["p"]).max()), 1e-9)
        flags = float(np.mean(ours["surface"] != gold["surface"]))
        its = int(np.abs(ours["cg_iterations"] - gold["cg_iterations"]).max())
        body = (float(np.nanmax(np.abs(ours["bodies"] - gold["bodies"]) / np.maximum(np.abs(gold["bodies"]), 1e-9)))
                if gold["bodies"].size else 0.0)
        gauge = float(np.nanmax(np.abs(ours["gauges"] - gold["gauges"]))) if gold["gauges"].size else 0.0
        print(f"| {name} | {dx:.2e} | {dv:.2e} | {dp:.2e} | {flags:.2e} | {its} | {body:.2e} | {gauge:.2e} |",
              flush=True)
        if args.write:
            os.makedirs(args.write, exist_ok=True)
            np.savez_compressed(os.path.join(args.write, f"{name}_cuda.npz"), **ours)


if __name__ == "__main__":
    main()
