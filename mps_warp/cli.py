"""Command line: `mps-warp run CASE.toml [--device cpu|cuda|cuda:N] [--out DIR] [--set KEY=VALUE ...]`, `mps-warp sweep
SWEEP.toml`, `check`, `report`, `compare`, `keys`. A thin layer over the Python API (mps_warp/api.py).

Exit status: 0 done, 2 bad input (nothing written), 3 the run stopped (a diagnosis in results.h5), 4 `compare` found
the runs different, 1 other.
"""

from __future__ import annotations

import argparse
import sys

from .errors import CaseError, SimulationError

EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 3


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mps-warp", description="MPS solver for waves and floating bodies (NVIDIA Warp)")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a case")
    run.add_argument("case", nargs="?", help="case file (TOML), e.g. cases/dam_break.toml")
    run.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default cpu; a restart: its device)")
    run.add_argument("--out", default=None, help="output folder (default runs/<case name>)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="override a case key, e.g. --set particles.spacing=0.005 (repeatable)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument("--checkpoint-every", type=int, default=0, metavar="N",
                     help="write DIR/checkpoint.h5 every N steps (atomically), for --restart")
    run.add_argument("--restart", default=None, metavar="DIR",
                     help="continue the stopped or killed run in DIR from its checkpoint (no CASE then)")
    check = sub.add_parser("check", help="validate a case and print its particle counts and time-step limits")
    check.add_argument("case")
    check.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    rep = sub.add_parser("report", help="wave gauges of a finished run against linear theory, or still water's "
                                          "against zero (PNG and figures)")
    rep.add_argument("run", help="output folder of a run (holds results.h5)")
    rep.add_argument("--png", default=None, help="plot file (default RUN/gauges.png)")
    cmp = sub.add_parser("compare", help="compare two runs of a case: gauge and body histories within bounds "
                                         "(exit 4 if they differ)")
    cmp.add_argument("run_a", help="the reference run's folder (e.g. the plain, unoptimised run)")
    cmp.add_argument("run_b", help="the run to check")
    cmp.add_argument("--from", dest="start", type=float, default=None, metavar="T",
                     help="compare from T seconds on (default: the end of the wavemaker's ramp, else 0)")
    cmp.add_argument("--amplitude", type=float, default=0.05, help="bound on |B/A - 1| of each first harmonic")
    cmp.add_argument("--phase", type=float, default=10.0, help="bound on the phase of B behind A [deg]")
    sub.add_parser("keys", help="print the reference of every case key (Markdown)")
    sw = sub.add_parser("sweep", help="run a sweep file: a base case with keys varied, every member a run "
                                      "(docs/sweeps.md)")
    sw.add_argument("sweep", nargs="?", help="sweep file (TOML), e.g. cases/sweeps/roll_rao_coarse.toml")
    sw.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: the sweep file's [run] device, "
                                                   "else cpu)")
    sw.add_argument("--out", default=None, help="the sweep's folder (default runs/<sweep name>)")
    sw.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a key of the base case for every member (repeatable)")
    sw.add_argument("--parallel", type=int, default=None, metavar="N",
                    help="members at once on the device, each on its own CUDA stream (default: the file's, else 1)")
    sw.add_argument("--dask", action="store_true", help="run the members on a local Dask cluster (one worker per "
                                                        "GPU, or CPU workers; needs mps-warp[sweep])")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="submit the members to the Dask scheduler at ADDRESS (e.g. tcp://host:8786)")
    sw.add_argument("--workers", type=int, default=None, metavar="N", help="local Dask cluster: N workers")
    sw.add_argument("--restart", default=None, metavar="DIR", help="continue the interrupted sweep in DIR")
    sw.add_argument("--members", default=None, metavar="LIST", help="run only these members now (indices: 2,3 or "
                    "0-3); the others are left for a later --restart")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "keys":
            from .case.schema import markdown

            print(markdown())
            return 0
        if args.command == "report":
            from .io.sweep_table import is_sweep

            if is_sweep(args.run):
                from .analysis.sweep_report import sweep_report

                sweep_report(args.run, args.png)
                return 0
            from .analysis.report import report

            report(args.run, args.png)
            return 0
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "compare":
            from .analysis.compare import EXIT_DIFFERENT, compare

            agree, _ = compare(args.run_a, args.run_b, args.start, args.amplitude, args.phase)
            return 0 if agree else EXIT_DIFFERENT
        if args.command == "run" and args.restart is not None:
            if args.case is not None or args.overrides or args.out is not None:
                raise CaseError("--restart DIR continues the run in DIR with its own case: give no CASE, --set "
                                "or --out with it")
            from .io.run import restart_run

            restart_run(args.restart, device=args.device, progress=not args.no_progress,
                        checkpoint_every=args.checkpoint_every)
            return 0
        if args.case is None:
            raise CaseError("mps-warp run: give a CASE file (or --restart DIR)")
        from .case import load_case

        case = load_case(args.case, args.overrides)
        if args.command == "check":
            return _check(case)
        from .io.run import run_case

        run_case(case, device=args.device, out=args.out, progress=not args.no_progress,
                 checkpoint_every=args.checkpoint_every)
        return 0
    except CaseError as e:
        print(f"mps-warp: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationError as e:
        print(f"mps-warp: the run stopped: {e}", file=sys.stderr)
        return EXIT_RUN_FAILED


def _sweep(args) -> int:
    from . import api

    if args.restart is not None:
        if args.sweep is not None or args.overrides or args.out is not None:
            raise CaseError("--restart DIR continues the sweep in DIR with its own sweep file: give no SWEEP, --set "
                            "or --out with it")
        rows = api.sweep(args.restart, device=args.device, parallel=args.parallel, dask=args.dask,
                         scheduler=args.scheduler, workers=args.workers, restart=True, progress=not args.no_progress,
                         members=args.members)
    else:
        if args.sweep is None:
            raise CaseError("mps-warp sweep: give a SWEEP file (or --restart DIR)")
        rows = api.sweep(args.sweep, args.out, args.device, args.parallel, args.dask, args.scheduler, args.workers,
                         overrides=args.overrides, progress=not args.no_progress, members=args.members)
    return 0 if all(r["status"] == "complete" for r in rows) else EXIT_RUN_FAILED


def _check(case) -> int:
    from .case.limits import check_time_step, deep_water_warnings, step_limits, velocity_scale
    from .scene.particles import build_particles, fluid_height

    particles = build_particles(case)
    h = fluid_height(particles, case.spacing)
    counts = ", ".join(f"{n:,} {k}" for k, n in particles.counts().items())
    print(f"{case.case.name}: {particles.count:,} particles ({counts})")
    print(f"velocity scale {velocity_scale(case, h):.4g} m/s; dt = {case.time.dt:g} s; limits: "
          + ", ".join(f"{k} {v:.4g} s" for k, v in step_limits(case, h).items()))
    check_time_step(case, h)
    for warning in deep_water_warnings(case, h):
        print(f"warning: {warning}")
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
