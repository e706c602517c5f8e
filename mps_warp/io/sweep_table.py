"""A sweep's files in its folder: the manifest (sweep.json: the sweep file's text and its resolved members) and the
table (sweep.csv: one row per ended member, its varied keys, status, wall time and headline figures)."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

MANIFEST = "sweep.json"
TABLE = "sweep.csv"
MEMBERS = "members"
BASE_COLUMNS = ("index", "folder", "status", "message", "wall_time_s", "steps", "particle_steps_per_second", "device")
TEXT_COLUMNS = ("folder", "status", "message", "device")


def is_sweep(folder: str | Path) -> bool:
    return (Path(folder) / MANIFEST).exists()


def read_manifest(folder: str | Path) -> dict:
    return json.loads((Path(folder) / MANIFEST).read_text())


def write_manifest(folder: Path, manifest: dict) -> None:
    write_atomic(folder / MANIFEST, json.dumps(manifest, indent=1))


def write_table(folder: Path, varied: list[str], rows: dict) -> None:
    """sweep.csv: one row per ended member, in member order, the varied keys after index and folder (atomic)."""
    base = ["index", "folder", *varied, *BASE_COLUMNS[2:]]
    extra = sorted({k for r in rows.values() for k in r if k not in base})
    tmp = folder / (TABLE + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=base + extra, extrasaction="ignore")
        writer.writeheader()
        for i in sorted(rows):
            writer.writerow(rows[i])
    os.replace(tmp, folder / TABLE)


def read_table(folder: str | Path) -> list[dict]:
    """sweep.csv's rows (numbers as floats where they parse); [] if there is none yet."""
    path = Path(folder) / TABLE
    if not path.exists():
        return []
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            parsed = {}
            for k, v in row.items():
                if k in TEXT_COLUMNS:
                    parsed[k] = v
                    continue
                try:
                    parsed[k] = float(v)
                except (TypeError, ValueError):
                    parsed[k] = v
            out.append(parsed)
    return out


def write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
