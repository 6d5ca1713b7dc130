"""Shared fixtures: the `twin` command-line binary the bindings are checked against."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _candidates():
    if os.environ.get("TWIN_BIN"):
        yield Path(os.environ["TWIN_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    for profile in ("debug", "release"):
        yield target / profile / "twin"
    found = shutil.which("twin")
    if found:
        yield Path(found)


@pytest.fixture(scope="session")
def twin_bin() -> Path:
    """The CLI binary `cargo build` / `cargo test` made (TWIN_BIN overrides)."""
    for c in _candidates():
        if c.is_file() and os.access(c, os.X_OK):
            return c
    pytest.fail("no twin binary: run `cargo build` first or set TWIN_BIN")


@pytest.fixture(scope="session")
def cli(twin_bin):
    """Runs the CLI with arguments, checking its exit code; gives its stdout."""

    def run(*args, check=True):
        p = subprocess.run([str(twin_bin), *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"twin {' '.join(map(str, args))}: {p.returncode}\n{p.stderr}")
        return p

    return run
