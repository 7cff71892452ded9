"""The composed ``ablate`` app: every command present, in ``--help``'s order; bad input is one line.

Each ``*_cmds`` module owns a ``typer.Typer()``; ``ablate/cli/__init__.py`` merges them.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest
import typer

import ablate.cli
from ablate.cli import app, main
from tests.helpers import REPO

TOP_LEVEL = (
    "plan",
    "diff",
    "lock",
    "check",
    "show",
    "train",
    "launch",
    "status",
    "eval",
    "report",
    "audit",
    "import",
)
BENCH = ("train", "env", "launch")
EXPORT = ("csv",)


def test_every_command_is_composed_in_order() -> None:
    top = typer.main.get_group(app)
    assert list(top.commands) == [*TOP_LEVEL, "bench", "export"]
    bench = top.commands["bench"]
    assert isinstance(bench, type(top))
    assert list(bench.commands) == list(BENCH)
    assert list(top.commands["export"].commands) == list(EXPORT)


def _listed(help_text: str) -> list[str]:
    """The command names of a rich ``--help``'s Commands panel, in order."""
    panel = help_text.split("Commands", 1)[1]
    # a row starts at the panel's edge; a wrapped description is indented under its row
    return [line[2:].split(" ", 1)[0] for line in panel.splitlines() if line[2:3].isalpha()]


@pytest.mark.parametrize(
    ("args", "names"),
    [((), (*TOP_LEVEL, "bench", "export")), (("bench",), BENCH), (("export",), EXPORT)],
)
def test_help_lists_the_commands_in_order(args: tuple[str, ...], names: tuple[str, ...]) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "ablate", *args, "--help"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        env={"COLUMNS": "100", "PATH": "/usr/bin:/bin"},
    )
    assert result.returncode == 0, result.stderr
    assert _listed(result.stdout) == list(names)


def test_command_modules_import_nothing_from_the_cli_package() -> None:
    """No import loop: the composition imports the modules, never the other way round."""
    cli_dir = Path(ablate.cli.__file__).parent
    modules = sorted(cli_dir.glob("*_cmds.py"))
    composed = {
        alias.name
        for node in ast.walk(ast.parse((cli_dir / "__init__.py").read_text()))
        if isinstance(node, ast.ImportFrom) and node.module == "ablate.cli"
        for alias in node.names
    }
    # every command module is composed, and nothing else is imported from the package
    assert {p.stem for p in modules} == composed
    for path in modules:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "ablate.cli":
                raise AssertionError(
                    f"{path.name} imports {[a.name for a in node.names]} from ablate.cli"
                )


# Bad input of each command: (arguments, a piece of the one line that names what is wrong).
BAD_INPUT = [
    (("plan", "{tmp}/missing.yaml"), "missing.yaml: no such sweep YAML file"),
    (("diff", "{tmp}/a.yaml", "{tmp}/b.yaml"), "a.yaml: no such run-spec YAML file"),
    (("lock", "{tmp}/missing.yaml"), "missing.yaml: no such sweep YAML file"),
    (("check", "{tmp}/missing.yaml"), "missing.yaml: has no lock"),
    (("show", "nope", "--records", "{tmp}"), "nope: is neither"),
    (("train", "{tmp}/nope"), "nope: does not exist"),
    (("launch", "{tmp}/missing.yaml", "--records", "{tmp}/records"), "no such sweep YAML file"),
    (("status", "nope", "--records", "{tmp}"), "no runs of sweep 'nope'"),
    (("eval", "nope", "--records", "{tmp}"), "'nope' is neither"),
    (("report", "nope", "--records", "{tmp}"), "no sweep 'nope'"),
    (("audit", "{tmp}/a", "{tmp}/b", "--records", "{tmp}"), "a: is neither"),
    (("bench", "env", "--mjcf", "{tmp}/no.xml"), "robot.mjcf: MJCF file"),
    (("export", "csv", "nope", "--records", "{tmp}"), "no runs of sweep 'nope'"),
]


@pytest.mark.parametrize(
    ("args", "says"), BAD_INPUT, ids=lambda a: " ".join(a[:2]) if isinstance(a, tuple) else None
)
def test_bad_input_is_one_line_exit_2_nothing_written(
    args: tuple[str, ...],
    says: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)  # defaults such as run_records/ would land here
    monkeypatch.setattr(sys, "argv", ["ablate", *(a.format(tmp=tmp_path) for a in args)])
    with pytest.raises(SystemExit) as exit_:
        main()
    out = capsys.readouterr()
    assert exit_.value.code == 2
    assert out.out == ""
    assert out.err.startswith("ablate: error: ") and out.err.count("\n") == 1, out.err
    assert says in out.err
    assert list(tmp_path.iterdir()) == []


def test_a_usage_error_keeps_clicks_exit_2() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "ablate", "plan", "--no-such-option", "x.yaml"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2 and "No such option" in result.stderr
    assert "Traceback" not in result.stderr
