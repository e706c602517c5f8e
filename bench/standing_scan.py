"""Many closed-tank standing waves on one device at once: where the wave's loss at fine spacings comes from.

    python bench/standing_scan.py --variants bench/standing_variants.txt [--device cuda] [--group 4]
                                  [--periods 6] [--every 10] [--only NAME,NAME] [--save DIR]

Each line of the variants file is `name spacing depth_ratio settle [length=L] [key=value ...]` (# starts a comment):
the standing wave of bench/standing_wave.py (L = 1 m unless given, k a = 0.091) at that spacing (dt = 0.02 sqrt(l0 /
g) unless a time.dt is given), water depth_ratio L deep, `settle` seconds at rest before the mode is given, with the
wave tank's shipped scheme (the [mps], [ppe], [collision] and [shifting] tables of cases/wave_tank.toml) and the
line's keys on top. `--group` tanks are stepped together, each on its own CUDA stream (the ensemble's pipelined
schedule), so that small tanks share a GPU.

Every `--every` steps the fluid's velocity is projected on the mode (as in standing_wave.py) and the fluid's kinetic
energy is summed; the row gives the modal fit (omega error, amplitude / (a omega), damping d [1/s]: the mode's
amplitude decays as e^{-d t}), the kinetic energy left outside the mode at the end (the particles' noise, as a
fraction of the mode's initial energy), and the damping of the whole fluid's kinetic energy from its means over the
first and the last whole period (e^{-2 d_K t}: d_K = d when the mode's energy is lost, d_K < d when it goes into the
particles' noise). A tank that fails (SimulationError) gets a row saying when and why.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import tomllib

import numpy as np
import warp as wp
from scipy.optimize import curve_fit

import mps_warp  # noqa: F401  (quiets Warp's log)
from mps_warp.errors import SimulationError
from mps_warp.scene.particles import FLUID

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from standing_wave import G, make_solver, mode_shape  # noqa: E402

SHIPPED_TABLES = ("mps", "ppe", "collision", "shifting")


def shipped_keys(case_path: str = "cases/wave_tank.toml") -> list[str]:
    """The wave tank's scheme as --set items (its [mps], [ppe], [collision], [shifting] tables)."""
    with open(case_path, "rb") as f:
        raw = tomllib.load(f)
    keys = []
    for table in SHIPPED_TABLES:
        for key, value in raw.get(table, {}).items():
            text = f'"{value}"' if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else value
            keys.append(f"{table}.{key}={text}")
    return keys


def read_variants(path: str) -> list[dict]:
    out = []
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].split()
            if not line:
                continue
            name, spacing, depth, settle, *keys = line
            length = [float(k.split("=", 1)[1]) for k in keys if k.startswith("length=")]
            out.append({"name": name, "spacing": float(spacing), "depth": float(depth), "settle": float(settle),
                        "length": length[-1] if length else 1.0,
                        "keys": [k for k in keys if not k.startswith("length=")]})
    return out


class Tank:
    """One standing wave being stepped, and its samples."""

    def __init__(self, variant: dict, base: list[str], periods: float, device, every: int):
        self.v = variant
        keys = base + variant["keys"]
        stream = wp.Stream(device) if device.is_cuda else None
        self.solver, self.end, self.k, self.omega, self.amplitude = make_solver(
            variant["length"], variant["spacing"], periods, str(device), keys, settle=variant["settle"],
            depth_ratio=variant["depth"], stream=stream)
        self.depth = variant["depth"] * variant["length"]
        self.every, self.samples, self.error, self.count = every, [], "", 0
        self.mass = 1000.0 * variant["spacing"] ** 2
        self.started = time.perf_counter()
        self.wall = 0.0
        self.sample()

    @property
    def done(self) -> bool:
        return bool(self.error) or self.solver.time >= self.end - 1e-9

    def sample(self) -> None:
        s = self.solver
        fluid = s.state.kind.numpy() == FLUID
        x, v = s.state.x.numpy()[fluid].astype(float), s.state.v.numpy()[fluid].astype(float)
        phi_x, phi_y = mode_shape(x, self.k, self.depth)
        norm = np.sum(phi_x**2 + phi_y**2)
        modal = float(np.sum(v[:, 0] * phi_x + v[:, 1] * phi_y) / norm)
        kinetic = 0.5 * self.mass * float(np.sum(v**2))
        potential = self.mass * G * float(np.sum(x[:, 1]))
        self.samples.append((s.time - self.v["settle"], modal, kinetic, 0.5 * self.mass * modal**2 * norm, potential))

    def begin(self) -> None:
        self.solver.begin_step()

    def end_step(self) -> None:
        try:
            self.solver.end_step()
        except SimulationError as e:
            self.error = f"failed at t = {self.solver.time:.3f} s: {str(e).splitlines()[0][:120]}"
            self.wall = time.perf_counter() - self.started
            return
        self.count += 1
        if self.count % self.every == 0 or self.done:
            self.sample()
        if self.done:
            self.wall = time.perf_counter() - self.started

    def row(self) -> dict:
        t, modal, kinetic, mode_kinetic, potential = (np.array(c) for c in zip(*self.samples))
        r = {"name": self.v["name"], "length": self.v["length"], "spacing": self.v["spacing"],
             "depth": self.v["depth"], "settle": self.v["settle"], "keys": " ".join(self.v["keys"]) or "as shipped",
             "particles": int(np.count_nonzero(self.solver.state.kind.numpy() == FLUID)), "wall": self.wall,
             "end": float(t[-1]), "error": self.error}
        period = 2 * math.pi / self.omega
        if t[-1] < 1.5 * period:
            return r | {"fit": False}
        a0 = self.amplitude * self.omega
        try:
            (ma, mb, mw, md), _ = curve_fit(
                lambda t, a, b, w, d: np.exp(-d * t) * (a * np.cos(w * t) + b * np.sin(w * t)), t, modal,
                p0=(a0, 0.0, self.omega, 0.0))
        except RuntimeError:
            return r | {"fit": False}
        # the mode's initial energy: kinetic at the peak, (1/2) m (a omega)^2 sum phi^2 = mode_kinetic[0]
        e0 = mode_kinetic[0]
        noise = (kinetic - mode_kinetic) / e0
        # the whole fluid's kinetic energy, period means of the first and the last whole period: over a period a
        # standing wave holds half its energy as kinetic energy, so this decays as e^{-2 d_K t}; d_K = d when the
        # mode's energy is lost, d_K < d when it goes into the particles' noise
        whole = int(t[-1] // period)
        first = np.mean(kinetic[t < period])
        last = np.mean(kinetic[(t >= (whole - 1) * period) & (t < whole * period)])
        d_kinetic = -math.log(last / first) / (2 * (whole - 1) * period) if whole >= 2 else float("nan")
        return r | {"fit": True, "omega_error": mw / self.omega - 1, "amplitude": math.hypot(ma, mb) / a0,
                    "damping": float(md), "noise_end": float(np.mean(noise[-max(1, len(noise) // 20):])),
                    "d_kinetic": d_kinetic}

    def save(self, folder: str) -> None:
        t, modal, kinetic, mode_kinetic, potential = (np.array(c) for c in zip(*self.samples))
        np.savez(os.path.join(folder, f"standing_{self.v['name']}.npz"), t=t, modal=modal, kinetic=kinetic,
                 mode_kinetic=mode_kinetic, potential=potential)


def format_row(r: dict) -> str:
    head = (f"| {r['name']} | {r['length']:g} | {r['spacing']} | {r['depth']} | {r['settle']:g} | {r['keys']} | "
            f"{r['particles']} | ")
    if not r.get("fit"):
        return head + f"no fit | {r['error'] or 'run too short'} | {r['wall']:.0f} s |"
    return head + (f"{100 * r['omega_error']:+.2f} % | {r['amplitude']:.3f} | {r['damping']:.4f} | "
                   f"{r['d_kinetic']:.4f} | {r['noise_end']:.4f} | {r['error'] or 'ok'} | {r['wall']:.0f} s |")


HEADER = ("| name | L [m] | l0 [m] | depth / L | settle [s] | keys | fluid particles | modal omega error | "
          "modal amplitude | modal damping d [1/s] | kinetic energy's damping d_K [1/s] | noise KE at the end / E0 | "
          "status | wall |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def run_group(variants, base, periods, device, every, save) -> list[dict]:
    tanks = [Tank(v, base, periods, device, every) for v in variants]
    active = [t for t in tanks if not t.done]
    for t in active:
        t.begin()
    while active:
        for t in list(active):
            t.end_step()
            if t.done:
                active.remove(t)
            else:
                t.begin()
    rows = []
    for t in tanks:
        rows.append(t.row())
        if save:
            t.save(save)
        print(format_row(rows[-1]), flush=True)
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--variants", required=True)
    p.add_argument("--device", default="cpu")
    p.add_argument("--group", type=int, default=4, help="tanks stepped together")
    p.add_argument("--periods", type=float, default=6.0)
    p.add_argument("--every", type=int, default=10, help="steps between samples")
    p.add_argument("--only", default="", help="comma-separated names")
    p.add_argument("--save", default="", help="a folder for each tank's series (standing_NAME.npz)")
    a = p.parse_args(argv)
    variants = read_variants(a.variants)
    if a.only:
        names = set(a.only.split(","))
        variants = [v for v in variants if v["name"] in names]
    if a.save:
        os.makedirs(a.save, exist_ok=True)
    device = wp.get_device(a.device)
    base = shipped_keys()
    print(f"# base (cases/wave_tank.toml): {' '.join(base)}; {a.periods:g} periods, device {device.name}")
    print(HEADER, flush=True)
    for i in range(0, len(variants), a.group):
        run_group(variants[i:i + a.group], base, a.periods, device, a.every, a.save)
    return 0


if __name__ == "__main__":
    sys.exit(main())
