"""Shared fixtures: the command-line binary the Python results are compared with."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def somalab_bin():
    """The `somalab` binary: $SOMALAB_BIN, else target/{debug,release}/somalab, else built."""
    env = os.environ.get("SOMALAB_BIN")
    # Resolved now: tests change directory, and a relative path would then point elsewhere.
    candidates = [pathlib.Path(env).resolve()] if env else []
    candidates += [ROOT / "target" / "debug" / "somalab", ROOT / "target" / "release" / "somalab"]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    cargo = shutil.which("cargo")
    if cargo is None:
        if os.environ.get("CI"):
            pytest.fail("no somalab binary and no cargo to build one (CI must provide it)")
        pytest.skip("SKIPPED LOUDLY: no somalab binary and no cargo; set SOMALAB_BIN")
    subprocess.run([cargo, "build", "-q", "-p", "somalab"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "somalab")
