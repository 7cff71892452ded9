"""Commands registered on the typer app (owner: see docs/architecture.md)."""

from __future__ import annotations

from ablate.cli import app, bench_app  # noqa: F401
