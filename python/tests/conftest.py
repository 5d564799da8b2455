"""Shared fixtures: the repository's root and its release CLI (what `vrcsim run --json` prints is the
reference the bindings are held to)."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    """The repository's root."""
    return ROOT


@pytest.fixture(scope="session")
def cli() -> str:
    """The `vrcsim` binary: $VRCSIM_BIN, else the repository's release build. A missing binary fails
    the tests that need it (build it with `cargo build --release --no-default-features`)."""
    path = pathlib.Path(os.environ.get("VRCSIM_BIN", ROOT / "target" / "release" / "vrcsim")).resolve()
    assert path.is_file(), (
        f"{path} is missing: build the CLI with `cargo build --release --no-default-features` "
        "or point VRCSIM_BIN at one"
    )
    return str(path)
