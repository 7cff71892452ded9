"""ablate: honest single-variable ablations for multi-objective robot RL."""

__version__ = "0.1.0"

import time as _time

# When this process began (near enough): planning a sweep is part of a launch's wall
# time, and the wall-time estimate counts what it took here (ablate.run.estimate).
STARTED = _time.monotonic()
