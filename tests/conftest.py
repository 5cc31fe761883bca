import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args, cwd=None):
    """Run `python -m dissect ...` in a subprocess; returns CompletedProcess."""
    return subprocess.run(
        [sys.executable, "-m", "dissect", *map(str, args)],
        cwd=cwd or ROOT,
        capture_output=True,
        text=True,
    )


@pytest.fixture
def cli():
    return run_cli
