"""Real filesystems that refuse: a small tmpfs (disk full), a read-only remount, no permission.

Each needs what a test process may lack: ``mount`` (root, or a user namespace) for the
tmpfs and its read-only remount; for a missing permission, a child process without
``CAP_DAC_OVERRIDE``/``CAP_DAC_READ_SEARCH`` (root bypasses permission bits otherwise).
Where that is not permitted the calling test is skipped, saying why.
"""

from __future__ import annotations

import errno
import hashlib
import os
import shutil
import stat
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from tests.helpers import REPO

#: capabilities that let root ignore permission bits (linux/capability.h)
_CAP_DAC_OVERRIDE = 1
_CAP_DAC_READ_SEARCH = 2
_PR_CAPBSET_DROP = 24


def mount_tmpfs(point: Path, size: str, request: pytest.FixtureRequest) -> Path:
    """A fresh tmpfs of ``size`` (``"16m"``) at ``point``, unmounted when the test ends."""
    if sys.platform != "linux" or shutil.which("mount") is None:
        pytest.skip("needs Linux with mount(8) for a real tmpfs")
    point.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size},mode=0755", "tmpfs", str(point)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.skip(f"mounting a tmpfs is not permitted here: {done.stderr.strip()}")
    request.addfinalizer(lambda: subprocess.run(["umount", "-l", str(point)], check=False))
    return point


def remount_read_only(point: Path) -> None:
    subprocess.run(["mount", "-o", "remount,ro", str(point)], check=True)


def remount_read_write(point: Path) -> None:
    subprocess.run(["mount", "-o", "remount,rw", str(point)], check=True)


def fill(point: Path, *, leave: int) -> Path:
    """Fill the filesystem at ``point`` but ``leave`` bytes (rounded to its pages): a filler file."""
    filler = point / "filler.bin"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        block = b"\0" * 4096
        written = 0
        while True:
            try:
                written += os.write(fd, block)
            except OSError as exc:
                if exc.errno != errno.ENOSPC:
                    raise
                break
        os.ftruncate(fd, max(0, written - leave))
    finally:
        os.close(fd)
    return filler


def tree(root: Path) -> dict[str, Any]:
    """Every entry under ``root`` with its kind, mode and (files) sha256 and mtime: all of it."""
    out: dict[str, Any] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in sorted(dirnames + filenames):
            p = Path(dirpath) / name
            st = p.lstat()
            rel = str(p.relative_to(root))
            if stat.S_ISREG(st.st_mode):
                digest = hashlib.sha256(p.read_bytes()).hexdigest()
                out[rel] = ("file", st.st_mode, digest, st.st_mtime_ns)
            else:
                out[rel] = ("other", st.st_mode)
    return out


def _drop_dac_capabilities() -> None:
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH):
        if libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def ablate_without_dac(*args: str | Path) -> subprocess.CompletedProcess[str]:
    """``python -m ablate ARGS`` in a child that permission bits bind (root included)."""
    preexec: Callable[[], None] | None = _drop_dac_capabilities if os.geteuid() == 0 else None
    try:
        return subprocess.run(
            [sys.executable, "-m", "ablate", *map(str, args)],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=300,
            preexec_fn=preexec,
        )
    except subprocess.SubprocessError as exc:
        pytest.skip(f"cannot drop the permission-bypassing capabilities here: {exc}")


def assert_one_line_error(result: subprocess.CompletedProcess[str], code: int, *words: str) -> str:
    """Exit ``code``, no traceback, and stderr ending in one ``ablate: error:`` line naming ``words``."""
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    assert result.returncode == code, (result.returncode, result.stderr[-3000:])
    errors = [line for line in result.stderr.splitlines() if line.startswith("ablate: error: ")]
    assert len(errors) == 1, result.stderr
    assert result.stderr.rstrip("\n").splitlines()[-1] == errors[0], result.stderr
    for word in words:
        assert word in errors[0], (word, errors[0])
    return errors[0]
