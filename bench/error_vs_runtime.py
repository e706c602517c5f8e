"""Wave-height error at the 1 m gauge against wall time (issue 3), from docs/error_vs_runtime.csv.

    python bench/error_vs_runtime.py [--csv docs/error_vs_runtime.csv] [--png docs/img/error_vs_runtime.png]

Each row of the CSV is one run of the paper's tank (cases/wave_tank.toml, with --set particles.spacing and
time.dt): spacing, particles, device (the card or CPU named), gradient form, wall time and simulated time, and the
gauge's height and period errors from `mps-warp report` over the steady window. Prints the Markdown table and
writes a log-log plot of |H error| against wall time, one line per device and form.
"""

import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path: str) -> list[dict]:
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if not r["l0"].startswith("#")]
    for r in rows:
        for k in ("l0", "wall_s", "simulated_s", "h_error_pct"):
            r[k] = float(r[k])
        r["t_error_pct"] = float(r["t_error_pct"]) if r["t_error_pct"] else None  # empty: no period (noise)
        r["particles"] = int(r["particles"])
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| l0 [m] | particles | device | gradient | wall [s] | simulated [s] | H error at 1 m | T error | window |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["device"], r["gradient"], -r["l0"])):
        lines.append(f"| {r['l0']:g} | {r['particles']:,} | {r['device']} | {r['gradient']} | {r['wall_s']:.0f} | "
                     f"{r['simulated_s']:g} | {r['h_error_pct']:+.1f} % | "
                     f"{'-' if r['t_error_pct'] is None else format(r['t_error_pct'], '+.1f') + ' %'} | {r['window']} |")
    return "\n".join(lines)


def scheme(r: dict) -> str:
    """The scheme a row belongs to: its gradient text without the parenthesised remark."""
    return r["gradient"].split(" (")[0]


def short_device(r: dict) -> str:
    return "CPU" if r["device"].startswith("CPU") else ("H200" if "H200" in r["device"] else "H100")


def plot(rows: list[dict], path: str) -> None:
    """One colour per scheme; a line through each scheme's points on one kind of device (solid on the CPU, dashed on
    GPUs), so that no line joins a CPU time to a GPU time; the spacing and the device in each point's label."""
    fig, ax = plt.subplots(figsize=(11, 4.8))
    for form in sorted({scheme(r) for r in rows}):
        colour = None
        for gpu in (False, True):
            g = sorted((r for r in rows if scheme(r) == form and (short_device(r) != "CPU") == gpu),
                       key=lambda r: r["wall_s"])
            if not g:
                continue
            line, = ax.loglog([r["wall_s"] for r in g], [abs(r["h_error_pct"]) for r in g], "--" if gpu else "-",
                              alpha=0.6, color=colour, label=None if colour else form)
            colour = line.get_color()
            for r in g:
                ax.plot(r["wall_s"], abs(r["h_error_pct"]), "s" if gpu else "o", color=colour)
                ax.annotate(f"{r['l0']:g} m, {short_device(r)}", (r["wall_s"], abs(r["h_error_pct"])),
                            textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("wall time [s] (to the run's simulated end; circles and solid lines CPU, squares and dashed lines "
                  "GPU)")
    ax.set_ylabel("|wave-height error| at x = 1 m [%]")
    ax.set_title("Paper wave tank (T = 0.8 s, H = 29 mm, h = 0.9 m)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", default="docs/error_vs_runtime.csv")
    ap.add_argument("--png", default="docs/img/error_vs_runtime.png")
    a = ap.parse_args()
    rows = load(a.csv)
    print(table(rows))
    plot(rows, a.png)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
