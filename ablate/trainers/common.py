"""What adapters share: file digests, the seed's location, reading a dump mapping.

stdlib + the dump reader; no trainer package.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.spec.paths import flatten

__all__ = ["dump_sha256", "find_seed", "require_mapping", "sha256_file"]

SEED_KEY = "seed"


def sha256_file(path: Path) -> str:
    """sha256 hex of a file's bytes (read in 1 MiB chunks)."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def dump_sha256(root: Path, files: Iterable[Path]) -> dict[str, str]:
    """{path relative to ``root`` (posix): sha256} of each file read."""
    return {Path(f).relative_to(root).as_posix(): sha256_file(f) for f in files}


def find_seed(config: dict[str, Any], exclude: Iterable[str] = ()) -> str | None:
    """The seed's path in ``config``: a top-level ``seed``, else the shallowest leaf named
    ``seed`` (ties: the first in sorted order), outside the subtrees ``exclude``; None: none."""
    if SEED_KEY in config:
        return SEED_KEY
    skip = tuple(exclude)
    found = []
    for path, _ in flatten(config):
        tail = path.rsplit(".", 1)[-1]
        if tail != SEED_KEY or any(path == s or path.startswith(s + ".") for s in skip):
            continue
        found.append(path)
    if not found:
        return None
    return min(found, key=lambda p: (p.count("."), p))


def require_mapping(data: Any, *, file: Path, what: str) -> dict[str, Any]:
    """``data`` as a mapping with string keys, or a UserError naming the file."""
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise UserError(
            f"holds a {type(data).__name__}, not a mapping; a {what} is a mapping of fields",
            file=str(file),
        )
    bad = [k for k in data if not isinstance(k, str)]
    if bad:
        raise UserError(
            f"has the non-string key {bad[0]!r}; a {what}'s keys are field names", file=str(file)
        )
    return data
