"""Case loading: defaults, overrides, and a clear CaseError for every kind of bad input."""

import os

import pytest

from support import CASES, MINIMAL
from mps_warp import CaseError, load_case, parse_case
from mps_warp.case.schema import markdown



def test_defaults_fill_every_key():
    case = parse_case(MINIMAL, name="mini")
    assert case.case.name == "mini"
    assert case.ppe.gamma == 0.01 and case.ppe.source == "mixed"
    assert case.mps.re_density == 3.1 == case.mps.re_laplacian and case.mps.weight == "non_singular"
    assert case.surface.method == "asymmetry"
    assert case.fluid[0].x == [0.0, 0.1]
    assert '"gamma": 0.01' in case.to_json()


def test_shipped_cases_load():
    for name in os.listdir(CASES):
        if name.endswith(".toml"):
            load_case(os.path.join(CASES, name))


def test_overrides():
    case = parse_case(MINIMAL, ["particles.spacing=0.005", "time.end=0.5", "ppe.source=density",
                                "fluid[0].y=[0.0, 0.05]", "output.vtk=false"])
    assert case.particles.spacing == 0.005 and case.time.end == 0.5
    assert case.ppe.source == "density" and case.fluid[0].y == [0.0, 0.05] and case.output.vtk is False


@pytest.mark.parametrize("text,overrides,needle", [
    ("[particles\nspacing = 1", [], "not valid TOML"),
    (MINIMAL + "\n[ppe]\ngama = 0.1\n", [], "unknown key 'gama' (did you mean 'gamma'?)"),
    (MINIMAL + "\n[pee]\ngamma = 0.1\n", [], "unknown section [pee] (did you mean 'ppe'?)"),
    (MINIMAL + "\n[ppe]\ngamma = 'high'\n", [], "ppe.gamma must be a number"),
    (MINIMAL + "\n[ppe]\ngamma = 1.5\n", [], "ppe.gamma = 1.5 is out of range: allowed [0, 1]"),
    (MINIMAL + "\n[ppe]\nmax_iterations = 2.5\n", [], "ppe.max_iterations must be an integer"),
    (MINIMAL + "\n[ppe]\nsource = 'mixd'\n", [], "ppe.source must be one of 'mixed' | 'density'"),
    (MINIMAL + "\n[output]\nvtk = 1\n", [], "output.vtk must be true or false"),
    (MINIMAL.replace("spacing = 0.01", "spacing = -0.01"), [], "particles.spacing = -0.01 is out of range"),
    (MINIMAL.replace("end = 0.1\n", ""), [], "time.end is required"),
    (MINIMAL.replace("[tank]\nwidth = 0.2\nheight = 0.2\n", ""), [], "missing section [tank]"),
    (MINIMAL.replace("x = [0.0, 0.1]", "x = [0.1, 0.0]"), [], "fluid[0].x must be [low, high]"),
    (MINIMAL.replace("x = [0.0, 0.1]", "x = [0.0]"), [], "fluid[0].x must be a list of 2 numbers"),
    (MINIMAL, ["time.ned=1"], "unknown key 'ned' (did you mean 'end'?)"),
    (MINIMAL, ["time.end"], "expected KEY=VALUE"),
    (MINIMAL, ["fluid[3].x=[0,1]"], "index 3 is out of range"),
    (MINIMAL, ["physics.dimensions=3"], "physics.dimensions must be one of 2"),
])
def test_bad_input_names_the_key(text, overrides, needle):
    with pytest.raises(CaseError) as e:
        parse_case(text, overrides)
    assert needle in str(e.value)


def test_surface_row_without_the_wendland_measure_is_refused():
    from mps_warp.physics.solver import check_case

    with pytest.raises(CaseError, match="ppe.density_surface_row = true needs ppe.density_weight = 'wendland'"):
        check_case(parse_case(MINIMAL, ["ppe.density_surface_row=true"]))
    check_case(parse_case(MINIMAL, ["ppe.density_surface_row=true", "ppe.density_weight=wendland"]))


def test_a_wavemaker_depth_under_one_spacing_is_refused():
    """Found by the fuzz test (a depth of 3.8e-38 m ended in a ZeroDivisionError): the depth is 0 or within
    [spacing, tank height]."""
    from mps_warp.physics.wavemaker import still_water_depth

    for depth in ("3.8e-38", "0.005", "0.3"):
        with pytest.raises(CaseError, match=r"wavemaker.depth = .* is out of range: allowed 0 .* \[0.01, 0.2\] m"):
            still_water_depth(parse_case(MINIMAL, [f"wavemaker.depth={depth}"]))
    assert still_water_depth(parse_case(MINIMAL, ["wavemaker.depth=0.1"])) == 0.1
    assert still_water_depth(parse_case(MINIMAL, [])) == max(b.y[1] for b in parse_case(MINIMAL, []).fluid)


def test_missing_file():
    with pytest.raises(CaseError, match="does not exist"):
        load_case("/nonexistent/case.toml")


def test_docs_are_generated_from_the_schema():
    path = os.path.join(os.path.dirname(CASES), "docs", "case_keys.md")
    with open(path) as f:
        assert f.read().strip() == markdown().strip(), "regenerate: mps-warp keys > docs/case_keys.md"
