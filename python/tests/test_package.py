"""The package as installed: its version, type information, docstrings,
and the referee without the optional PettingZoo extra."""

import importlib.metadata
import pathlib
import os
import subprocess
import sys

import pytest

import uavcj
from conftest import REPO


def test_version_is_the_distribution_version():
    assert uavcj.__version__ == importlib.metadata.version("uavcj")


def test_type_information_ships():
    root = pathlib.Path(uavcj.__file__).parent
    assert (root / "py.typed").is_file() and (root / "_core.pyi").is_file()
    assert set(uavcj.JudgeResult.__annotations__) >= {"exploitability", "value_s0", "nash_conv"}
    assert set(uavcj.SolveResult.__annotations__) >= {"value_s0", "red_support", "red_marginals"}


def test_docstrings_list_the_returned_keys_and_cite_nothing_unshipped():
    import uavcj.environment as env_module

    s = uavcj.solve("2v2-toy")
    j = uavcj.judge("2v2-toy", s["red_marginals"], s["blue_strategy"])
    for key in s:
        assert f"``{key}``" in uavcj.solve.__doc__, key
    for key in j:
        assert f"``{key}``" in uavcj.judge.__doc__, key
    assert set(s) == set(uavcj.SolveResult.__annotations__)
    assert set(j) == set(uavcj.JudgeResult.__annotations__)
    for doc in [uavcj.__doc__, uavcj.solve.__doc__, uavcj.judge.__doc__, uavcj.evaluate.__doc__,
                uavcj.Game.__doc__, env_module.__doc__, uavcj.parallel_env.__doc__, uavcj.env.__doc__]:
        assert doc and "SPEC" not in doc


def test_the_referee_imports_without_pettingzoo():
    code = """
import sys
sys.modules["pettingzoo"] = None  # import fails, as if not installed
sys.modules["gymnasium"] = None
import numpy as np, uavcj
g = uavcj.Game("2v2-toy")
s = uavcj.solve(g)
print(abs(uavcj.judge(g, s["red_marginals"], s["blue_strategy"])["exploitability"]) < 1e-6)
try:
    uavcj.parallel_env("2v2-toy")
except ImportError as e:
    print("ImportError", "uavcj[env]" in str(e))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "ImportError", "True"], out.stdout


def _needs_mypy() -> None:
    # CI installs mypy: there a missing mypy fails instead of skipping.
    if os.environ.get("CI"):
        import mypy  # noqa: F401
    else:
        pytest.importorskip("mypy")


def test_the_package_and_examples_type_check_strictly():
    _needs_mypy()
    for what in [[str(REPO / "python" / "examples")], ["-p", "uavcj"]]:
        out = subprocess.run(
            [sys.executable, "-m", "mypy", "--strict", "--no-incremental", *what],
            capture_output=True, text=True, timeout=600,
        )
        assert out.returncode == 0, out.stdout + out.stderr


def test_the_stubs_match_the_extension_module():
    _needs_mypy()
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "uavcj._core"],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stdout + out.stderr
