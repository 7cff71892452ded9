"""The ``ablate`` app, composed of one typer app per command module.

Each ``*_cmds`` module owns its commands on its own ``typer.Typer()`` (``app``, and
``bench_app`` for its ``ablate bench`` command) and imports nothing from here; this
module merges them, nameless, into the top level and into the ``bench`` group. The
command modules import heavy packages (torch, mujoco, ray) inside the command bodies
only, so that ``ablate plan`` and friends start without them.
"""

from __future__ import annotations

import typer
from typer.core import TyperOption

from ablate.cli import (
    audit_cmds,
    export_cmds,
    launch_cmds,
    report_cmds,
    sim_cmds,
    spec_cmds,
    train_cmds,
    trainers_cmds,
)

_display_type_rich = TyperOption.display_type_rich


def _flag_aware_display_type(self: TyperOption, ctx: typer.Context) -> str | None:
    # typer's rich help prints `--json <bool>` for a flag, which reads as if it took a
    # value (and `--json true` is refused); a flag takes none, so it shows no type.
    if self.is_flag:
        return None
    return _display_type_rich(self, ctx)


TyperOption.display_type_rich = _flag_aware_display_type  # type: ignore[method-assign,assignment]

app = typer.Typer(
    name="ablate",
    help="Honest single-variable ablations for multi-objective robot RL.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
# The order here is the order of `ablate --help` and of `ablate bench --help`.
for commands in (
    spec_cmds.app,
    train_cmds.app,
    launch_cmds.app,
    report_cmds.app,
    audit_cmds.app,
    trainers_cmds.app,
):
    app.add_typer(commands)  # no name: the commands join the top level
bench_app = typer.Typer(
    help="Benchmarks, measured as ratios against a baseline in the same run.", no_args_is_help=True
)
for commands in (train_cmds.bench_app, sim_cmds.bench_app, launch_cmds.bench_app):
    bench_app.add_typer(commands)
app.add_typer(bench_app, name="bench")
app.add_typer(export_cmds.export_app, name="export")


def main() -> None:
    """Entry point: every error a user can act on is one line on stderr, no traceback.

    Bad input (``UserError``) exits 2; the filesystem refusing a read or write
    (``FileFault``, raised at ablate's read and write boundaries) exits 1, or 2 for a path
    of the wrong kind. An ``OSError`` no boundary named is the last line of defence: the
    same one line, naming its path and the command. typer/click usage errors (unknown
    option, missing argument) keep click's exit code 2.
    """
    import sys

    from ablate.errors import FileFault, UserError

    try:
        app()
    except (UserError, FileFault) as err:
        print(f"ablate: error: {err}", file=sys.stderr)
        sys.exit(err.exit_code)
    except BrokenPipeError:  # the reader of stdout went away (`ablate status | head`)
        sys.exit(1)
    except OSError as exc:
        command = next((a for a in sys.argv[1:] if not a.startswith("-")), None)
        doing = f"access it for `ablate {command}`" if command else "access it"
        err = FileFault.of(exc, doing=doing)
        print(f"ablate: error: {err}", file=sys.stderr)
        sys.exit(err.exit_code)
