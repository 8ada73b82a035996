"""`uavcj.solve` against `uavcj solve --json` (the release binary)."""

import json
import math
import subprocess

import numpy as np
import pytest

import uavcj


def assert_same(py, cli, path="$"):
    """Equal JSON trees; numbers to 1e-12 relative (absolute below 1)."""
    if isinstance(cli, dict):
        assert isinstance(py, dict), path
        assert set(cli) <= set(py), f"{path}: missing {set(cli) - set(py)}"
        for k, v in cli.items():
            if k != "solve_seconds":
                assert_same(py[k], v, f"{path}.{k}")
    elif isinstance(cli, list):
        assert len(py) == len(cli), path
        for i, (a, b) in enumerate(zip(py, cli)):
            assert_same(a, b, f"{path}[{i}]")
    elif isinstance(cli, bool) or cli is None or isinstance(cli, str):
        assert py == cli, f"{path}: {py!r} != {cli!r}"
    else:
        assert math.isclose(py, cli, rel_tol=1e-12, abs_tol=1e-12), f"{path}: {py} != {cli}"


@pytest.mark.parametrize(
    "scenario, form",
    [("3v3", "factored"), ("line-20v20", "factored"), ("2v2-toy", "joint"), ("3v3", "joint")],
)
def test_solve_matches_the_command_line(uavcj_bin, scenario, form):
    out = subprocess.run(
        [str(uavcj_bin), "solve", "--scenario", scenario, "--form", form, "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)
    py = uavcj.solve(scenario, form=form)
    assert_same(py, cli)
    t, n, m = py["steps"], py["blue_nodes"], py["red_jammers"]
    assert np.array(py["values"]).shape == (t, n)
    assert py["red_marginals"].shape == (t, n, m, n)
    assert py["blue_strategy"].shape == (t, n, n)
    np.testing.assert_allclose(py["red_marginals"][0, py["initial_head"]], cli["red_marginals_s0"], atol=1e-12)


def test_solve_parameters_match_set(uavcj_bin):
    out = subprocess.run(
        [str(uavcj_bin), "solve", "--scenario", "3v3", "--json", "--set", "gamma=0.9", "--set", "switch_cost=2"],
        check=True, capture_output=True, text=True,
    ).stdout
    assert_same(uavcj.solve("3v3", gamma=0.9, switch_cost=2), json.loads(out))


def test_worked_example():
    # SPEC §1.7.
    s = uavcj.solve("2v2-toy")
    assert abs(s["value_s0"] - 72.714689) < 1e-6
    assert abs(s["values"][0][1] - 72.726326) < 1e-6
    assert abs(s["values"][4][0] - 19.943536) < 1e-6
    assert s["steps"] == 5 and len(s["values"]) == 5


@pytest.mark.parametrize(
    "physics, v00, v40",
    [("outage", 7.351493, 1.5), ("rate", 52.564184, 10.787266)],
)
def test_other_physics_worked_values(uavcj_bin, physics, v00, v40):
    # SPEC §1.10: neither physics is a sum over jammers, so the joint form
    # solves them, as `uavcj solve` does by default.
    s = uavcj.solve("2v2-toy", physics=physics)
    assert s["physics"] == physics and s["lp_form"] == "joint"
    assert abs(s["values"][0][0] - v00) < 1e-6
    assert abs(s["values"][4][0] - v40) < 1e-6
    out = subprocess.run(
        [str(uavcj_bin), "solve", "--scenario", "2v2-toy", "--json", "--set", f"physics={physics}"],
        check=True, capture_output=True, text=True,
    ).stdout
    assert_same(s, json.loads(out))


def test_the_factored_form_refuses_other_physics():
    with pytest.raises(ValueError, match="physics"):
        uavcj.solve("3v3", form="factored", physics="rate")
