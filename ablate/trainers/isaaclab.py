"""Isaac Lab run directories: the layout of mjlab's (``ablate.trainers.mjlab``), its own tags
and ignored fields (the sim and agent device, the run's log_dir)."""

from __future__ import annotations

from ablate.trainers.mjlab import ISAACLAB

ADAPTER = ISAACLAB
