"""Property test: random and mutated case files never make the loader raise anything but CaseError."""

import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from support import CASES
from mps_warp import CaseError, parse_case
from mps_warp.case.schema import LIST_SECTIONS, SECTIONS

SHIPPED = [open(os.path.join(CASES, n)).read() for n in sorted(os.listdir(CASES)) if n.endswith(".toml")]
KEYS = [f"{s}.{k.name}" for s, (_, keys) in SECTIONS.items() for k in keys]
KEYS += [f"{s}[0].{k.name}" for s, (_, keys) in LIST_SECTIONS.items() for k in keys]
VALUES = st.one_of(
    st.integers(-10**6, 10**6).map(str), st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.booleans().map(lambda b: str(b).lower()), st.text(max_size=12).map(repr),
    st.lists(st.floats(-10, 10), max_size=4).map(str), st.just("[[1, 2], [3]]"), st.just("{a = 1}"),
    st.just("nan"), st.just("inf"), st.just("-inf"), st.just("1e400"), st.text(max_size=8),
)


def load(text, overrides=()):
    """Parse, then build the geometry and check the time step (all that runs before any output)."""
    try:
        case = parse_case(text, list(overrides))
        if case.spacing < 2e-3:  # keep the property test fast; the size guard has its own test
            return
        from mps_warp.scene.particles import build_particles, fluid_height
        from mps_warp.case.limits import check_time_step
        from mps_warp.physics.wavemaker import paddle_motion

        particles = build_particles(case)
        check_time_step(case, fluid_height(particles, case.spacing))
        paddle_motion(case)
    except CaseError:
        pass


def test_huge_lattice_is_refused():
    import pytest

    with pytest.raises(CaseError, match="particles.spacing = 1e-05 m makes a lattice of"):
        from mps_warp.scene.particles import build_particles
        build_particles(parse_case(SHIPPED[0], ["particles.spacing=1e-5"]))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(SHIPPED), st.lists(st.tuples(st.sampled_from(KEYS), VALUES), max_size=4))
def test_mutated_shipped_cases(text, edits):
    load(text, [f"{key}={value}" for key, value in edits])


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(SHIPPED), st.integers(0, 10**6), st.integers(1, 40), st.text(max_size=20))
def test_corrupted_text(text, position, length, junk):
    i = position % max(1, len(text))
    load(text[:i] + junk + text[i + length:])


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=200))
def test_random_text(text):
    load(text)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.text(max_size=30), max_size=3))
def test_random_overrides(overrides):
    load(SHIPPED[0], overrides)
