"""Shared fixtures: the command line to compare against, the repository's examples, small specs."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"

# A small grid: 3 × 4 × 5 = 60 combinations, fast on every backend.
SMALL = """\
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "berman-wang"
frequency_hz = 0.168
stroke_amplitude_deg = [90, 120, 160]
alpha_mid_deg = { from = 20, to = 65, steps = 4 }
[model]
axis = { from = 0.0, to = 0.5, steps = 5 }
[resolution]
time_samples = 32
blade_elements = 8
"""


def cli_command() -> list[str]:
    """The `flapsweep` binary (`FLAPSWEEP_BIN`, as the test script sets it to cargo's build), or
    the package's own entry point, which runs the same code."""
    binary = os.environ.get("FLAPSWEEP_BIN")
    if binary:
        return shlex.split(binary)
    return [sys.executable, "-m", "flapsweep"]


def run_cli(*args: str, cwd=None, check: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run([*cli_command(), *map(str, args)], cwd=cwd, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"flapsweep {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
    return p


def cli_error(*args: str, cwd=None) -> str:
    """The message the command line prints after `error: ` (it must fail)."""
    p = run_cli(*args, cwd=cwd, check=False)
    assert p.returncode != 0, f"flapsweep {args} should have failed"
    lines = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
    assert lines, p.stderr
    return p.stderr[p.stderr.index("error: ") + len("error: "):].rstrip("\n")


@pytest.fixture
def small(tmp_path: Path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path
