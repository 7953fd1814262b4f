"""Shared fixtures: the repository, the shipped sensors, the `bragg` binary the Python
numbers are compared with."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SENSORS = sorted((ROOT / "sensors").glob("*.yaml"))


def _find_bragg():
    """The command-line tool: $BRAGG_BIN, else target/release/bragg (built by
    `cargo build --release` if cargo is here and it is missing)."""
    env = os.environ.get("BRAGG_BIN")
    if env:
        return Path(env)
    binary = ROOT / "target" / "release" / "bragg"
    if not binary.exists() and shutil.which("cargo"):
        subprocess.run(
            ["cargo", "build", "--release", "--quiet", "--bin", "bragg"],
            cwd=ROOT,
            check=True,
        )
    return binary


@pytest.fixture(scope="session")
def bragg_bin():
    binary = _find_bragg()
    if not binary.exists():
        pytest.skip("the bragg binary is not built (cargo build --release)")
    return binary


@pytest.fixture(scope="session")
def cli(bragg_bin):
    """Run `bragg ARGS…` from the repository root; returns (status, stdout, stderr)."""

    def run(*args, check=True):
        p = subprocess.run(
            [str(bragg_bin), *map(str, args)],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        if check and p.returncode not in (0, 3):
            raise AssertionError(f"bragg {' '.join(map(str, args))}: {p.returncode}\n{p.stderr}")
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    def run(*args):
        _, out, _ = cli(*args, check=False)
        return json.loads(out)

    return run


def rel(path):
    """A sensor path as the tests give it to both the CLI and the package."""
    return str(Path(path).relative_to(ROOT))


@pytest.fixture(autouse=True)
def _at_the_root(monkeypatch):
    """Relative sensor paths (as the CLI is given them) resolve from the repository."""
    monkeypatch.chdir(ROOT)
