"""Fixtures and markers shared by the tests (helpers that are not fixtures: tests/support.py).

- `device`: a test that takes it runs once per available Warp device (cpu always, cuda:0 when present); the CUDA
  instance carries the `cuda` marker.
- `cuda_device`: the CUDA device; a test that takes it is marked `cuda` and skipped where there is none.
- markers: `cuda` (runs on a GPU: `pytest -m cuda` on the GPU machine), `slow` (a case run for many steps,
  over about 20 s on one CPU thread: `pytest -m "not slow"` for a quick pass).
"""

import pytest

import mps_warp  # noqa: F401  (quiets Warp's log)
from support import DEVICES, HAS_CUDA


def pytest_generate_tests(metafunc):
    if "device" in metafunc.fixturenames:
        params = [pytest.param(d, marks=[pytest.mark.cuda] if d.startswith("cuda") else [], id=d) for d in DEVICES]
        metafunc.parametrize("device", params)


def pytest_collection_modifyitems(config, items):
    skip = pytest.mark.skip(reason="no CUDA device here")
    for item in items:
        if "cuda_device" in item.fixturenames:
            item.add_marker(pytest.mark.cuda)
            if not HAS_CUDA:
                item.add_marker(skip)


@pytest.fixture
def cuda_device():
    return "cuda:0"
