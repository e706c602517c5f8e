"""Linear potential-flow roll RAO of the 2D "Jung box" (the paper's rolling box), a validation reference.

    python validation/roll_rao_bem.py [--out validation/data/roll_rao_bem.csv] [--quick] [--threads 2]
                                      [--no-convergence]

The body, per metre of width: a rectangular box, beam B = 0.3 m, height 0.1 m, draft 0.05 m (half immersed),
cog on the still-water line at the box centre, 15.0 kg/m, roll inertia about the cog 0.262 kg m^2/m; water
0.9 m deep, rho = 1000 kg/m^3, g = 9.8 m/s^2. Only roll (about the cog) is free; sway (the 2D "surge") and heave
are held. Regular linear beam waves.

What it does (docs/roll_rao_theory.md gives the method and the numbers):

* Capytaine (3D BEM, finite-depth Green function) on a long prismatic box along x, beam along y, in beam seas
  (waves along +y). Capytaine >= 3 has no translational-symmetry / 2D mode any more, so the 2D section is taken
  from two lengths L1 < L2 of the same mesh pattern: X_2D = (X(L2) - X(L1)) / (L2 - L1). The two ends contribute
  the same amount to both bodies and cancel; the raw X(L)/L are written too (convergence file) so the end effect
  and its cancellation can be seen. Both reflection symmetries (xOz, yOz) of the box are used.
* The hull mesh (no lid; the first irregular frequency, 14.6 rad/s or 0.43 s, is below the range) is graded with
  cosine spacing towards the bilge corners and towards the waterline; the panels are uniform along x.
* Hydrostatic roll stiffness by hand, C44 = rho g (B^3/12 - A (z_G - z_B)), and Capytaine's (converges to it
  as 1/ny^2: it integrates the waterplane inertia with one point per bottom panel).
* Checks: the 2D Haskind relation B44 = |F4|^2 / (2 rho g c_g) (symmetric body, per metre, finite depth) at
  every period, and an independent semi-analytic 2D solution (matched eigenfunction expansions for the
  rectangular box in finite depth, roll radiation, excitation by the Haskind integral with phase): see
  roll_coefficients_emm().
* RAO = |F4| / |C44 - w^2 (I + A44) - i w (B44 + B_extra)| per unit wave amplitude [rad/m], and per unit wave
  slope k A (k from w^2 = g k tanh k h). Natural period from C44 = w^2 (I + A44(w)) (A44 interpolated),
  potential-flow damping ratio there, and the linear extra damping that gives the MPS roll-decay logarithmic
  decrement 0.32.

Writes --out (the table), <out stem>_convergence.csv, <out stem>_summary.json and docs/img/roll_rao_theory.png
(--plot). --quick: a coarse mesh and 15 periods, written to validation/data/roll_rao_bem_quick*.csv/json unless
--out is given, no convergence study, no plot unless --plot is given: a smoke test of about half a minute.

Conventions: Capytaine's time factor exp(-i w t). The incident wave is eta = Re(A exp(i (k y - w t))) (y is
the 2D horizontal axis, pointing down-wave; z up); positive roll turns +y towards +z, i.e. it lifts the
down-wave side; the moment is M4(t) = Re(F4 A exp(-i w t)), so F4_phase_deg is how far (in degrees of the wave
period) the moment's maximum lags the crest's passage over the box centre.

Only numpy is needed for roll_rao(), load_bem_table() and the small helpers; scipy for the semi-analytic 2D
solution and the natural period; capytaine (and matplotlib) only for the BEM run itself.
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The paper's box, per metre of width into the page, and the tank.
BEAM = 0.3            # m
HEIGHT = 0.1          # m
DRAFT = 0.05          # m
MASS = 15.0           # kg/m (= rho * B * draft: floats at this draft)
INERTIA = 0.262       # kg m^2/m, about the cog
Z_G = 0.0             # m, cog on the still-water line
DEPTH = 0.9           # m
RHO = 1000.0          # kg/m^3
G = 9.8               # m/s^2
LOG_DECREMENT_MPS = 0.32      # measured MPS roll-decay logarithmic decrement at paper scale
PERIOD_DECAY_MPS = 0.957      # s, measured damped roll-decay period of the MPS code at paper scale
PERIOD_DECAY_EXP = 0.93       # s, the experiment's

# Mesh patterns: (panels across the beam, panels over the draft, panel length along x [m]).
MESHES = {"coarse": (12, 4, 0.1), "medium": (24, 8, 0.1), "fine": (36, 12, 0.0667)}
LENGTHS = (3.0, 6.0)          # m: 10 and 20 beams; the difference removes the end effects
CONVERGENCE_PERIODS = (0.7, 0.9, 1.2)

CSV_COLUMNS = [
    "period_s", "omega_rad_s", "k_1_m", "A44_kgm2_per_m", "B44_Nms_per_m", "F4_abs_Nm_per_m_per_m",
    "F4_phase_deg", "C44_Nm_per_m_per_rad", "rao_deg_per_m", "rao_per_wave_slope",
    "rao_per_wave_slope_damped", "B44_haskind_Nms_per_m", "haskind_residual_pct",
    "A44_emm_kgm2_per_m", "B44_emm_Nms_per_m", "F4_abs_emm_Nm_per_m_per_m", "F4_phase_emm_deg",
]


# ----------------------------------------------------------------------------------------------------------
# Pure numpy helpers (importable without capytaine)
# ----------------------------------------------------------------------------------------------------------

def wavenumber(omega, depth=DEPTH, g=G):
    """Linear wavenumber k [1/m] from w^2 = g k tanh(k h), element-wise (Newton, to round-off)."""
    omega = np.asarray(omega, dtype=float)
    nu = omega ** 2 / g
    if not np.isfinite(depth):
        return nu
    # Start from the explicit approximation of Fenton & McKee and polish with Newton.
    k = nu / np.tanh((nu * depth) ** 0.75) ** (2.0 / 3.0)
    for _ in range(50):
        t = np.tanh(k * depth)
        f = k * t - nu
        df = t + k * depth * (1.0 - t ** 2)
        dk = f / df
        k = k - dk
        if np.all(np.abs(dk) <= 1e-15 * np.abs(k)):
            break
    return k


def group_velocity(omega, depth=DEPTH, g=G):
    """Group velocity c_g = (w / 2k) (1 + 2kh / sinh 2kh) [m/s]."""
    omega = np.asarray(omega, dtype=float)
    k = wavenumber(omega, depth, g)
    if not np.isfinite(depth):
        return omega / (2 * k)
    kh2 = 2 * k * depth
    corr = np.where(kh2 < 700, kh2 / np.sinh(np.minimum(kh2, 700)), 0.0)
    return omega / (2 * k) * (1 + corr)


def hydrostatic_roll_stiffness(beam=BEAM, draft=DRAFT, z_g=Z_G, rho=RHO, g=G):
    """C44 = rho g (B^3/12 - A (z_G - z_B)) [N m/m per rad] of a floating box, per metre (z = 0 at the
    waterline, z_B = -draft/2, A = B draft the submerged area; the mass is rho A)."""
    area = beam * draft
    z_b = -draft / 2
    return rho * g * (beam ** 3 / 12 - area * (z_g - z_b))


def roll_rao(period, A44, B44, F4, C44, inertia, depth, g=G, extra_damping=0.0):
    """Linear roll RAO of a 2D body with only roll free.

    Parameters (per metre of width; arrays broadcast against each other):
      period        wave period T [s]
      A44           roll added inertia [kg m^2/m] at that period
      B44           roll radiation (potential-flow) damping [N m s/m] at that period
      F4            roll wave-excitation moment per unit wave amplitude [N m/m per m]; complex or its modulus
                    (only |F4| is used)
      C44           hydrostatic roll stiffness [N m/m per rad]
      inertia       body roll moment of inertia about the roll axis [kg m^2/m]
      depth         water depth h [m] (np.inf for deep water), only for the wavenumber
      g             gravity [m/s^2]
      extra_damping added linear roll damping [N m s/m], e.g. the viscous part from a decay test; default 0

    Returns (rao_per_amplitude, rao_per_wave_slope), numpy arrays:
      rao_per_amplitude  = |F4| / |C44 - w^2 (I + A44) - i w (B44 + extra_damping)|   [rad per m of wave
                           amplitude], w = 2 pi / T
      rao_per_wave_slope = rao_per_amplitude / k, k from w^2 = g k tanh(k h): roll amplitude [rad] / (k A) [-]

    Multiply by 180/pi for degrees. No capytaine needed.
    """
    period = np.asarray(period, dtype=float)
    omega = 2 * np.pi / period
    k = wavenumber(omega, depth, g)
    imp = (np.asarray(C44, float) - omega ** 2 * (np.asarray(inertia, float) + np.asarray(A44, float))
           - 1j * omega * (np.asarray(B44, float) + np.asarray(extra_damping, float)))
    rao = np.abs(F4) / np.abs(imp)
    return rao, rao / k


def haskind_damping_2d(F4, omega, depth=DEPTH, rho=RHO, g=G):
    """Radiation damping implied by the excitation through the 2D Haskind relation, per metre, for a body
    symmetric about its vertical centre plane (|F| equal for waves from either side):
    B_jj = |F_j|^2 / (2 rho g c_g); in general B_jj = (|F_j^+|^2 + |F_j^-|^2) / (4 rho g c_g).
    Deep water (c_g = g / 2w): B = w |F|^2 / (rho g^2)."""
    return np.abs(F4) ** 2 / (2 * rho * g * group_velocity(omega, depth, g))


def damping_ratio_from_log_decrement(delta):
    """zeta = delta / sqrt(4 pi^2 + delta^2) for a logarithmic decrement delta (successive same-sign peaks)."""
    return delta / math.sqrt(4 * math.pi ** 2 + delta ** 2)


def natural_frequency(omega, A44, C44, inertia):
    """Undamped natural frequency w_n solving C44 = w^2 (I + A44(w)), A44 given on a grid of w (cubic spline).
    Returns (w_n, A44(w_n)). Needs scipy."""
    from scipy.interpolate import CubicSpline
    from scipy.optimize import brentq
    order = np.argsort(omega)
    w, a = np.asarray(omega)[order], np.asarray(A44)[order]
    spl = CubicSpline(w, a)
    f = lambda x: C44 - x ** 2 * (inertia + spl(x))  # noqa: E731
    s = np.sign(f(w))
    idx = np.where(np.diff(s) != 0)[0]
    if len(idx) == 0:
        raise ValueError("natural frequency outside the computed range")
    wn = brentq(f, w[idx[0]], w[idx[0] + 1], xtol=1e-12)
    return wn, float(spl(wn))


def load_bem_table(path):
    """Read the CSV written by this script. Returns a dict: column name -> float numpy array (rows in file
    order, periods ascending), plus "meta": a dict of the 'key = value' pairs of the '#' header lines
    (numbers as floats, else strings: beam_m, inertia_kgm2_per_m, depth_m, C44_hand, natural_period_s,
    extra_damping_Nms_per_m, ...). Columns: see CSV_COLUMNS (units in the names: per metre of width, per metre of wave
    amplitude)."""
    meta = {}
    rows = []
    header = None
    with open(path, newline="") as fh:
        for line in fh:
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                body = s.lstrip("#").strip()
                for part in body.split(";"):
                    if "=" in part:
                        key, val = part.split("=", 1)
                        val = val.strip()
                        try:
                            val = float(val)
                        except ValueError:
                            pass
                        meta[key.strip()] = val
                continue
            if header is None:
                header = next(csv.reader([s]))
                continue
            rows.append([float(v) for v in next(csv.reader([s]))])
    data = np.array(rows, dtype=float).reshape(-1, len(header))
    table = {name: data[:, i].copy() for i, name in enumerate(header)}
    table["meta"] = meta
    return table


# ----------------------------------------------------------------------------------------------------------
# Independent check: semi-analytic 2D solution (matched eigenfunction expansions)
# ----------------------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=4)
def _gauss_legendre(n):
    from scipy.special import roots_legendre
    return roots_legendre(n)


def _evanescent_roots(nu, depth, n):
    """k_m, m = 1..n, of k tan(k h) = -nu (one in each ((m - 1/2) pi / h, m pi / h))."""
    from scipy.optimize import brentq
    roots = np.empty(n)
    for m in range(1, n + 1):
        a = (m - 0.5) * np.pi / depth * (1 + 1e-14)
        b = m * np.pi / depth * (1 - 1e-14)
        roots[m - 1] = brentq(lambda k: k * np.tan(k * depth) + nu, a, b, xtol=1e-14)
    return roots


def roll_coefficients_emm(omega, beam=BEAM, draft=DRAFT, depth=DEPTH, rho=RHO, g=G, n_modes=160, n_quad=1000):
    """Roll added inertia A44 [kg m^2/m], radiation damping B44 [N m s/m] and complex excitation moment F4
    [N m/m per m of wave amplitude] of a 2D rectangular box (roll about the waterline centre) in water of
    finite depth, by matched eigenfunction expansions; independent of the BEM.

    Regions (y >= 0 by antisymmetry): the exterior y > b = B/2 (outgoing wave + n_modes evanescent modes), the
    gap under the box 0 < y < b, -h < z < -draft (a particular solution for the bottom's normal velocity y plus
    cos(m pi (z + h) / d) modes, d = h - draft, about n_modes d / h of them: that ratio converges). Continuity of
    the potential is projected on the gap modes, of the horizontal velocity (with -z on the hull side) on the
    exterior modes. F4 from the Haskind integral -i w rho int_S (phi0 n4 - phi4 dphi0/dn) dS over the whole
    hull, with Capytaine's phi0 = -i g / w cosh k(z+h) / cosh kh exp(i k y), exp(-i w t). Also returns k.
    """
    b = beam / 2
    T = draft
    h = depth
    d = h - T
    nu = omega ** 2 / g
    k = float(wavenumber(omega, h, g))
    N = n_modes
    M = max(4, int(round(N * d / h)))
    km = _evanescent_roots(nu, h, N)
    xg, wg = _gauss_legendre(n_quad)
    zi, wi = -h + (xg + 1) / 2 * d, wg * d / 2            # gap face [-h, -T]
    zt, wt = -T + (xg + 1) / 2 * T, wg * T / 2            # hull side [-T, 0]
    yb, wb = (xg + 1) / 2 * b, wg * b / 2                  # half bottom [0, b]

    def Zmodes(z):
        out = np.empty((N + 1, z.size))
        out[0] = np.cosh(k * (z + h)) / np.cosh(k * h)
        out[1:] = np.cos(np.outer(km, z + h)) / np.cos(km * h)[:, None]
        return out

    Zi, Zt = Zmodes(zi), Zmodes(zt)
    lam = np.arange(M + 1) * np.pi / d
    Ci = np.cos(np.outer(lam, zi + h))
    decay = np.concatenate([[1j * k], -km])                # d/dy of the exterior modes at y = b

    def phip(y, z):
        return (y * (z + h) ** 2 - y ** 3 / 3) / (2 * d)

    def dphip(y, z):
        return ((z + h) ** 2 - y ** 2) / (2 * d)

    nA, nC = N + 1, M + 1
    A = np.zeros((nC + nA, nA + nC), complex)
    r = np.zeros(nC + nA, complex)
    # potential continuity on the gap face, projected on cos(lam_m (z + h))
    A[:nC, :nA] = (Ci * wi) @ Zi.T
    norm_c = (Ci ** 2 * wi).sum(1)
    A[:nC, nA:] = -np.diag(norm_c * np.where(lam == 0, b, 1.0))
    r[:nC] = (Ci * wi) @ phip(b, zi)
    # horizontal velocity on y = b, projected on the exterior modes over [-h, 0]
    normZ = (Zi ** 2 * wi).sum(1) + (Zt ** 2 * wt).sum(1)
    A[nC:, :nA] = np.diag(decay * normZ)
    lam_safe = np.where(lam == 0, 1.0, lam)
    dfac = np.where(lam == 0, 1.0, lam / np.tanh(lam_safe * b))
    A[nC:, nA:] = -(Zi * wi) @ (Ci * dfac[:, None]).T
    r[nC:] = (Zi * wi) @ dphip(b, zi) + (Zt * wt) @ (-zt)
    sol = np.linalg.solve(A, r)
    a, c = sol[:nA], sol[nA:]

    phi_side = a @ Zt                                       # exterior potential on the hull side y = b
    # gap potential on the bottom z = -T, 0 < y < b
    sh = np.sinh(np.outer(lam[1:], yb)) / np.sinh(lam[1:] * b)[:, None]
    phi_bot = phip(yb, -T) + c[0] * yb + (c[1:] * np.cos(lam[1:] * d)) @ sh
    # int phi4 n4 dS over the whole hull (odd phi4, odd n4: twice the right half); n4 = -y bottom, -z side
    I = 2 * ((phi_bot * (-yb) * wb).sum() + (phi_side * (-zt) * wt).sum())
    A44 = -rho * I.real
    B44 = -rho * omega * I.imag
    # Haskind, whole hull
    C = -1j * g / omega
    f = lambda z: np.cosh(k * (z + h)) / np.cosh(k * h)  # noqa: E731
    fz = lambda z: k * np.sinh(k * (z + h)) / np.cosh(k * h)  # noqa: E731
    yy = np.concatenate([-yb[::-1], yb])
    wy = np.concatenate([wb[::-1], wb])
    phi4_b = np.concatenate([-phi_bot[::-1], phi_bot])
    phi0_b = C * f(-T) * np.exp(1j * k * yy)
    S = ((phi0_b * (-yy) - phi4_b * (-C * fz(-T) * np.exp(1j * k * yy))) * wy).sum()   # bottom, n = (0, -1)
    phi0_r = C * f(zt) * np.exp(1j * k * b)
    S += ((phi0_r * (-zt) - phi_side * (1j * k * phi0_r)) * wt).sum()                 # y = +b, n = (1, 0)
    phi0_l = C * f(zt) * np.exp(-1j * k * b)
    S += ((phi0_l * zt - (-phi_side) * (-1j * k * phi0_l)) * wt).sum()                # y = -b, n = (-1, 0)
    F4 = -1j * omega * rho * S
    return A44, B44, F4, k


# ----------------------------------------------------------------------------------------------------------
# Capytaine
# ----------------------------------------------------------------------------------------------------------

def _grid_quads(P, outward):
    n1, n2, _ = P.shape
    V = P.reshape(-1, 3)
    idx = np.arange(n1 * n2).reshape(n1, n2)
    F = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 4)
    nrm = np.cross(V[F[0, 1]] - V[F[0, 0]], V[F[0, 3]] - V[F[0, 0]])
    if np.dot(nrm, outward) < 0:
        F = F[:, ::-1]
    return V, F


def make_box_body(length, ny, nz, dx, beam=BEAM, draft=DRAFT, mass_per_m=MASS):
    """Capytaine FloatingBody: the immersed hull (bottom, two long sides, two ends; no lid) of a box of the
    given length along x, beam along y, draft; only Roll (about x, through the origin = cog on the waterline).
    ny panels across the whole beam (even), nz over the draft, both cosine-graded (towards the bilge corner
    across the beam, towards the corner and the waterline over the draft); panels of about dx along x.
    Built as a quarter mesh with the xOz and yOz reflection symmetries."""
    import capytaine as cpt
    nxh = max(1, int(round(length / 2 / dx)))
    xs = np.linspace(-length / 2, 0.0, nxh + 1)
    s = np.linspace(0.0, 1.0, ny // 2 + 1)
    ys = -beam / 2 + beam / 2 * (1 - np.cos(0.5 * np.pi * s))      # clustered at y = -B/2
    t = np.linspace(0.0, 1.0, nz + 1)
    zs = -draft + draft * 0.5 * (1 - np.cos(np.pi * t))             # clustered at both ends
    Vs, Fs, off = [], [], 0
    for P, out in (
        (np.stack(np.meshgrid(xs, ys, [-draft], indexing="ij"), -1)[:, :, 0, :], (0, 0, -1)),   # bottom
        (np.stack(np.meshgrid(xs, [-beam / 2], zs, indexing="ij"), -1)[:, 0, :, :], (0, -1, 0)),  # side
        (np.stack(np.meshgrid([-length / 2], ys, zs, indexing="ij"), -1)[0], (-1, 0, 0)),        # end
    ):
        V, F = _grid_quads(P, out)
        Vs.append(V)
        Fs.append(F + off)
        off += len(V)
    quarter = cpt.Mesh(np.concatenate(Vs), np.concatenate(Fs), name="quarter_box")
    mesh = cpt.ReflectionSymmetricMesh(cpt.ReflectionSymmetricMesh(quarter, plane="yOz"), plane="xOz",
                                       name=f"box_L{length:g}")
    return cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(only=["Roll"], rotation_center=(0, 0, 0)),
                            center_of_mass=(0, 0, Z_G), mass=mass_per_m * length, name=f"box_L{length:g}")


class BemRunner:
    """Solves roll radiation + beam-sea diffraction for (period, mesh pattern, length), caching the results."""

    def __init__(self, threads=2):
        import capytaine as cpt
        cpt.set_logging("ERROR")
        self.cpt = cpt
        self.solver = cpt.BEMSolver()   # Delhommeau finite-depth Green function, indirect method
        try:                            # capytaine's n_threads needs threadpoolctl; without it, no limit
            import threadpoolctl  # noqa: F401
            self.threads = threads
        except ImportError:
            self.threads = None
        self.bodies = {}
        self.cache = {}
        self.npanels = {}

    def body(self, mesh, length):
        key = (mesh, length)
        if key not in self.bodies:
            ny, nz, dx = MESHES[mesh]
            self.bodies[key] = make_box_body(length, ny, nz, dx)
            self.npanels[key] = int(self.bodies[key].mesh.nb_faces)
        return self.bodies[key]

    def totals(self, period, mesh, length):
        """(A44, B44, F4) of the whole body of that length, F4 = Froude-Krylov + diffraction, complex."""
        key = (round(period, 6), mesh, length)
        if key in self.cache:
            return self.cache[key]
        from capytaine.bem.airy_waves import froude_krylov_force
        cpt = self.cpt
        b = self.body(mesh, length)
        kw = dict(body=b, period=period, water_depth=DEPTH, rho=RHO, g=G)
        pr = cpt.RadiationProblem(radiating_dof="Roll", **kw)
        pd = cpt.DiffractionProblem(wave_direction=np.pi / 2, **kw)
        rr = self.solver.solve(pr, n_threads=self.threads, keep_details=False)
        rd = self.solver.solve(pd, n_threads=self.threads, keep_details=False)
        F = complex(rd.forces["Roll"]) + complex(froude_krylov_force(pd)["Roll"])
        out = np.array([float(rr.added_mass["Roll"]), float(rr.radiation_damping["Roll"]), F], dtype=complex)
        k_cpt = float(pr.wavenumber)
        k_own = float(wavenumber(2 * np.pi / period))
        assert abs(k_cpt / k_own - 1) < 1e-8, (k_cpt, k_own)
        self.cache[key] = out
        return out

    def per_metre(self, period, mesh, lengths=LENGTHS):
        """2D (per metre) values by the difference of two lengths."""
        L1, L2 = lengths
        return (self.totals(period, mesh, L2) - self.totals(period, mesh, L1)) / (L2 - L1)


def capytaine_hydrostatics():
    """Capytaine's C44 per metre: uniform meshes (ny = 12 ... 96 across the beam) and the production mesh."""
    import capytaine as cpt
    cpt.set_logging("ERROR")
    out = {"uniform": []}
    L = 3.0
    for ny in (12, 24, 48, 96):
        m = cpt.mesh_parallelepiped(size=(L, BEAM, DRAFT), center=(0, 0, -DRAFT / 2), resolution=(30, ny, 4),
                                    missing_sides={"top"}, reflection_symmetry=True)
        b = cpt.FloatingBody(mesh=m, dofs=cpt.rigid_body_dofs(only=["Roll"], rotation_center=(0, 0, 0)),
                             center_of_mass=(0, 0, Z_G), mass=MASS * L)
        c = float(b.compute_hydrostatic_stiffness(rho=RHO, g=G).values.squeeze()) / L
        out["uniform"].append({"ny": ny, "C44": c, "volume_per_m": float(b.volume / L),
                               "z_B": float(b.center_of_buoyancy[2])})
    for mesh in ("medium",):
        ny, nz, dx = MESHES[mesh]
        b = make_box_body(L, ny, nz, dx)
        out[mesh] = float(b.compute_hydrostatic_stiffness(rho=RHO, g=G).values.squeeze()) / L
        hs = b.compute_hydrostatics(rho=RHO, g=G)
        out[mesh + "_rho_g_V_GM"] = float(RHO * G * hs["disp_volume"] * hs["transversal_metacentric_height"]) / L
        out[mesh + "_first_irregular_omega"] = float(b.first_irregular_frequency_estimate(g=G))
    return out


def period_grid(quick=False):
    if quick:
        return np.unique(np.round(np.concatenate([np.arange(0.5, 1.5001, 0.1), [0.85, 0.88, 0.92, 0.95]]), 4))
    coarse = np.arange(0.50, 1.5001, 0.05)
    dense = np.arange(0.78, 1.0401, 0.01)
    return np.unique(np.round(np.concatenate([coarse, dense]), 4))


def _pct(a, b):
    return 100.0 * (a / b - 1.0)


def convergence_study(runner, periods, table_mesh):
    """Length and mesh convergence at a few periods; rows for the convergence CSV and a compact summary."""
    rows, summary = [], []
    for T in periods:
        entry = {"period_s": T}
        # length: raw per-metre values and difference estimates, medium mesh
        raw = {}
        for L in (3.0, 6.0, 12.0):
            X = runner.totals(T, table_mesh, L)
            raw[L] = X / L
            rows.append(dict(period_s=T, study="length_raw_per_L", mesh=table_mesh, L1=L, L2="",
                             npanels=runner.npanels[(table_mesh, L)], A44=X[0].real / L, B44=X[1].real / L,
                             F4_abs=abs(X[2]) / L, F4_phase_deg=np.degrees(np.angle(X[2]))))
        d36 = runner.per_metre(T, table_mesh, (3.0, 6.0))
        d612 = runner.per_metre(T, table_mesh, (6.0, 12.0))
        for (L1, L2), d in (((3.0, 6.0), d36), ((6.0, 12.0), d612)):
            rows.append(dict(period_s=T, study="length_difference", mesh=table_mesh, L1=L1, L2=L2,
                             npanels=runner.npanels[(table_mesh, L2)], A44=d[0].real, B44=d[1].real,
                             F4_abs=abs(d[2]), F4_phase_deg=np.degrees(np.angle(d[2]))))
        entry["raw_L6_vs_L12_pct"] = [_pct(raw[6.0][0].real, raw[12.0][0].real), _pct(raw[6.0][1].real, raw[12.0][1].real),
                                      _pct(abs(raw[6.0][2]), abs(raw[12.0][2]))]
        entry["raw_L3_vs_diff_pct"] = [_pct(raw[3.0][0].real, d36[0].real), _pct(raw[3.0][1].real, d36[1].real),
                                       _pct(abs(raw[3.0][2]), abs(d36[2]))]
        entry["diff36_vs_diff612_pct"] = [_pct(d36[0].real, d612[0].real), _pct(d36[1].real, d612[1].real),
                                          _pct(abs(d36[2]), abs(d612[2]))]
        entry["diff36_minus_diff612_phase_deg"] = float(np.degrees(np.angle(d36[2] / d612[2])))
        # mesh: coarse / medium / fine, lengths (3, 6)
        vals = {}
        for mesh in ("coarse", "medium", "fine"):
            d = runner.per_metre(T, mesh)
            vals[mesh] = d
            rows.append(dict(period_s=T, study="mesh", mesh=mesh, L1=3.0, L2=6.0, npanels=runner.npanels[(mesh, 6.0)],
                             A44=d[0].real, B44=d[1].real, F4_abs=abs(d[2]), F4_phase_deg=np.degrees(np.angle(d[2]))))
        entry["medium_vs_fine_pct"] = [_pct(vals["medium"][0].real, vals["fine"][0].real),
                                       _pct(vals["medium"][1].real, vals["fine"][1].real),
                                       _pct(abs(vals["medium"][2]), abs(vals["fine"][2]))]
        entry["coarse_vs_fine_pct"] = [_pct(vals["coarse"][0].real, vals["fine"][0].real),
                                       _pct(vals["coarse"][1].real, vals["fine"][1].real),
                                       _pct(abs(vals["coarse"][2]), abs(vals["fine"][2]))]
        for mesh in ("coarse", "medium", "fine"):
            entry[mesh + "_haskind_residual_pct"] = float(_pct(haskind_damping_2d(vals[mesh][2], 2 * np.pi / T),
                                                               vals[mesh][1].real))
        e = roll_coefficients_emm(2 * np.pi / T)
        entry["emm"] = [e[0], e[1], abs(e[2]), float(np.degrees(np.angle(e[2])))]
        for mesh in ("coarse", "medium", "fine"):
            entry[mesh + "_vs_emm_pct"] = [_pct(vals[mesh][0].real, e[0]), _pct(vals[mesh][1].real, e[1]),
                                           _pct(abs(vals[mesh][2]), abs(e[2]))]
        summary.append(entry)
        print(f"  convergence T = {T} s: L(3,6) vs L(6,12) [A44, B44, |F4|] "
              f"{', '.join(f'{v:+.2f}' for v in entry['diff36_vs_diff612_pct'])} %; medium vs fine "
              f"{', '.join(f'{v:+.2f}' for v in entry['medium_vs_fine_pct'])} %; fine vs EMM "
              f"{', '.join(f'{v:+.2f}' for v in entry['fine_vs_emm_pct'])} %; Haskind residual coarse/medium/fine "
              f"{entry['coarse_haskind_residual_pct']:+.2f}/{entry['medium_haskind_residual_pct']:+.2f}/"
              f"{entry['fine_haskind_residual_pct']:+.2f} %", flush=True)
    return rows, summary


def make_plot(path, T, rao_s, rao_s_d, Tn, dense, coeffs, emm_pts, extra_B):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    Tf, rf, rfd = dense
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.2))
    ax.plot(Tf, rf, "C0-", label="potential flow only")
    ax.plot(Tf, rfd, "C3-", label=f"+ linear damping {extra_B:.3f} N m s/m (log. decrement {LOG_DECREMENT_MPS})")
    ax.plot(T, rao_s, "C0.", ms=4)
    ax.plot(T, rao_s_d, "C3.", ms=4)
    ax.axvline(Tn, color="k", lw=1, ls="-", label=f"natural period {Tn:.3f} s (BEM, undamped)")
    ax.axvline(PERIOD_DECAY_EXP, color="0.5", lw=1, ls="--", label=f"roll-decay period, experiment {PERIOD_DECAY_EXP} s")
    ax.axvline(PERIOD_DECAY_MPS, color="0.5", lw=1, ls=":", label=f"roll-decay period, MPS {PERIOD_DECAY_MPS} s")
    ax.set_xlabel("wave period T [s]")
    ax.set_ylabel("roll amplitude / (k A)  [-]")
    ax.set_title("Jung box, 2D, h = 0.9 m: linear roll RAO (Capytaine)", fontsize=10)
    ax.set_xlim(0.5, 1.5)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.grid(alpha=0.3)
    A44, B44, F4a = coeffs
    ax2.plot(T, A44, "C0.-", ms=4, label="A44 [kg m^2/m]")
    ax2.plot(T, B44, "C1.-", ms=4, label="B44 [N m s/m]")
    ax2.set_xlabel("wave period T [s]")
    ax2.set_ylabel("A44, B44")
    ax3 = ax2.twinx()
    ax3.plot(T, F4a, "C2.-", ms=4, label="|F4| [N m/m per m]")
    ax3.set_ylabel("|F4|")
    Te, Ae, Be, Fe = emm_pts
    ax2.plot(Te, Ae, "ko", mfc="none", ms=5, label="2D eigenfunction solution")
    ax2.plot(Te, Be, "ko", mfc="none", ms=5)
    ax3.plot(Te, Fe, "ko", mfc="none", ms=5)
    h1, l1 = ax2.get_legend_handles_labels()
    h2, l2 = ax3.get_legend_handles_labels()
    ax2.legend(h1 + h2, l1 + l2, fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax2.set_title("hydrodynamic coefficients per metre", fontsize=10)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=None, help="CSV table (default validation/data/roll_rao_bem.csv, "
                   "or validation/data/roll_rao_bem_quick.csv with --quick)")
    p.add_argument("--quick", action="store_true", help="coarse mesh, 15 periods, no convergence study")
    p.add_argument("--threads", type=int, default=2, help="threads for capytaine (default 2)")
    p.add_argument("--no-convergence", action="store_true", help="skip the length / mesh convergence study")
    p.add_argument("--plot", default=None, help="RAO figure (default docs/img/roll_rao_theory.png; none with "
                   "--quick unless given)")
    args = p.parse_args(argv)

    t_start = time.perf_counter()
    import capytaine as cpt
    out = args.out or os.path.join(ROOT, "validation", "data",
                                   "roll_rao_bem_quick.csv" if args.quick else "roll_rao_bem.csv")
    stem = os.path.splitext(out)[0]
    plot = args.plot or (None if args.quick else os.path.join(ROOT, "docs", "img", "roll_rao_theory.png"))
    table_mesh = "coarse" if args.quick else "medium"
    periods = period_grid(args.quick)

    # Hydrostatics
    C44 = hydrostatic_roll_stiffness()
    hyd = capytaine_hydrostatics()
    print(f"capytaine {cpt.__version__}; C44 by hand {C44:.4f} N m/m per rad; capytaine (uniform ny = "
          + ", ".join(f"{u['ny']}: {u['C44']:.4f}" for u in hyd["uniform"])
          + f"; production mesh {hyd['medium']:.4f}); first irregular frequency {hyd['medium_first_irregular_omega']:.2f} rad/s",
          flush=True)

    runner = BemRunner(threads=args.threads)
    res = []
    t0 = time.perf_counter()
    for i, T in enumerate(periods):
        X = runner.per_metre(float(T), table_mesh)
        res.append(X)
        if i % 5 == 0 or i == len(periods) - 1:
            print(f"  [{i + 1}/{len(periods)}] T = {T:.3f} s: A44 {X[0].real:.5f}, B44 {X[1].real:.5f}, "
                  f"|F4| {abs(X[2]):.3f} ({time.perf_counter() - t0:.0f} s)", flush=True)
    t_table = time.perf_counter() - t0
    res = np.array(res)
    omega = 2 * np.pi / periods
    k = wavenumber(omega)
    A44, B44, F4 = res[:, 0].real, res[:, 1].real, res[:, 2]

    # Natural period, damping, extra damping for the MPS decrement
    wn, A44n = natural_frequency(omega, A44, C44, INERTIA)
    Tn = 2 * np.pi / wn
    from scipy.interpolate import CubicSpline
    order = np.argsort(omega)
    spl = {name: CubicSpline(omega[order], v[order]) for name, v in (("A", A44), ("B", B44), ("F", np.abs(F4)))}
    B44n, F4n = float(spl["B"](wn)), float(spl["F"](wn))
    zeta_pot = B44n / (2 * wn * (INERTIA + A44n))
    zeta_mps = damping_ratio_from_log_decrement(LOG_DECREMENT_MPS)
    B_total = 2 * zeta_mps * wn * (INERTIA + A44n)
    B_extra = B_total - B44n
    Td_pot = Tn / math.sqrt(1 - zeta_pot ** 2)
    Td_mps = Tn / math.sqrt(1 - zeta_mps ** 2)

    rao, rao_s = roll_rao(periods, A44, B44, F4, C44, INERTIA, DEPTH, G)
    _, rao_s_d = roll_rao(periods, A44, B44, F4, C44, INERTIA, DEPTH, G, extra_damping=B_extra)
    # dense evaluation with the spline-interpolated coefficients (smooth in omega) for the peaks
    wf = np.linspace(omega.min(), omega.max(), 20001)
    Tf = 2 * np.pi / wf
    raof, raof_s = roll_rao(Tf, spl["A"](wf), spl["B"](wf), spl["F"](wf), C44, INERTIA, DEPTH, G)
    raof_d, raof_s_d = roll_rao(Tf, spl["A"](wf), spl["B"](wf), spl["F"](wf), C44, INERTIA, DEPTH, G,
                                extra_damping=B_extra)
    peaks = {}
    for name, arr in (("per_amplitude_rad_per_m", raof), ("per_wave_slope", raof_s),
                      ("per_amplitude_damped_rad_per_m", raof_d), ("per_wave_slope_damped", raof_s_d)):
        j = int(np.argmax(arr))
        peaks[name] = {"period_s": float(Tf[j]), "value": float(arr[j])}

    # Checks: Haskind and the semi-analytic 2D solution
    B_hask = haskind_damping_2d(F4, omega)
    hask_res = 100 * (B_hask / B44 - 1)
    t1 = time.perf_counter()
    emm = [roll_coefficients_emm(w) for w in omega]
    t_emm = time.perf_counter() - t1
    A_e = np.array([e[0] for e in emm])
    B_e = np.array([e[1] for e in emm])
    F_e = np.array([e[2] for e in emm])
    emm_hask = 100 * (haskind_damping_2d(F_e, omega) / B_e - 1)
    dA, dB, dF = _pct(A44, A_e), _pct(B44, B_e), _pct(np.abs(F4), np.abs(F_e))
    dph = np.degrees(np.angle(F4 / F_e))

    # Convergence
    conv_rows, conv = [], []
    t2 = time.perf_counter()
    if not (args.quick or args.no_convergence):
        conv_rows, conv = convergence_study(runner, CONVERGENCE_PERIODS, table_mesh)
    t_conv = time.perf_counter() - t2

    # Write the table
    os.makedirs(os.path.dirname(out), exist_ok=True)
    L1, L2 = LENGTHS
    ny, nz, dx = MESHES[table_mesh]
    with open(out, "w", newline="") as fh:
        fh.write("# Jung box roll RAO, linear potential flow, 2D, per metre of width, from Capytaine "
                 "(validation/roll_rao_bem.py, docs/roll_rao_theory.md)\n")
        fh.write(f"# beam_m = {BEAM}; height_m = {HEIGHT}; draft_m = {DRAFT}; mass_kg_per_m = {MASS}; "
                 f"inertia_kgm2_per_m = {INERTIA}; z_cog_m = {Z_G}; depth_m = {DEPTH}; rho_kg_m3 = {RHO}; "
                 f"g_m_s2 = {G}; free_dofs = roll\n")
        fh.write("# units: A44 kg m^2/m, B44 N m s/m, F4 N m/m per m of wave amplitude (phase: lag of the moment "
                 "maximum after the crest passes the box centre, time factor exp(-i omega t)), C44 N m/m per rad "
                 "(by hand), rao_deg_per_m roll deg per m of wave amplitude, rao_per_wave_slope roll rad per unit "
                 "k A; rao_per_wave_slope_damped with extra_damping added to B44; *_emm the independent 2D "
                 "eigenfunction solution; cog on the still-water line at the box centre, sway and heave held\n")
        fh.write("# method: 3D BEM, long box in beam seas, per metre from the difference of two lengths, "
                 "X_2D from (X(L2) - X(L1)) / (L2 - L1)\n")
        fh.write(f"# capytaine_version = {cpt.__version__}; L1_m = {L1}; L2_m = {L2}; mesh = {table_mesh}; "
                 f"mesh_ny = {ny}; mesh_nz = {nz}; mesh_dx_m = {dx}; npanels_L2 = {runner.npanels[(table_mesh, L2)]}\n")
        fh.write(f"# C44_hand = {C44:.5f}; natural_period_s = {Tn:.5f}; A44_at_Tn = {A44n:.6f}; "
                 f"B44_at_Tn = {B44n:.6f}; zeta_potential = {zeta_pot:.6f}; log_decrement = {LOG_DECREMENT_MPS}; "
                 f"zeta_decrement = {zeta_mps:.6f}; extra_damping_Nms_per_m = {B_extra:.6f}\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        for i, T in enumerate(periods):
            w.writerow([f"{T:.4f}", f"{omega[i]:.6f}", f"{k[i]:.6f}", f"{A44[i]:.6f}", f"{B44[i]:.6f}",
                        f"{abs(F4[i]):.5f}", f"{np.degrees(np.angle(F4[i])):.3f}", f"{C44:.5f}",
                        f"{np.degrees(rao[i]):.4f}", f"{rao_s[i]:.5f}", f"{rao_s_d[i]:.5f}",
                        f"{B_hask[i]:.6f}", f"{hask_res[i]:.3f}", f"{A_e[i]:.6f}", f"{B_e[i]:.6f}",
                        f"{abs(F_e[i]):.5f}", f"{np.degrees(np.angle(F_e[i])):.3f}"])
    if conv_rows:
        with open(stem + "_convergence.csv", "w", newline="") as fh:
            fh.write("# length and mesh convergence of the per-metre roll coefficients (validation/roll_rao_bem.py); "
                     "study length_raw_per_L: X(L)/L of one body; length_difference: (X(L2)-X(L1))/(L2-L1); "
                     f"mesh: difference (3, 6) m with meshes {MESHES} (panels across beam, over draft, dx m)\n")
            cols = ["period_s", "study", "mesh", "L1", "L2", "npanels", "A44", "B44", "F4_abs", "F4_phase_deg"]
            w = csv.DictWriter(fh, fieldnames=cols, lineterminator="\n")
            w.writeheader()
            for r in conv_rows:
                w.writerow({c: (f"{r[c]:.6g}" if isinstance(r[c], (float, np.floating)) else r[c]) for c in cols})

    def at(T):
        i = int(np.argmin(np.abs(periods - T)))
        return {"period_s": float(periods[i]), "A44": float(A44[i]), "B44": float(B44[i]), "F4_abs": float(abs(F4[i])),
                "F4_phase_deg": float(np.degrees(np.angle(F4[i]))), "rao_deg_per_m": float(np.degrees(rao[i])),
                "rao_per_wave_slope": float(rao_s[i]), "rao_per_wave_slope_damped": float(rao_s_d[i]),
                "haskind_residual_pct": float(hask_res[i]), "emm": [float(A_e[i]), float(B_e[i]), float(abs(F_e[i])),
                                                                    float(np.degrees(np.angle(F_e[i])))]}

    # the MPS rolling-box case (cases/rolling_box.toml): T = 0.8 s, H = 0.029 m
    i8 = int(np.argmin(np.abs(periods - 0.8)))
    case_amp = 0.029 / 2
    rolling_case = {"period_s": float(periods[i8]), "wave_height_m": 0.029,
                    "roll_amplitude_deg_potential": float(np.degrees(rao[i8]) * case_amp),
                    "roll_amplitude_deg_with_extra_damping": float(np.degrees(rao_s_d[i8] * k[i8]) * case_amp)}

    t_total = time.perf_counter() - t_start
    summary = {
        "capytaine_version": cpt.__version__,
        "table": os.path.relpath(out, ROOT),
        "mesh": {"name": table_mesh, "ny_nz_dx": MESHES[table_mesh], "lengths_m": LENGTHS,
                 "npanels": {f"L{L:g}": runner.npanels[(table_mesh, L)] for L in LENGTHS}},
        "n_periods": int(len(periods)),
        "C44_hand": C44, "C44_capytaine": hyd,
        "natural_period_s": Tn, "omega_n": wn, "A44_at_Tn": A44n, "B44_at_Tn": B44n, "F4_abs_at_Tn": F4n,
        "zeta_potential": zeta_pot, "zeta_log_decrement_0.32": zeta_mps, "B_total_for_decrement": B_total,
        "B_extra": B_extra, "damped_period_potential_s": Td_pot, "damped_period_with_decrement_s": Td_mps,
        "peaks": peaks, "rolling_box_case": rolling_case, "at_0.8s": at(0.8), "at_table_point_nearest_Tn": at(Tn),
        "haskind_residual_pct": {"max_abs": float(np.max(np.abs(hask_res))), "mean": float(np.mean(hask_res)),
                                 "range": [float(hask_res.min()), float(hask_res.max())]},
        "emm_self_haskind_residual_pct_max_abs": float(np.max(np.abs(emm_hask))),
        "bem_vs_emm_pct": {"A44": [float(dA.min()), float(dA.max())], "B44": [float(dB.min()), float(dB.max())],
                           "F4_abs": [float(dF.min()), float(dF.max())],
                           "F4_phase_deg": [float(dph.min()), float(dph.max())]},
        "convergence": conv,
        "timing_s": {"total": t_total, "table_bem": t_table, "emm": t_emm, "convergence_bem": t_conv},
        "threads": args.threads,
    }
    with open(stem + "_summary.json", "w") as fh:
        json.dump(summary, fh, indent=1, default=float)

    if plot:
        sel = np.isin(np.round(periods, 4), np.round([0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5], 4))
        make_plot(plot, periods, rao_s, rao_s_d, Tn, (Tf, raof_s, raof_s_d), (A44, B44, np.abs(F4)),
                  (periods[sel], A_e[sel], B_e[sel], np.abs(F_e[sel])), B_extra)

    print(f"C44 = {C44:.4f} N m/m/rad; T_n = {Tn:.4f} s (A44 {A44n:.5f}, B44 {B44n:.5f}, |F4| {F4n:.3f}); "
          f"zeta_pot = {zeta_pot:.4f}; zeta(delta={LOG_DECREMENT_MPS}) = {zeta_mps:.4f}, extra B = {B_extra:.4f} N m s/m")
    print(f"peak RAO per wave slope: {peaks['per_wave_slope']['value']:.3f} at {peaks['per_wave_slope']['period_s']:.4f} s; "
          f"with extra damping {peaks['per_wave_slope_damped']['value']:.3f} at {peaks['per_wave_slope_damped']['period_s']:.4f} s")
    a8 = summary["at_0.8s"]
    print(f"T = 0.8 s: A44 {a8['A44']:.5f}, B44 {a8['B44']:.5f}, |F4| {a8['F4_abs']:.3f} (phase {a8['F4_phase_deg']:.2f} deg), "
          f"RAO {a8['rao_deg_per_m']:.2f} deg/m = {a8['rao_per_wave_slope']:.3f} per slope")
    print(f"Haskind residual {hask_res.min():+.2f} .. {hask_res.max():+.2f} %; BEM vs 2D eigenfunction: A44 "
          f"{dA.min():+.2f}..{dA.max():+.2f} %, B44 {dB.min():+.2f}..{dB.max():+.2f} %, |F4| {dF.min():+.2f}..{dF.max():+.2f} %, "
          f"phase {dph.min():+.2f}..{dph.max():+.2f} deg")
    print(f"wrote {os.path.relpath(out, ROOT)}" + (f", {os.path.relpath(plot, ROOT)}" if plot else "")
          + f"; {t_total:.0f} s total ({t_table:.0f} s table BEM, {t_conv:.0f} s convergence BEM, {t_emm:.0f} s EMM)")
    return summary


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
