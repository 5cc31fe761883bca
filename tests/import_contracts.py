"""Run the import contracts of pyproject.toml ([tool.importlinter]) with lint-imports.

The folders solver/, fab/, sim/ and manual/ install as dissect.solver,
dissect.fab, dissect.sim and dissect.manual (setuptools' package-dir), but
import-linter reads a package from disk and finds only dissect/. So the
packages are copied into a temporary tree laid out as installed, and
lint-imports runs on that copy.

    python tests/import_contracts.py     # exit status 0 when every contract holds

`layout(dest)` builds the tree (tests/test_architecture.py also uses it to
check that a wrong-way import fails).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def layout(dest: Path) -> Path:
    """Copy every package of pyproject's [tool.setuptools.package-dir] to
    dest/<dotted/name>; returns dest."""
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    for name, folder in sorted(conf["package-dir"].items()):
        shutil.copytree(
            ROOT / folder,
            dest / name.replace(".", "/"),
            dirs_exist_ok=True,
            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
        )
    return dest


def run(tree: Path) -> subprocess.CompletedProcess:
    """lint-imports with pyproject's contracts on the installed-layout `tree`."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    exe = Path(sys.executable).with_name("lint-imports")
    return subprocess.run(
        [str(exe), str(ROOT / "pyproject.toml"), "--no-cache", "--no-logo"],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
    )


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        r = run(layout(Path(tmp)))
    sys.stdout.write(r.stdout)
    sys.stderr.write(r.stderr)
    return r.returncode


if __name__ == "__main__":
    sys.exit(main())
