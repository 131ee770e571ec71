"""The examples run and print what they promise (the μ sweep is a benchmark: it is run by
hand, docs/results/python-threads.md)."""

import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = ROOT / "crates" / "python" / "examples"


def run(name, *args):
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_paper_case3_prints_the_weights_and_the_satisfaction():
    out = run("paper_case3.py")
    assert out.count("\n") == 6 and out.startswith("f1_demo")
    assert "P_max mean 1.000000" in out


def test_frozenlake_compares_case2_with_case3(tmp_path):
    pytest.importorskip("gymnasium")
    out = run("frozenlake.py", "--demos", "5", "--figure", str(tmp_path / "f.png"))
    assert "5 demonstrations" in out
    assert "Case 2:" in out and "Case 3 (μ = 1.0):" in out
