"""Shared fixtures: the repository's root and fixtures, and the CLI (`ltl-irl`) run by
cargo, for comparisons with its JSON."""

import json
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"
PAPER = FIXTURES / "paper" / "task.ron"


@pytest.fixture(scope="session")
def paper_task():
    import ltl_irl

    return ltl_irl.Task.load(PAPER)


def run_cli(*args):
    """Runs `ltl-irl ARGS` through `cargo run` (the workspace's dev build, which
    `cargo test --workspace` has built) and returns its stdout."""
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not on PATH: the CLI comparison needs the workspace")
    out = subprocess.run(
        [cargo, "run", "-q", "--manifest-path", str(ROOT / "Cargo.toml"), "-p", "app",
         "--bin", "ltl-irl", "--", *args],
        check=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    return out.stdout


def cli_json(*args):
    return json.loads(run_cli(*args))
