"""Options that several commands take, declared once (``ablate plan`` and ``ablate launch``).

A leaf module: it imports typer only, so a ``*_cmds`` module may import it without
importing another command module.
"""

from __future__ import annotations

from typing import Any

import typer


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
