"""The typer app. Each command module registers its commands on ``app`` (or ``bench_app``).

Command modules import heavy packages (torch, mujoco, ray) inside the command
bodies only, so that ``ablate plan`` and friends start without them.
"""

from __future__ import annotations

import typer

app = typer.Typer(
    name="ablate",
    help="Honest single-variable ablations for multi-objective robot RL.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
bench_app = typer.Typer(help="Benchmarks, measured as ratios against a baseline in the same run.", no_args_is_help=True)
app.add_typer(bench_app, name="bench")

# Registration order is the order of `ablate --help`.
from ablate.cli import spec_cmds  # noqa: E402,F401,I001  plan, diff, lock, check, show
from ablate.cli import train_cmds  # noqa: E402,F401  train, bench train
from ablate.cli import sim_cmds  # noqa: E402,F401  bench env
from ablate.cli import launch_cmds  # noqa: E402,F401  launch, status
from ablate.cli import report_cmds  # noqa: E402,F401  eval, report
from ablate.cli import audit_cmds  # noqa: E402,F401  audit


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
