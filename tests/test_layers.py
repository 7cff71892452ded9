"""The layer contract of docs/architecture.md, as import-linter checks it (pyproject.toml).

Imports point down the layers and no package's modules import each other in a cycle. The
contracts are checked on the package as it is, and on a copy with one import added that
breaks each of them: so a contract that no longer looks at anything fails here too.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import REPO

# lint-imports, the console script, run by this interpreter wherever the venv's bin is
LINT = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"


def lint_imports(root: Path) -> subprocess.CompletedProcess[str]:
    """import-linter over the ``ablate`` package under ``root``, with root's pyproject.toml."""
    return subprocess.run(
        [sys.executable, "-c", LINT, "--no-cache", "--no-logo"],
        cwd=root,
        env={**os.environ, "PYTHONPATH": str(root)},
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_package_keeps_its_layer_contracts() -> None:
    result = lint_imports(REPO)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Contracts: 2 kept, 0 broken." in result.stdout


@pytest.mark.parametrize(
    ("module", "added", "broken", "names"),
    [
        (  # spec resolves records below the report: importing the report is upward
            "spec/analysis.py",
            "from ablate.report import build  # noqa: F401",
            "imports point down the layers of docs/architecture.md BROKEN",
            "ablate.spec.analysis -> ablate.report.build",
        ),
        (  # the run-directory layer sits below the launch that uses it
            "rundir/analysis_journal.py",
            "from ablate.run import launch  # noqa: F401",
            "imports point down the layers of docs/architecture.md BROKEN",
            "ablate.rundir.analysis_journal -> ablate.run.launch",
        ),
        (  # rundir and sim share a row: neither imports the other
            "rundir/verify.py",
            "from ablate.sim import model  # noqa: F401",
            "imports point down the layers of docs/architecture.md BROKEN",
            "ablate.rundir.verify -> ablate.sim.model",
        ),
        (  # the compiled passes import compiled_sums; it must not import them back
            "sim/compiled_sums.py",
            "from ablate.sim import compiled_rewards  # noqa: F401",
            "no import cycle between the modules of a package BROKEN",
            ".compiled_sums -> .compiled_rewards",
        ),
        (  # the report's views render its data model; the model must not import a view back
            "report/model.py",
            "from ablate.report import markdown  # noqa: F401",
            "no import cycle between the modules of a package BROKEN",
            ".model -> .markdown",
        ),
    ],
)
def test_one_added_import_breaks_a_contract(
    tmp_path: Path, module: str, added: str, broken: str, names: str
) -> None:
    shutil.copytree(
        REPO / "ablate",
        tmp_path / "ablate",
        ignore=shutil.ignore_patterns("__pycache__", "robots"),
    )
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / "ablate" / module
    target.write_text(target.read_text() + f"\n{added}\n")
    result = lint_imports(tmp_path)
    assert result.returncode == 1, result.stdout + result.stderr
    assert broken in result.stdout
    assert names in result.stdout
