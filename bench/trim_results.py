"""Copy a results.h5 without its bulk, to bring it back from the GPU machine (at most a few tens of MB return).

    python bench/trim_results.py RUN/results.h5 OUT.h5 [--keep-frames 12]

Keeps every step diagnostic, gauge and body history and the case; drops the final particle state (`final/`)
and keeps only the last N body snapshot frames (the report's five snapshots need the last period: 9 frames at
frame_interval = 0.1 s and T = 0.8 s).
"""

import argparse

import h5py


def trim(source: str, target: str, keep_frames: int) -> None:
    with h5py.File(source, "r") as f, h5py.File(target, "w") as out:
        for key, value in f.attrs.items():
            out.attrs[key] = value
        for name in f:
            if name in ("final", "bodies"):
                continue
            f.copy(f[name], out, name=name)
        for body in f.get("bodies", {}):
            g, og = f["bodies"][body], out.create_group(f"bodies/{body}")
            for key, value in g.attrs.items():
                og.attrs[key] = value
            for name in g:
                if name != "frames":
                    g.copy(g[name], og, name=name)
            frames = og.create_group("frames")
            for name in (sorted(g["frames"])[-keep_frames:] if keep_frames > 0 else []):
                g["frames"].copy(g["frames"][name], frames, name=name)


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("source")
    p.add_argument("target")
    p.add_argument("--keep-frames", type=int, default=12)
    a = p.parse_args()
    trim(a.source, a.target, a.keep_frames)
