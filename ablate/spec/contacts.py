"""The robot's contact model (``robot.contacts``): which geoms may touch what.

One rule, used twice: resolution applies it to the MJCF's geoms (parsed, not compiled) to
write what the mode implies into the record (``derived.contacts``), and the sim applies
it to the ``MjSpec`` before compiling (``ablate.sim.model``), so that the record says
exactly what the compiled model does (a test reads the bits back).

Modes:

- ``full``: the MJCF's own ``contype``/``conaffinity``, unchanged (self-collision
  wherever the MJCF has it);
- ``floor_only``: every robot geom that can collide in the MJCF collides with the world's
  geoms (the floor) and never with the robot;
- ``feet_only``: only those on the feet (``robot.foot_bodies`` and their descendants)
  collide, with the world only; every other robot geom is contact-free.

World geoms (the floor) are never changed. A robot geom the rule keeps colliding gets
``contype=1, conaffinity=0``: it touches any world geom whose conaffinity has bit 0 (a
floor of the default 1/1 or of 0/1) and no robot geom, whose conaffinity is then 0.

stdlib only: imported by resolution (plan, diff, lock, check).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

ContactMode = Literal["full", "floor_only", "feet_only"]
CONTACT_MODES: tuple[ContactMode, ...] = ("full", "floor_only", "feet_only")
WORLD = "world"
# the bits of a robot geom that touches the world only
FLOOR_CONTACT_BITS = (1, 0)
NO_CONTACT_BITS = (0, 0)


@dataclass(frozen=True)
class GeomBits:
    """One geom of the MJCF: the body it is on and its collision bits."""

    body: str
    contype: int
    conaffinity: int

    @property
    def collides(self) -> bool:
        return bool(self.contype or self.conaffinity)


@dataclass(frozen=True)
class ContactLayout:
    """What a mode makes of a model's geoms: new bits per geom, in the given order."""

    bits: tuple[tuple[int, int], ...]
    colliding_bodies: tuple[str, ...]  # robot bodies with a geom that can touch something
    contact_geoms: int  # robot geoms that can touch something
    self_collision: bool  # some two robot geoms' bits let them touch


def subtree(parents: dict[str, str], roots: Iterable[str]) -> set[str]:
    """The bodies at or below ``roots``; ``parents`` maps body -> parent body."""
    roots = set(roots)
    out = set()
    for body in parents:
        b: str | None = body
        while b is not None and b != WORLD:
            if b in roots:
                out.add(body)
                break
            b = parents.get(b)
    return out | roots


def layout(
    mode: ContactMode,
    geoms: Sequence[GeomBits],
    parents: dict[str, str],
    foot_bodies: Sequence[str],
) -> ContactLayout:
    """The collision bits ``mode`` gives each of ``geoms`` (all of a model's, world ones included)."""
    if mode not in CONTACT_MODES:
        raise ValueError(f"unknown contact mode {mode!r}; allowed: {', '.join(CONTACT_MODES)}")
    feet = subtree(parents, foot_bodies)
    bits: list[tuple[int, int]] = []
    for g in geoms:
        if mode == "full" or g.body == WORLD or not g.collides:
            bits.append((g.contype, g.conaffinity))
        elif mode == "floor_only" or g.body in feet:
            bits.append(FLOOR_CONTACT_BITS)
        else:
            bits.append(NO_CONTACT_BITS)
    robot = [(g.body, b) for g, b in zip(geoms, bits, strict=True) if g.body != WORLD]
    capable = [(body, b) for body, b in robot if b[0] or b[1]]
    self_collision = any(
        (a[0] & b[1]) or (b[0] & a[1])
        for i, (_, a) in enumerate(capable)
        for _, b in capable[i + 1 :]
    )
    bodies = tuple(dict.fromkeys(body for body, _ in capable))
    return ContactLayout(
        bits=tuple(bits),
        colliding_bodies=bodies,
        contact_geoms=len(capable),
        self_collision=self_collision,
    )
