"""Bounded reads: every file ablate reads is a regular file, read to a hard byte limit.

A FIFO, a device, a socket or a directory given as a sweep, an ``extends``, a robot model,
or planted in a run directory is refused with one line naming the file and what it is,
at once (a FIFO is never opened blocking, a device never read), and nothing is written.
Each case runs under a timeout: a read that blocks fails the test instead of hanging it.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from ablate.io import BrokenFile, UnreadableFile, read_bounded
from tests.helpers import ablate
from tests.integrity.helpers import run_cli, tree
from tests.integrity.test_corpus import BASE_SWEEP, _merge

pytestmark = pytest.mark.timeout(60)


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def _sweep(path: Path, **changes: object) -> Path:
    path.write_text(yaml.safe_dump(_merge(BASE_SWEEP, dict(changes))))
    return path


@pytest.fixture
def unix_socket(tmp_path: Path) -> Iterator[Path]:
    path = tmp_path / "model.sock"
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(path))
        yield path


def _refused(args: list[str], root: Path, message: str) -> None:
    """``ablate ARGS`` exits 2 with the one line ``message`` ends, and changes nothing."""
    before = tree(root)
    code, out, err = run_cli(args)
    assert code == 2, f"exit {code}\nstdout: {out[-2000:]}\nstderr: {err}"
    assert err.startswith("ablate: error: ") and err.count("\n") == 1, err
    assert err.rstrip("\n").endswith(message), err
    assert tree(root) == before


def test_a_fifo_given_as_the_sweep_is_refused_at_once(tmp_path: Path) -> None:
    fifo = _fifo(tmp_path / "sweep.yaml")
    _refused(
        ["plan", str(fifo)],
        tmp_path,
        f"{fifo}: is a FIFO (named pipe); a sweep YAML file is a regular file",
    )


def test_a_device_given_as_the_sweep_is_never_read(tmp_path: Path) -> None:
    _refused(
        ["plan", "/dev/zero", "--records", str(tmp_path / "records")],
        tmp_path,
        "/dev/zero: is a character device; a sweep YAML file is a regular file",
    )


def test_a_directory_given_as_the_sweep_says_so(tmp_path: Path) -> None:
    folder = tmp_path / "sweep.yaml"
    folder.mkdir()
    _refused(
        ["plan", str(folder)],
        tmp_path,
        f"{folder}: is a directory; a sweep YAML file is a regular file",
    )


def test_a_fifo_as_the_extends_is_refused(tmp_path: Path) -> None:
    fifo = _fifo(tmp_path / "base.yaml")
    sweep = tmp_path / "sweep.yaml"
    data = {k: v for k, v in BASE_SWEEP.items() if k != "base"} | {"extends": str(fifo)}
    sweep.write_text(yaml.safe_dump(data))
    _refused(
        ["plan", str(sweep)],
        tmp_path,
        f"{fifo}: is a FIFO (named pipe); a run-spec YAML file is a regular file",
    )


def test_a_fifo_as_the_robot_model_is_refused(tmp_path: Path) -> None:
    fifo = _fifo(tmp_path / "model.xml")
    sweep = _sweep(tmp_path / "sweep.yaml", base={"robot": {"mjcf": str(fifo)}})
    _refused(
        ["plan", str(sweep)],
        tmp_path,
        f"robot.mjcf: {fifo}: is a FIFO (named pipe); a robot model (MJCF) is a regular file",
    )


def test_a_socket_as_the_robot_model_is_refused(tmp_path: Path, unix_socket: Path) -> None:
    sweep = _sweep(tmp_path / "sweep.yaml", base={"robot": {"mjcf": str(unix_socket)}})
    _refused(
        ["plan", str(sweep)],
        tmp_path,
        f"robot.mjcf: {unix_socket}: is a socket; a robot model (MJCF) is a regular file",
    )


def test_the_real_entry_point_refuses_a_fifo_within_its_timeout(tmp_path: Path) -> None:
    fifo = _fifo(tmp_path / "sweep.yaml")
    result = ablate("plan", fifo, timeout=60)  # a blocking open would hang past it
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr == (
        f"ablate: error: {fifo}: is a FIFO (named pipe); a sweep YAML file is a regular file\n"
    )


# --------------------------------------------------------------------------- the reader itself


def test_the_limit_holds_where_stat_says_nothing() -> None:
    """/proc files say size 0 and hold more: the reader stops at limit + 1 bytes, whatever stat says."""
    cpuinfo = Path("/proc/cpuinfo")
    if not cpuinfo.is_file() or cpuinfo.stat().st_size != 0:
        pytest.skip("needs Linux's /proc/cpuinfo, whose stat size is 0")
    with pytest.raises(BrokenFile) as exc:
        read_bounded(cpuinfo, limit=16, what="status.json")
    assert str(exc.value) == (
        "/proc/cpuinfo: holds more than 16 bytes; a status.json is at most 16 bytes"
    )
    assert len(read_bounded(cpuinfo, limit=1 << 20, what="file")) > 16


def test_a_file_over_its_limit_is_refused_by_its_size(tmp_path: Path) -> None:
    path = tmp_path / "status.json"
    path.write_bytes(b" " * 1001)
    with pytest.raises(BrokenFile) as exc:
        read_bounded(path, limit=1000, what="status.json")
    assert str(exc.value) == f"{path}: is 1,001 bytes; a status.json is at most 1,000 bytes"
    assert read_bounded(path, limit=1001, what="status.json") == b" " * 1001


def test_a_link_is_refused_where_links_are_not_followed(tmp_path: Path) -> None:
    (tmp_path / "real.json").write_text("{}")
    link = tmp_path / "status.json"
    link.symlink_to(tmp_path / "real.json")
    assert read_bounded(link, limit=10, what="file") == b"{}"
    with pytest.raises(UnreadableFile, match="is a symbolic link; a status.json is a regular"):
        read_bounded(link, limit=10, what="status.json", links=False)


# --------------------------------------------------------------------------- planted in a run dir


@pytest.fixture(scope="module")
def fabricated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from tests.integrity.helpers import fabricated_records

    return fabricated_records(tmp_path_factory.mktemp("bounds") / "records")


@pytest.mark.parametrize("command", ["report", "eval"])
def test_a_fifo_planted_as_status_json_is_refused_by_report_and_eval(
    command: str, fabricated: Path, tmp_path: Path
) -> None:
    import shutil

    records = tmp_path / "records"
    shutil.copytree(fabricated, records)
    run = sorted(p for p in (records / "critic_only").iterdir() if p.is_dir())[0]
    (run / "status.json").unlink()
    fifo = _fifo(run / "status.json")
    target = "critic_only" if command == "report" else str(run)
    _refused(
        [command, target, "--records", str(records)],
        tmp_path,
        f"{run}: cannot be verified: {fifo}: is a FIFO (named pipe); a status.json is a "
        "regular file",
    )
