"""What a run's bits depend on besides the code and its record: the machine's numerics.

The same record and seed give bit-identical results on one machine. Across machines they
need not: numpy dispatches exp, tanh and arccos to the widest SIMD its CPU offers (AVX-512
and AVX2 give other last bits), and numpy, MuJoCo and torch each compute with their own
release. A trajectory that parts by one bit stays parted (a curriculum level passed one
iteration later is another run), so the same seed on two machines is, in effect, two
seeds. ``status.json`` says on which platform a run trained and ``eval.json`` on which it
was evaluated; the report counts them, so that numbers that differ for the machine are
not taken for numbers that differ for the code.

Reads ``/proc/cpuinfo`` and package metadata; imports no torch or MuJoCo.
"""

from __future__ import annotations

import functools
import hashlib
import platform
from importlib import metadata


@functools.lru_cache(maxsize=1)
def _cpuinfo() -> tuple[str, str]:
    """(model name, the whole ``flags`` line) of the first CPU; empty where /proc/cpuinfo is absent."""
    model, flags = "", ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and not model:
                    model = value.strip()
                elif line.startswith("flags") and not flags:
                    flags = line
                if model and flags:
                    break
    except OSError:
        pass
    return model or platform.processor() or "unknown cpu", flags


def cpu_flags_digest() -> str:
    """The first 12 hex digits of sha256 over /proc/cpuinfo's first ``flags`` line, newline
    included: two CPUs of one model name with other instruction sets (a VM may hide some)
    differ here. The pinned rollouts key their digests on it."""
    return hashlib.sha256(_cpuinfo()[1].encode()).hexdigest()[:12]


def _numpy_simd() -> str:
    """The SIMD targets beyond its baseline that numpy dispatches to on this CPU."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # a numpy without these private names
        return "unknown"
    found = [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]
    return "+".join(found) or "baseline only"


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "absent"


@functools.lru_cache(maxsize=1)
def numerics_platform() -> str:
    """One line naming what a run's floating point depends on besides code and record:

    ``x86_64 AMD EPYC (cpu flags 0b055c5f50e5), numpy 2.4.6 SIMD X86_V3, mujoco 4.2.0,
    torch 2.13.0+cpu`` (:func:`cpu_flags_digest`).
    """
    return (
        f"{platform.machine()} {_cpuinfo()[0]} (cpu flags {cpu_flags_digest()}), "
        f"numpy {_version('numpy')} SIMD {_numpy_simd()}, mujoco {_version('mujoco')}, "
        f"torch {_version('torch')}"
    )
