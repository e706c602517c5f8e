"""mps-warp: a Moving Particle Semi-implicit (MPS) solver for waves and floating bodies, in NVIDIA Warp.

Subpackages, in the one direction their imports flow: `case` (the case file) -> `scene` (the particles on their
lattice) -> `runtime` (the state, the launch policy) -> `physics` (the solver and its stages) -> `io` (the run
loop and its files) -> `analysis` (reports and comparisons); `cli` on top. The Warp kernels are `mps_warp.kernels`
(the repository's top-level kernels/ folder)."""

__version__ = "0.1.0"

import importlib.util as _util
import os as _os
import sys as _sys

import warp as _wp

_wp.config.log_level = _wp.LOG_WARNING  # hide Warp's banner and module-load lines


def _find_kernels() -> None:
    """`mps_warp.kernels` is the repository's kernels/ folder: in a source tree (an editable install, or
    PYTHONPATH=repo) the kernels/ beside this package, else the copy pip installed inside it (pyproject.toml)."""
    folder = _os.path.join(_os.path.dirname(_os.path.dirname(_os.path.abspath(__file__))), "kernels")
    init = _os.path.join(folder, "__init__.py")
    if not _os.path.exists(init):
        if _util.find_spec(__name__ + ".kernels") is not None:
            return
        raise ImportError(f"mps_warp.kernels not found: neither installed nor at {folder}")
    spec = _util.spec_from_file_location(__name__ + ".kernels", init, submodule_search_locations=[folder])
    module = _util.module_from_spec(spec)
    _sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    globals()["kernels"] = module


_find_kernels()

from .case import Case, load_case, parse_case  # noqa: E402
from .errors import CaseError, SimulationError  # noqa: E402

# The Python API (mps_warp/api.py), imported on first use: mps_warp.run, mps_warp.Simulation, ...
_API = ("RunResult", "Results", "Simulation", "headline", "override", "read_results", "run", "sweep")
__all__ = ["Case", "CaseError", "SimulationError", "load_case", "parse_case", "__version__", *_API]


def __getattr__(name: str):
    if name in _API:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'mps_warp' has no attribute {name!r}")
