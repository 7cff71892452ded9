"""The typer app. Each command module registers its commands on ``app`` (or ``bench_app``).

Command modules import heavy packages (torch, mujoco, ray) inside the command
bodies only, so that ``ablate plan`` and friends start without them.
"""

from __future__ import annotations

import typer
from typer.core import TyperOption

_display_type_rich = TyperOption.display_type_rich


def _flag_aware_display_type(self: TyperOption, ctx: typer.Context) -> str | None:
    # typer's rich help prints `--json <bool>` for a flag, which reads as if it took a
    # value (and `--json true` is refused); a flag takes none, so it shows no type.
    if self.is_flag:
        return None
    return _display_type_rich(self, ctx)


TyperOption.display_type_rich = _flag_aware_display_type  # type: ignore[method-assign]

app = typer.Typer(
    name="ablate",
    help="Honest single-variable ablations for multi-objective robot RL.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
bench_app = typer.Typer(
    help="Benchmarks, measured as ratios against a baseline in the same run.", no_args_is_help=True
)
app.add_typer(bench_app, name="bench")
export_app = typer.Typer(
    help="A sweep's data for other tools (spreadsheets).", no_args_is_help=True
)
app.add_typer(export_app, name="export")

# Registration order is the order of `ablate --help`.
from ablate.cli import spec_cmds  # noqa: E402,F401,I001  plan, diff, lock, check, show
from ablate.cli import train_cmds  # noqa: E402,F401  train, bench train
from ablate.cli import sim_cmds  # noqa: E402,F401  bench env
from ablate.cli import launch_cmds  # noqa: E402,F401  launch, status
from ablate.cli import report_cmds  # noqa: E402,F401  eval, report
from ablate.cli import export_cmds  # noqa: E402,F401  export csv


def main() -> None:
    """Entry point: bad input (``UserError``) is one line on stderr and exit code 2, no traceback.

    typer/click usage errors (unknown option, missing argument) keep click's exit code 2.
    """
    import sys

    from ablate.errors import UserError

    try:
        app()
    except UserError as err:
        print(f"ablate: error: {err}", file=sys.stderr)
        sys.exit(err.exit_code)
