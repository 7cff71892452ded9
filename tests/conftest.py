"""Suite-wide: the throughput cache of ``ablate plan``/``launch`` estimates lives in a temp dir.

A test run then neither reads a developer's cached calibrations nor leaves its own behind;
the subprocesses the tests start inherit the variable.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest


@pytest.fixture(scope="session", autouse=True)
def _throughput_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    before = os.environ.get("ABLATE_CACHE_DIR")
    os.environ["ABLATE_CACHE_DIR"] = str(tmp_path_factory.mktemp("ablate-cache"))
    yield
    if before is None:
        os.environ.pop("ABLATE_CACHE_DIR", None)
    else:
        os.environ["ABLATE_CACHE_DIR"] = before
