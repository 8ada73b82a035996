"""Shared paths: the repository root and the release binary (UAVCJ_BIN)."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def uavcj_bin():
    path = pathlib.Path(os.environ.get("UAVCJ_BIN", REPO / "target" / "release" / "uavcj"))
    if not path.is_file():
        pytest.fail(f"the release binary {path} is missing: build it (cargo build --release) or set UAVCJ_BIN")
    return path
