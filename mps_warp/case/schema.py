"""Every case key, in one place: type, default, unit, allowed range and meaning.

A case file (TOML) overrides these defaults; `docs/case_keys.md` is generated from this module
(`mps-warp keys > docs/case_keys.md`) and a test keeps the two in step.
Lengths marked `l0` are multiples of `particles.spacing`.
"""

from __future__ import annotations

from dataclasses import dataclass

REQUIRED = object()


@dataclass(frozen=True)
class Key:
    name: str
    kind: str  # float | int | bool | str | vector | interval
    default: object
    doc: str
    unit: str = ""
    low: float | None = None  # allowed minimum
    high: float | None = None  # allowed maximum
    low_open: bool = False  # minimum excluded
    high_open: bool = False
    choices: tuple | None = None
    length: int | None = None  # vectors

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def range_text(self) -> str:
        if self.choices is not None:
            return " | ".join(repr(c) if isinstance(c, str) else str(c) for c in self.choices)
        if self.low is None and self.high is None:
            return ""
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return ("(" if self.low_open or self.low is None else "[") + f"{lo}, {hi}" + (
            ")" if self.high_open or self.high is None else "]"
        )


def _k(*args, **kwargs) -> Key:
    return Key(*args, **kwargs)


# Plain tables: [section] with keys.
SECTIONS: dict[str, tuple[str, list[Key]]] = {
    "case": ("What the run is called.", [
        _k("name", "str", "", "Run name; the default output folder is runs/<name>. Empty: the file name."),
        _k("description", "str", "", "Free text, copied into results.h5."),
    ]),
    "physics": ("Physical constants.", [
        _k("dimensions", "int", 2, "Number of space dimensions D of eqs. (5), (7), (12). Only 2 is built so far.",
           choices=(2,)),
        _k("gravity", "vector", [0.0, -9.81], "Gravitational acceleration (x, y).", "m/s^2", length=2),
        _k("density", "float", 1000.0, "Fluid density rho.", "kg/m^3", low=0.0, low_open=True),
        _k("viscosity", "float", 1.0e-6, "Kinematic viscosity nu; 0 switches the viscous stage off.", "m^2/s",
           low=0.0, high=1.0),
    ]),
    "particles": ("The particle lattice.", [
        _k("spacing", "float", REQUIRED, "Initial particle spacing l0; every geometry length must be a multiple "
           "of it.", "m", low=0.0, low_open=True),
        _k("reorder_every", "int", 0, "Sort the particles in memory by grid cell every this many steps, so that "
           "neighbours sit close in memory (kernels/reorder.py; the VTK frames' `id` array is each particle's "
           "original index). 0: never (no gain measured so far: bench/NOTES.md).", "steps", low=0),
    ]),
    "mps": ("MPS model: weight function and radii of interaction.", [
        _k("weight", "str", "non_singular", "Weight function: eq. (4) 'non_singular' (the paper's) or eq. (3) "
           "'original' (singular at r = 0, distances floored at 1e-3 re).", choices=("non_singular", "original")),
        _k("gradient", "str", "symmetric", "Pressure gradient: eq. (5) 'symmetric' (P_j + P_i), the paper's, "
           "conserves momentum; 'minimum' (P_j - min P, Koshizuka & Oka 1996), first-order consistent; "
           "'symmetric_relative' (P_j + P_i - 2 min P), eq. (5) applied to P - min P, zero for a uniform pressure "
           "(stable in deep water, docs/numerics.md); 'capped' (P_j - P_i + 2 min(P_i, P_cap)): eq. (5) where "
           "P_i <= P_cap, below that the pairwise repulsion stays that of P_cap (stable in deep water, "
           "docs/numerics.md); 'difference': (P_j - P_i), no repulsion and so no shear stiffness "
           "(bench/shear_stiffness.py), dry walls (P = 0) left out; needs shifting.enabled to keep the particles "
           "apart.",
           choices=("symmetric", "minimum", "symmetric_relative", "capped", "difference")),
        _k("repulsion_cap", "float", 2.5, "'capped' gradient: P_cap = rho |g| repulsion_cap l0, the hydrostatic "
           "pressure this many spacings below the surface.", "l0", low=0.0, low_open=True),
        _k("gradient_correction", "str", "none", "Replace D/n0 in the gradient by the inverse of the first-order "
           "correction matrix sum r r^T W / r^2 (exact for linear pressure fields in a one-sided neighbourhood): "
           "'none' (the paper's), 'surface' (only at the free-surface particles, where P = 0 and half the "
           "support is missing) or 'all' (every fluid particle; noisy surface, docs/wave_tank.md).",
           choices=("none", "surface", "all")),
        _k("re_density", "float", 3.1, "Radius of the number density (the PPE's density term, the gauges) and "
           "the surface detection. The default is one radius for every operator: the usual pair (2.1 here and for "
           "the gradient, 4.0 for the Laplacian) blew up with the symmetric gradient in water 90 and 225 spacings "
           "deep (docs/numerics.md).", "l0", low=1.0, high=5.0, low_open=True),
        _k("re_gradient", "float", 3.1, "Radius of the pressure gradient (5) (the fluid's and the bodies' "
           "pressure force) and of the velocity divergence (the mixed source (10)).", "l0", low=1.0, high=5.0,
           low_open=True),
        _k("re_laplacian", "float", 3.1, "Radius of the Laplacian (viscosity and pressure Poisson equation).",
           "l0", low=1.0, high=6.0, low_open=True),
        _k("neighbour_skin", "float", 0.5, "Extra radius of the neighbour list, built at the start positions "
           "and used at the predicted ones; must be at least 2 * time.courant.", "l0",
           low=0.0, high=2.0),
        _k("reuse_neighbours", "bool", True, "Keep the neighbour list from step to step until a particle could "
           "have used 90 % of half the skin (then build it again); false: build it every step. The same "
           "neighbours within the radii either way.", ""),
    ]),
    "time": ("Time stepping. The step is checked before the run: dt <= courant * l0 / velocity_scale, "
             "dt <= diffusion_number * l0^2 / nu and dt <= gravity_number * sqrt(l0 / g).", [
        _k("end", "float", REQUIRED, "Simulated end time.", "s", low=0.0, low_open=True),
        _k("dt", "float", REQUIRED, "Time step (the largest one when adaptive).", "s", low=0.0, low_open=True),
        _k("courant", "float", 0.2, "Largest Courant number dt |v| / l0: checked before the run against "
           "velocity_scale (fixed step), or followed at every step (adaptive). Whatever the setting, a step that "
           "would move a particle more than half the neighbour skin stops the run.", "", low=0.0, high=1.0,
           low_open=True),
        _k("velocity_scale", "float", 0.0, "Largest velocity expected, for the Courant check of a fixed step; 0: "
           "2 sqrt(g H), the dam-break front speed for a fluid of height H.", "m/s", low=0.0),
        _k("diffusion_number", "float", 0.125, "Largest nu dt / l0^2 allowed.", "", low=0.0, high=1.0,
           low_open=True),
        _k("gravity_number", "float", 0.04, "Largest dt sqrt(g / l0) allowed (checked before the run; with "
           "adaptive steps, on time.dt). Measured: still water blew up at 0.063, a coarse wave tank at 0.038; the "
           "paper runs at 0.02. In very deep water the symmetric gradient needs less (docs/numerics.md).", "",
           low=0.0, low_open=True),
        _k("adaptive", "bool", False, "Adapt the step to the Courant limit of the current velocity (never above "
           "dt); no check against velocity_scale then.", ""),
    ]),
    "ppe": ("Pressure Poisson equation and its conjugate-gradient solver.", [
        _k("source", "str", "mixed", "Source term: eq. (10) 'mixed' (the paper's) or eq. (9) 'density'.",
           choices=("mixed", "density")),
        _k("gamma", "float", 0.01, "Weight of the density term in the mixed source (10).", "", low=0.0, high=1.0),
        _k("density_term", "str", "signed", "The density term (n* - n0) / n0 of (9) and (10): 'signed' (the "
           "paper's) or 'compression' (only n* > n0 counts: a particle whose support the free surface cuts, not "
           "flagged as surface, reads n* < n0 and the signed term pulls its neighbours together).",
           choices=("signed", "compression")),
        _k("density_weight", "str", "mps", "How the density term measures n* and n0: 'mps' (eq. (6)'s number density "
           "at mps.re_density, the paper's) or 'wendland' (a Wendland C2 kernel at ppe.density_radius, in the same "
           "neighbour loop). Eq. (4)'s weight reads still water's disordered arrangement as 0.6 % denser than the "
           "lattice, so the term spreads still water out (0.4 %: 0.5 l0 high at 225 rows); the Wendland sum keeps "
           "its volume. Measured on the CPU at l0 = 0.02 m, 2.1 l0 also damps the wave of the deep coarse tank "
           "(H at 1 m -36 % against -6 %); 3.1 l0 does not, but it pulls the surface's rows together by 0.2 l0 "
           "(docs/wave_tank.md, 'The mean level in still water').", choices=("mps", "wendland")),
        _k("density_radius", "float", 2.1, "Radius of the density term's Wendland kernel (ppe.density_weight = "
           "'wendland'; unused with 'mps'). At 2.1 l0 it reaches the lattice's nearest and diagonal neighbours only, "
           "so the row under a flat free surface has its whole support and is not pulled towards the surface.", "l0",
           low=1.5, high=5.0),
        _k("density_surface_row", "bool", False, "With 'wendland': a particle within 1.5 l0 of a free-surface particle "
           "(the row under the surface) compares its density with what the lattice gives that row (the sum over "
           "the sites up to one spacing above it: 3.1 % under n0 at 3.1 l0), so that the term does not pull the "
           "surface's rows together. A neighbour loop more after the surface detection.", ""),
        _k("tolerance", "float", 1.0e-6, "Relative tolerance on the true residual |b - A p| / |b|.", "",
           low=0.0, high=1.0, low_open=True, high_open=True),
        _k("max_iterations", "int", 2000, "Conjugate-gradient iteration cap; reaching it stops the run.", "",
           low=1),
        _k("preconditioner", "str", "multigrid", "Preconditioner of the conjugate gradients: 'jacobi' (diagonal) or "
           "'multigrid' (aggregation V-cycle over a grid of 2 l0 cells, coarse operators R A P; a few times fewer "
           "iterations, nearly independent of the depth: docs/numerics.md, bench/NOTES.md).",
           choices=("jacobi", "multigrid")),
        _k("multigrid_every", "int", 10, "Build the multigrid's coarse operators (the cell levels' Galerkin stencils "
           "and the coarsest inverse) at every so many steps, keeping them in between (the particle level, its "
           "cells and smoother follow the current operator at every step); 1: every step. A kept coarse cycle "
           "leaves the preconditioner symmetric positive definite, so the solve converges to the same tolerance; "
           "it costs a few percent more CG iterations (bench/NOTES.md).", "steps", low=1, high=1000),
        _k("precision", "str", "float64", "Floating-point type of the solve (the particle state is float32).",
           choices=("float64", "float32")),
        _k("air_ghosts", "bool", True, "Count the empty part of a particle's Laplacian support (beyond the free "
           "surface) as neighbours at P = 0: the surface condition then holds across the whole support, not only "
           "on the flagged particles. False: the Laplacian sums over the particles present only, as in eq. (7).",
           ""),
        _k("warm_start", "bool", True, "Start the solve from the previous step's pressure.", ""),
        _k("negative_pressure", "str", "clamp", "'clamp': negative pressures are set to zero after the solve; "
           "'keep': they are kept.", choices=("clamp", "keep")),
    ]),
    "surface": ("Free-surface detection (P = 0 is imposed on surface particles).", [
        _k("method", "str", "asymmetry", "'asymmetry': eqs. (12)-(13), the paper's; 'density': eq. (11).",
           choices=("asymmetry", "density")),
        _k("beta", "float", 0.97, "Density method: surface where n* < beta n0.", "", low=0.5, high=1.0),
        _k("lower", "float", 0.8, "Asymmetry method: surface where n* < lower n0.", "", low=0.0, high=1.0),
        _k("upper", "float", 0.97, "Asymmetry method: interior where n* > upper n0; in between, surface where "
           "|F| > alpha |F|0.", "", low=0.0, high=1.0),
        _k("alpha", "float", 0.9, "Asymmetry method: threshold factor on |F|0, the |F| of a flat surface.", "",
           low=0.0, low_open=True),
    ]),
    "collision": ("Pairwise collision (anti-clustering) after the predictor, at the predicted positions, before the "
                  "number density and the PPE see them.", [
        _k("enabled", "bool", True, "Apply the collision step.", ""),
        _k("distance", "float", 0.5, "Pairs closer than this and approaching collide.", "l0", low=0.0, high=1.0,
           low_open=True),
        _k("restitution", "float", 0.2, "Coefficient of restitution of the normal relative velocity.", "",
           low=0.0, high=1.0),
    ]),
    "shifting": ("Particle shifting (Lind et al. 2012) after the corrector: each fluid particle moves by "
                 "-A l0 |v| dt grad C away from where its neighbours crowd, tangentially only at the free surface; "
                 "kernels/shifting.py.", [
        _k("enabled", "bool", False, "Apply the shifting step (with mps.gradient = 'difference' it replaces the "
           "repulsion of eq. (5), docs/wave_tank.md).", ""),
        _k("coefficient", "float", 2.0, "A of the shift -A l0 |v| dt grad C (Lind et al.: 2 in units of their "
           "smoothing length).", "", low=0.0, high=100.0, low_open=True),
        _k("max_displacement", "float", 0.05, "Largest shift in one step.", "l0", low=0.0, high=0.25,
           low_open=True),
        _k("minimum_speed", "float", 0.0, "The shift uses max(|v|, this): above 0 the arrangement is kept regular "
           "where the water is nearly at rest too (Xu et al. 2009 use one speed for every particle), at a cost: at "
           "l0 = 0.004 m, 0.1 m/s damps a standing wave by 0.015 1/s more than 0 (docs/wave_tank.md, 'Where the loss "
           "comes from').", "m/s",
           low=0.0, high=100.0),
        _k("near_surface", "float", 0.97, "Below this number density (times n0) a particle's support is cut by the "
           "free surface and only the tangential part of its shift is applied (as at a surface particle); 1.0: "
           "wherever n < n0, which halves a standing wave's loss at l0 = 0.004 m (the paper tank's setting, "
           "docs/wave_tank.md).", "n0",
           low=0.0, high=1.0),
    ]),
    "walls": ("Wall model: layers of wall particles in the PPE, dummy layers behind them.", [
        _k("wall_layers", "int", 1, "Layers of wall particles that take part in the PPE (their pressure is "
           "solved); a second layer gives the gradient solved pressures deeper behind a wall.", "", low=1, high=4),
        _k("dummy_layers", "int", 0, "Dummy layers behind the wall layers; 0: ceil(largest radius) - 1, enough to "
           "complete every support of the deepest wall layer (3 for re_laplacian = 4.0).", "", low=0, high=8),
        _k("dummy_pressure", "str", "wall", "'wall': a dummy particle takes the pressure of its nearest wall "
           "particle and enters the pressure gradient; 'hydrostatic': the same plus rho g . (x_dummy - x_wall), the "
           "hydrostatic increase over the distance between them (for density radii that reach several dummy "
           "layers); 'none': dummies are left out of the gradient.",
           choices=("wall", "hydrostatic", "none")),
    ]),
    "tank": ("A rectangular tank, inner corner at (0, 0): walls at the bottom and both sides.", [
        _k("width", "float", REQUIRED, "Inner width.", "m", low=0.0, low_open=True),
        _k("height", "float", REQUIRED, "Inner height of the side walls.", "m", low=0.0, low_open=True),
        _k("closed_top", "bool", False, "Add a lid at y = height.", ""),
        _k("sway_amplitude", "float", 0.0, "Sloshing: the whole tank sways horizontally, X(t) = A sin(2 pi t / "
           "sway_period); solved in the tank's frame, where the water feels the extra acceleration -X''(t). "
           "Positions and velocities in the output are relative to the tank.", "m", low=0.0),
        _k("sway_period", "float", 1.0, "Period of the sway.", "s", low=0.0, low_open=True),
    ]),
    "beach": ("A plane sloped beach at the right end of the tank, made of wall and dummy particles.", [
        _k("enabled", "bool", False, "Build the beach.", ""),
        _k("toe", "float", 0.0, "x of the toe, where the slope meets the bottom.", "m", low=0.0),
        _k("slope", "float", 0.25, "Rise over run of the slope (0.25: 1 in 4).", "", low=0.0, high=10.0,
           low_open=True),
    ]),
    "wavemaker": ("A piston wavemaker: the tank's left wall, above the bottom, moves horizontally.", [
        _k("kind", "str", "none", "'none'; 'regular': a linear wave from height and period (or length), the "
           "stroke from Biesel's transfer function; 'series': the paddle position from a file.",
           choices=("none", "regular", "series")),
        _k("height", "float", 0.0, "Wave height H (regular).", "m", low=0.0),
        _k("period", "float", 0.0, "Wave period T (regular); 0: from `length`.", "s", low=0.0),
        _k("length", "float", 0.0, "Wave length L (regular), used when period is 0.", "m", low=0.0),
        _k("depth", "float", 0.0, "Water depth at the paddle; 0: the top of the fluid blocks; else between "
           "particles.spacing and tank.height.", "m", low=0.0),
        _k("ramp_periods", "float", 2.0, "Half-cosine ramp of the motion over this many periods.", "", low=0.0),
        _k("phase", "float", 0.0, "Phase added to omega t.", "rad"),
        _k("series", "str", "", "Series: a CSV file of two columns, t [s] and paddle position X [m] (header "
           "lines starting with # or a letter are skipped), relative to the case file; interpolated by a cubic "
           "spline, whose derivative is the paddle velocity.", ""),
    ]),
    "output": ("What the run writes in its output folder.", [
        _k("frame_interval", "float", 0.05, "Simulated time between output frames (the first at t = 0).", "s",
           low=0.0, low_open=True),
        _k("vtk", "bool", True, "Write a VTK PolyData file per frame and a .pvd series (needs pyvista).", ""),
    ]),
}

# Arrays of tables: [[section]], each item with these keys.
LIST_SECTIONS: dict[str, tuple[str, list[Key]]] = {
    "fluid": ("Rectangular blocks of water, filled with particles on the lattice (at least one). Sites inside a "
              "solid (the beach) are left out, so a block may run into it.", [
        _k("x", "interval", REQUIRED, "Horizontal extent [x0, x1].", "m", length=2),
        _k("y", "interval", REQUIRED, "Vertical extent [y0, y1].", "m", length=2),
    ]),
    "gauge": ("Wave gauges: the free-surface elevation at x, every step, in results.h5 gauges/.", [
        _k("x", "float", REQUIRED, "Position (from the paddle's rest position, which is x = 0).", "m"),
        _k("name", "str", "", "Name in results.h5 (default g0, g1, ...).", ""),
    ]),
}

LIST_SECTIONS["body"] = (
    "Rigid floating bodies made of particles: a hull layer of wall particles (in the PPE) and dummy layers inside "
    "it. Each degree of freedom (surge, heave, roll) is 'free' (moved by the fluid force and gravity), 'fixed' "
    "(held at its initial value) or 'prescribed' (q0 + amplitude sin(2 pi t / period)). Mass properties are per "
    "metre of width (2D). Output: results.h5 bodies/<name>/ (docs/output.md).", [
        _k("name", "str", "", "Name in results.h5 (default body0, body1, ...).", ""),
        _k("shape", "str", "box", "'box' (center, width, height) or 'polygon' (vertices).",
           choices=("box", "polygon")),
        _k("center", "vector", [0.0, 0.0], "Box: centre of the box, upright.", "m", length=2),
        _k("width", "float", 0.0, "Box: width; a whole multiple of particles.spacing.", "m", low=0.0),
        _k("height", "float", 0.0, "Box: height; a whole multiple of particles.spacing.", "m", low=0.0),
        _k("polygon", "points", [], "Polygon: vertices [[x, y], ...] of the upright body, anticlockwise or "
           "clockwise, at least 3.", "m"),
        _k("mass", "float", 0.0, "Mass per metre of width; 0: density times the area.", "kg/m", low=0.0),
        _k("density", "float", 0.0, "Density of the body, for the mass (if mass is 0) and the moment of inertia "
           "(if inertia is 0) of a uniform body.", "kg/m^3", low=0.0),
        _k("cog", "vector", None, "Centre of gravity of the upright body; default: the centroid of its area.", "m",
           length=2),
        _k("inertia", "float", 0.0, "Roll moment of inertia about the centre of gravity, per metre of width; 0: "
           "that of a uniform body of the mass.", "kg m^2/m", low=0.0),
        _k("angle", "float", 0.0, "Initial roll angle (heel), anticlockwise positive, about the centre of "
           "gravity.", "deg", low=-90.0, high=90.0),
        _k("surge", "str", "fixed", "Horizontal motion of the centre of gravity.",
           choices=("free", "fixed", "prescribed")),
        _k("heave", "str", "fixed", "Vertical motion of the centre of gravity.",
           choices=("free", "fixed", "prescribed")),
        _k("roll", "str", "free", "Rotation about the centre of gravity.", choices=("free", "fixed", "prescribed")),
        _k("amplitude", "vector", [0.0, 0.0, 0.0], "Prescribed motion: amplitudes of surge [m], heave [m] and "
           "roll [deg].", "", length=3),
        _k("period", "float", 1.0, "Prescribed motion: its period.", "s", low=0.0, low_open=True),
        _k("pressure_force", "str", "auto", "How the fluid's pressure force and moment on the body are formed: "
           "'pair', eq. (5)'s pair sum (P_j + P_i) over each body particle's fluid neighbours (the reaction of the "
           "symmetric gradient, pair by pair); 'hull', the pressure integrated over the hull's outline, each "
           "outline piece at the pressure of its nearest hull (WALL) particle carried hydrostatically to the face, "
           "and the body's dummies at their hull particle's pressure carried hydrostatically too (the pressure the "
           "fluid feels through any gradient form); 'auto': 'pair' with mps.gradient = 'symmetric', 'hull' "
           "otherwise (docs/bodies.md, static heel).", choices=("auto", "pair", "hull")),
        _k("window", "float", 1.0, "Snapshots: the particles within this many body sizes of the centre are "
           "written to results.h5 bodies/<name>/frames at every output frame (for the report's pictures); 0: "
           "none.", "", low=0.0),
    ])

REQUIRED_SECTIONS = ("particles", "time", "tank", "fluid")


def all_keys() -> list[str]:
    names = [f"{s}.{k.name}" for s, (_, keys) in SECTIONS.items() for k in keys]
    names += [f"{s}[i].{k.name}" for s, (_, keys) in LIST_SECTIONS.items() for k in keys]
    return names


def markdown() -> str:
    """The reference page of every case key (docs/case_keys.md)."""
    lines = [
        "# Case file keys",
        "",
        "Generated from `mps_warp/case/schema.py` by `mps-warp keys`; do not edit by hand.",
        "A case file is TOML. Every key below may be given in the file or overridden on the command line with",
        "`--set section.key=VALUE` (a TOML value; `--set fluid[0].x=[0.0,0.2]` for array items). Unknown keys and",
        "values outside the range are refused with exit status 2. Lengths in `l0` are multiples of",
        "`particles.spacing`.",
        "",
    ]
    tables = [(s, d, keys, False) for s, (d, keys) in SECTIONS.items()]
    tables += [(s, d, keys, True) for s, (d, keys) in LIST_SECTIONS.items()]
    for section, doc, keys, is_list in tables:
        lines += [f"## `[[{section}]]`" if is_list else f"## `[{section}]`", "", doc, ""]
        lines += ["| key | type | default | unit | allowed | meaning |", "|---|---|---|---|---|---|"]
        for k in keys:
            default = "required" if k.required else repr(k.default).replace("'", '"').replace("True", "true")
            default = default.replace("False", "false")
            lines.append(f"| `{k.name}` | {k.kind} | {default} | {k.unit} | {k.range_text()} | {k.doc} |")
        lines.append("")
    return "\n".join(lines)
