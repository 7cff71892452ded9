"""Options that several commands take, declared once (``--records`` by every command that
reads or writes a records dir; ``--seeds``, ``--budget`` and ``--set`` by plan and launch).

A leaf module: it imports typer only, so a ``*_cmds`` module may import it without
importing another command module.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

#: the records dir a command reads or writes unless ``--records`` says another
RECORDS_DEFAULT = Path("run_records")


def records_option(help: str = "records directory", *, also: bool = False) -> Any:
    """``--records DIR``; ``also``: a records dir the command also writes or checks when given
    (default None: it does not), else the one it works in (default ``run_records``)."""
    return typer.Option(None if also else RECORDS_DEFAULT, "--records", metavar="DIR", help=help)


def seeds_option() -> Any:
    return typer.Option(
        None, "--seeds", min=1, metavar="N", help="seeds 1..N (default: the sweep's seeds)"
    )


def budget_option() -> Any:
    return typer.Option(
        None,
        "--budget",
        metavar="NAME",
        help="a budget named in the sweep file's budgets: (the shipped sweeps: smoke, quick), or none for the schema's own (the paper's); default: the sweep's default_budget; `ablate plan SWEEP --json` shows the one planned",
    )


def sets_option() -> Any:
    return typer.Option(
        [],
        "--set",
        metavar="PATH=VALUE",
        help="override a dotted field (value read as YAML, e.g. ppo.gamma=0.98), repeatable; "
        "not the varied field",
    )
