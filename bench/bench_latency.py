"""The cost of one dependent kernel launch inside a CUDA graph: the latency floor of a step made of many short
kernels (bench/NOTES.md, issue 5).

    python bench/bench_latency.py --device cuda

A chain of `--launches` launches of one kernel, each reading and writing an array of n float32 (so each launch
depends on the one before), is captured once and replayed; the time per launch is the replay time over the chain's
length. n = 1 gives the pure launch latency, larger n adds the pass over memory. Also timed: a chain of the same
kernels launched plainly (no graph), and a graph whose chain sits inside `wp.capture_while` (as the CG loop does).
On the CPU there is no graph: the plain chain is timed alone.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import warp as wp


@wp.kernel
def bump(a: wp.array(dtype=wp.float32)):
    i = wp.tid()
    a[i] = a[i] * 0.5 + 1.0


@wp.kernel
def count_down(left: wp.array(dtype=wp.int32)):
    left[0] = left[0] - 1


def chain(a, launches: int):
    for _ in range(launches):
        wp.launch(bump, dim=a.shape[0], inputs=[a], device=a.device)


def timed(fn, repeats: int) -> float:
    fn()
    wp.synchronize_device()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    wp.synchronize_device()
    return (time.perf_counter() - t0) / repeats


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device", default="cuda")
    p.add_argument("--sizes", default="1,20000,200000,800000")
    p.add_argument("--launches", type=int, default=400)
    p.add_argument("--repeats", type=int, default=20)
    args = p.parse_args(argv)
    wp.init()
    device = wp.get_device(args.device)
    name = wp.get_cuda_device(device.ordinal).name if device.is_cuda else "cpu"
    print(f"device {name}, warp {wp.config.version}, chain of {args.launches} dependent launches")
    print("| n | plain us/launch | graph us/launch | graph in capture_while us/launch |")
    print("|---|---|---|---|")
    with wp.ScopedDevice(device):
        for n in (int(s) for s in args.sizes.split(",")):
            a = wp.array(np.ones(n, dtype=np.float32), device=device)
            plain = timed(lambda: chain(a, args.launches), max(1, args.repeats // 4)) / args.launches * 1e6
            graph = looped = float("nan")
            if device.is_cuda:
                with wp.ScopedCapture(device) as cap:
                    chain(a, args.launches)
                graph = timed(lambda: wp.capture_launch(cap.graph), args.repeats) / args.launches * 1e6
                left = wp.zeros(1, dtype=wp.int32, device=device)
                body_launches = args.launches // 10

                def body():
                    chain(a, body_launches)
                    wp.launch(count_down, dim=1, inputs=[left], device=device)

                with wp.ScopedCapture(device) as cap2:
                    wp.capture_while(left, body)

                def replay():
                    left.fill_(10)
                    wp.capture_launch(cap2.graph)

                looped = timed(replay, args.repeats) / (10 * (body_launches + 1)) * 1e6
            print(f"| {n} | {plain:.2f} | {graph:.2f} | {looped:.2f} |")


if __name__ == "__main__":
    main()
