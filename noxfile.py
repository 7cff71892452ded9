"""nox sessions: tests, fast, lint, typecheck, gate.

Every session that imports ablate installs torch==2.13.0 first, so that installing
ablate's dependencies can never pull in another torch build; then ablate itself with its
dev and ray extras and the foreign trainers the tests run (hydra, wandb, rl_zoo3), every
install constrained by scripts/constraints.txt as scripts/bootstrap.sh does (mjlab, which
needs another MuJoCo, lives in bootstrap's .venv-mjlab; its tests skip without it). ``nox -s gate`` is the drift gate CI runs: every locked sweep under
sweeps/ re-resolved with the current code and compared with its lock. ``nox -s fast`` is
the tier to run before every commit: the suite without the tests marked ``slow``.
"""

from __future__ import annotations

import nox

nox.options.sessions = ["lint", "typecheck", "gate", "tests"]
nox.options.reuse_existing_virtualenvs = True

PYTHON = "3.11"


def install(session: nox.Session) -> None:
    session.install("torch==2.13.0")
    session.install("-e", ".[dev,ray,hydra,wandb,rl_zoo3]", "-c", "scripts/constraints.txt")


@nox.session(python=PYTHON)
def tests(session: nox.Session) -> None:
    """The whole suite (the README's test command)."""
    install(session)
    session.run("python", "-m", "pytest", "-q", "-p", "no:cacheprovider", *session.posargs)


@nox.session(python=PYTHON)
def fast(session: nox.Session) -> None:
    """The suite without the tests marked slow (training, launches, Ray, fault cuts, browser)."""
    install(session)
    session.run(
        "python", "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "not slow", *session.posargs
    )


@nox.session(python=PYTHON)
def lint(session: nox.Session) -> None:
    """ruff over the package, the tests and this file."""
    install(session)
    session.run("ruff", "check", "ablate", "tests", "noxfile.py", *session.posargs)


@nox.session(python=PYTHON)
def typecheck(session: nox.Session) -> None:
    """mypy over the package (configured in pyproject.toml)."""
    install(session)
    session.run("mypy", *session.posargs)


@nox.session(python=PYTHON)
def gate(session: nox.Session) -> None:
    """The drift gate: exit 1 if any locked sweep no longer resolves to its lock."""
    install(session)
    session.run("ablate", "check", *session.posargs)
