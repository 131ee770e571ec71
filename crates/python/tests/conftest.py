"""Shared fixtures: the repository's root and fixtures, and the CLI (`ltl-irl`) run by
cargo, for comparisons with its JSON."""

import json
import os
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


_CLI = []


def cli_binary():
    """The `ltl-irl` binary of the workspace's dev build, built once per session by
    `cargo build --workspace --bin ltl-irl` (fresh after `cargo test --workspace`: the
    same selection of packages, hence the same features and artifacts)."""
    if not _CLI:
        cargo = shutil.which("cargo")
        if cargo is None:
            pytest.skip("cargo is not on PATH: the CLI comparison needs the workspace")
        subprocess.run(
            [cargo, "build", "-q", "--workspace", "--bin", "ltl-irl"], check=True, cwd=ROOT
        )
        target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
        _CLI.append(str(target / "debug" / "ltl-irl"))
    return _CLI[0]


def run_cli(*args):
    """Runs `ltl-irl ARGS` and returns its stdout."""
    out = subprocess.run(
        [cli_binary(), *args], check=True, capture_output=True, text=True, cwd=ROOT
    )
    return out.stdout


def cli_json(*args):
    return json.loads(run_cli(*args))
