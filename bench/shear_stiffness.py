"""The elastic shear stiffness that the pressure gradient gives a particle arrangement under a uniform pressure.

    python bench/shear_stiffness.py [--device cpu]

A fluid has none: a uniform pressure exerts no force whatever the arrangement. Eq. (5)'s (P_j + P_i) form does:
its part 2 P_i sum r_ij W / |r_ij|^2 (the repulsion that keeps MPS particles apart) pushes a particle back when its
neighbourhood is sheared. On a square lattice of spacing l0 under a uniform P, displaced by a transverse wave
xi = eps sin(k s) e (e perpendicular to s = x . m, m at an angle to the lattice), the solver's own gradient kernel
gives an acceleration a = -grad P / rho; G = -rho <a . xi> / (k^2 <xi . xi>) is the shear modulus it acts with
(a = (G / rho) d^2 xi / ds^2 for an elastic solid). Printed as G / P for each radius, the eq. (5) form and the
difference form (P_j - P_i), at 0, 22.5 and 45 degrees (a square lattice is not isotropic), with the longitudinal
modulus beside (a compression, which the pressure Poisson equation opposes anyway).

In water this stiffness grows with the depth, P = rho g d, so it is independent of l0 at a fixed re / l0: a
bulk stiffness under a free surface makes gravity waves faster, i.e. longer at a given period. Compare the
wave tank's wavenumber error with re (docs/wave_tank.md, "Dispersion").
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np
import warp as wp

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from mps_warp.kernels import operators as ok  # noqa: E402
from mps_warp.scene.lattice import WEIGHTS, LatticeConstants  # noqa: E402
from mps_warp.physics.neighbours import NeighbourList  # noqa: E402

N = 96  # lattice of N x N
WAVELENGTH = 32  # spacings
EPS = 0.02  # displacement amplitude [l0]


def modulus(device, re: float, form: int, angle: float, transverse: bool, weight: str = "non_singular") -> float:
    l0, rho, pressure = 1.0, 1.0, 1.0
    i, j = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    x0 = np.zeros((N * N, 3))
    x0[:, 0], x0[:, 1] = i.ravel() * l0, j.ravel() * l0
    th = math.radians(angle)
    m = np.array([math.cos(th), math.sin(th), 0.0])
    e = np.array([-math.sin(th), math.cos(th), 0.0]) if transverse else m
    k = 2 * math.pi / (WAVELENGTH * l0)
    xi = EPS * l0 * np.sin(k * (x0 @ m))[:, None] * e[None, :]
    x = x0 + xi
    lat = LatticeConstants.compute(2, l0, re * l0, re * l0, (re + 0.5) * l0, weight)
    nl = NeighbourList(len(x), (re + 0.5) * l0, 120, x.min(0) - l0, x.max(0) + l0, device)
    xa = wp.array(x.astype(np.float32), dtype=wp.vec3, device=device)
    nl.build(xa)
    p = wp.full(len(x), pressure, dtype=float, device=device)
    kind = wp.zeros(len(x), dtype=wp.int32, device=device)
    flags = wp.zeros(len(x), dtype=wp.int32, device=device)
    grad = wp.zeros(len(x), dtype=wp.vec3, device=device)
    wp.launch(ok.pressure_gradient, len(x), inputs=[xa, p, kind, nl.neighbours, nl.count, lat.re_gradient,
                                                    WEIGHTS.index(weight),
                                                    lat.pressure_gradient_coefficient, form, 1,
                                                    ok.CORRECTION_NONE, flags, 0.0, grad], device=device)
    a = -grad.numpy().astype(float) / rho
    margin = re + 2
    inside = ((x0[:, :2] > margin * l0) & (x0[:, :2] < (N - 1 - margin) * l0)).all(axis=1)
    return float(-rho * np.sum((a * xi)[inside]) / (k**2 * np.sum((xi * xi)[inside])) / pressure)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--weight", default="non_singular", choices=WEIGHTS)
    p.add_argument("--radii", type=float, nargs="+", default=[2.1, 3.1, 4.0, 5.0])
    args = p.parse_args()
    wp.init()
    print(f"weight: {args.weight}")
    print("| re [l0] | form | G / P at 0 deg | 22.5 deg | 45 deg | longitudinal / P (0 deg) |")
    print("|---|---|---|---|---|---|")
    for re in args.radii:
        for name, form in (("symmetric (5)", ok.GRADIENT_SYMMETRIC), ("difference", ok.GRADIENT_DIFFERENCE)):
            g = [modulus(args.device, re, form, a, True, args.weight) for a in (0.0, 22.5, 45.0)]
            lon = modulus(args.device, re, form, 0.0, False, args.weight)
            print(f"| {re} | {name} | {g[0]:+.3f} | {g[1]:+.3f} | {g[2]:+.3f} | {lon:+.3f} |")


if __name__ == "__main__":
    main()
