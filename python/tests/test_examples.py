"""The examples run as a user runs them, briefly."""

import re
import subprocess
import sys

from conftest import REPO

EXAMPLES = REPO / "python" / "examples"


def test_vector_env_example_trains_in_processes_and_judges():
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "vector_independent_q.py"), "--scenario", "3v3",
         "--envs", "4", "--cpus", "2", "--steps", "1000"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "3v3: 4 envs in 2 processes, 4000 env steps" in text, text
    red = float(re.search(r"Red exploitability\s+(\S+)", text).group(1))
    blue = float(re.search(r"Blue exploitability\s+(\S+)", text).group(1))
    assert red >= 0 and blue >= 0, text


def test_batched_example_trains_in_forked_workers_and_judges():
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "batched_independent_q.py"), "--scenario", "3v3",
         "--workers", "2", "--episodes", "64", "--iterations", "20"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "3v3: 2 processes, 128000 env steps" in text, text
    red = float(re.search(r"Red exploitability\s+(\S+)", text).group(1))
    blue = float(re.search(r"Blue exploitability\s+(\S+)", text).group(1))
    assert red >= 0 and blue >= 0, text
