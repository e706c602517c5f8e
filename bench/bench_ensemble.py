"""Many scenes on one GPU: the throughput of N members stepped together (a CUDA stream each; io/ensemble.py's pipelined
schedule, or rounds with a barrier: --schedule) against one solo run, and each member's answers against its solo
run.

    python bench/bench_ensemble.py --device cuda --case cases/rolling_box.toml --members 1,2,4,8,16 --steps 200

The members are the case at wave periods spread over --periods (e.g. 0.6-1.4 s), made once for the largest N (the
device memory a member takes, from the device's free memory before and after); for each N the first N of them are
stepped --warmup rounds (the first plain, the second captured), then --steps rounds timed, each schedule in turn;
the table gives particle-steps per second and the speed-up over the solo run (the case at T = 0.8 s on the device's
default stream, timed the same way).
--check S: afterwards S members of the largest N are compared with solo runs of their cases over the same steps,
field by field (on one device the same solver code gives the same numbers: bit for bit is expected).
"""

from __future__ import annotations

import argparse
import datetime
import time

import numpy as np
import warp as wp

import mps_warp  # noqa: F401  (quiets Warp's log)
from mps_warp.case import load_case
from mps_warp.physics.solver import Solver

FIELDS = ("x", "v", "p")


def free_memory(device) -> int:
    wp.synchronize_device(device)
    return int(wp.get_device(device).free_memory) if device.is_cuda else 0


def make(case_path, overrides, periods, device, streams: bool):
    solvers = []
    for period in periods:
        case = load_case(case_path, overrides + [f"wavemaker.period={period}"])
        stream = wp.Stream(device) if (streams and device.is_cuda) else None
        solvers.append(Solver(case, device, stream=stream))
    return solvers


def rounds(solvers, n: int) -> None:
    """n rounds with a barrier: every member's step queued, then every one completed."""
    for _ in range(n):
        for s in solvers:
            s.begin_step()
        for s in solvers:
            s.end_step()


def pipelined(solvers, n: int) -> None:
    """n steps of each member as io/ensemble.py's run_together steps them: a member's next step is queued as soon
    as its last one has been completed."""
    for s in solvers:
        s.begin_step()
    for r in range(n):
        for s in solvers:
            s.end_step()
            if r < n - 1:
                s.begin_step()


SCHEDULES = {"rounds": rounds, "pipelined": pipelined}


def timed(solvers, warmup: int, steps: int, schedule: str = "pipelined") -> float:
    SCHEDULES[schedule](solvers, warmup)
    wp.synchronize_device(solvers[0].device)
    t0 = time.perf_counter()
    SCHEDULES[schedule](solvers, steps)
    wp.synchronize_device(solvers[0].device)
    return time.perf_counter() - t0


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cuda")
    p.add_argument("--case", default="cases/rolling_box.toml")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--members", default="1,2,4,8")
    p.add_argument("--periods", default="0.6,1.4", help="the members' wave periods spread over LOW,HIGH [s]")
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--warmup", type=int, default=10)
    p.add_argument("--schedule", default="pipelined", help="comma-separated: pipelined (the sweep's) and/or rounds "
                   "(a barrier after every round, the sweep's until 2026-12-24), timed alternately for each N")
    p.add_argument("--check", type=int, default=2, help="members of the largest N compared with solo runs")
    args = p.parse_args(argv)
    device = wp.get_device(args.device)
    name = device.name if device.is_cuda else "CPU (1 thread)"
    overrides = args.overrides + ["time.end=1e3"]
    low, high = (float(v) for v in args.periods.split(","))
    counts = [int(n) for n in args.members.split(",")]

    solo = make(args.case, overrides, [0.8], device, streams=False)
    solo_time = timed(solo, args.warmup, args.steps)
    particles = solo[0].particles.count
    solo_rate = particles * args.steps / solo_time
    print(f"solo ({args.case} at T = 0.8 s, {particles:,} particles, default stream): "
          f"{solo_time / args.steps * 1e3:.3f} ms a step, {solo_rate:,.0f} particle-steps/s", flush=True)
    del solo
    schedules = args.schedule.split(",")
    for schedule in schedules:
        if schedule not in SCHEDULES:
            p.error(f"--schedule {schedule!r}: expected {' or '.join(SCHEDULES)}")
    print("| date | device | members | schedule | ms a round | particle-steps/s | speed-up over solo | "
          "memory a member [MiB] |")
    print("|---|---|---|---|---|---|---|---|")
    largest = max(counts)
    periods = [round(float(v), 4) for v in (np.linspace(low, high, largest) if largest > 1 else [0.8])]
    before = free_memory(device)
    everyone = make(args.case, overrides, periods, device, streams=True)
    memory = (before - free_memory(device)) / largest / 2**20 if device.is_cuda else float("nan")
    for n in counts:
        for schedule in schedules:
            wall = timed(everyone[:n], args.warmup, args.steps, schedule)
            rate = n * particles * args.steps / wall
            print(f"| {datetime.date.today()} | {name} | {n} | {schedule} | {wall / args.steps * 1e3:.3f} | "
                  f"{rate:,.0f} | {rate / solo_rate:.2f} | {memory:.0f} |", flush=True)
    if args.check <= 0:
        return
    for k in sorted({0, largest - 1})[: args.check]:
        # member k (stepped beside the others in every round it took part in) against a solo run of its case
        solvers, steps_taken = everyone, everyone[k].step_count
        alone = make(args.case, overrides, [periods[k]], device, streams=False)[0]
        for _ in range(steps_taken):
            alone.step()
        diffs = {f: float(np.abs(getattr(solvers[k].state, f).numpy() - getattr(alone.state, f).numpy()).max())
                 for f in FIELDS}
        bodies = [b.q.copy() for b in solvers[k].bodies], [b.q.copy() for b in alone.bodies]
        same = all(v == 0.0 for v in diffs.values()) and all(np.array_equal(a, b) for a, b in zip(*bodies))
        print(f"member {k} (T = {periods[k]} s) against its solo run after {steps_taken} steps: "
              + ", ".join(f"max |d{f}| {v:.3g}" for f, v in diffs.items())
              + f"; body pose {'identical' if same else 'DIFFERENT'}: {'bit for bit' if same else 'NOT identical'}",
              flush=True)


if __name__ == "__main__":
    main()
