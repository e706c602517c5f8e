"""Rebuild a sweep's folder here from what a GPU call brought back, so that `mps-warp report` runs on it.

    python bench/rebuild_sweep.py SWEEP.toml OUT --table sweep.csv --results DIR [--set KEY=VALUE ...]

The manifest is the one `mps-warp sweep SWEEP.toml --set ...` writes (the sweep file's [run] options; the members'
folders and overrides come out the same); the table is the device's sweep.csv; DIR holds the members' trimmed results
as NNN.h5 (bench/trim_results.py, named by the member's index), each copied to members/<folder>/results.h5.
"""

import argparse
import shutil
import sys
from pathlib import Path

from mps_warp.sweep import load_sweep, start_folder
from mps_warp.io.sweep_table import MEMBERS, TABLE


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep")
    ap.add_argument("out")
    ap.add_argument("--table", required=True, help="the device's sweep.csv")
    ap.add_argument("--results", required=True, help="folder of NNN.h5, the members' trimmed results")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    sweep = load_sweep(args.sweep, args.set)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start_folder(sweep, out)  # the manifest `mps-warp sweep SWEEP.toml --set ...` writes
    shutil.copy(args.table, out / TABLE)
    found = 0
    for m in sweep.members:
        source = Path(args.results) / f"{m.index:03d}.h5"
        if source.exists():
            (out / MEMBERS / m.folder).mkdir(parents=True, exist_ok=True)
            shutil.copy(source, out / MEMBERS / m.folder / "results.h5")
            found += 1
    print(f"{out}: {found} of {len(sweep.members)} members' results")
    return 0


if __name__ == "__main__":
    sys.exit(main())
