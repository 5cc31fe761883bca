"""The project's rules, checked: import contracts (docs/architecture.md), ruff, and that
library errors speak of parameters, not command-line options."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import import_contracts  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = [
    "dissect/core",
    "dissect/render",
    "dissect/pipeline.py",
    "dissect/batch.py",
    "dissect/batch_forms.py",
    "solver",
    "fab",
    "sim",
    "manual",
]


def test_import_contracts_hold():
    with _tree() as tree:
        r = import_contracts.run(tree)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize(
    "module, line",
    [
        (
            "dissect/fab/orient.py",
            "from dissect.solver.design import search",
        ),  # a stage imports another
        ("dissect/core/grid.py", "from dissect.render import draw"),  # the core imports up
        (
            "dissect/sim/simulation.py",
            "from dissect import pipeline",
        ),  # a stage imports the pipeline
        ("dissect/solver/design/search.py", "from dissect.solver.interlock import exact"),
        ("dissect/pipeline.py", "from dissect import batch"),  # the pipeline imports the batch
    ],
)
def test_a_wrong_way_import_breaks_a_contract(module, line):
    with _tree() as tree:
        path = tree / module
        path.write_text(path.read_text() + f"\n{line}  # added by the test\n")
        r = import_contracts.run(tree)
    assert r.returncode != 0 and "BROKEN" in r.stdout, r.stdout


def test_ruff_lint_and_format():
    ruff = Path(sys.executable).with_name("ruff")
    for cmd in (["check", "."], ["format", "--check", "."]):
        r = subprocess.run([str(ruff), *cmd], cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, f"ruff {' '.join(cmd)}:\n{r.stdout}{r.stderr}"


def test_library_errors_name_parameters_not_options():
    """Only dissect/cli knows option names: a raise outside it names `parameters`
    (other programs' options, prusa-slicer's, excepted)."""
    raise_re = re.compile(r"raise \w+\((?:[^()]|\([^()]*\))*\)", re.S)
    bad = []
    for top in LIBRARY:
        p = ROOT / top
        for f in [p] if p.is_file() else sorted(p.rglob("*.py")):
            for m in raise_re.finditer(f.read_text()):
                text = m.group(0).replace("prusa-slicer --", "")  # the slicer's own options
                if re.search(r"(?<![\w-])--[a-z]", text):
                    bad.append(f"{f.relative_to(ROOT)}: {m.group(0)[:80]}")
    assert not bad, "\n".join(bad)


class _tree:
    def __enter__(self):
        import tempfile

        self._tmp = tempfile.TemporaryDirectory()
        return import_contracts.layout(Path(self._tmp.name))

    def __exit__(self, *exc):
        self._tmp.cleanup()
