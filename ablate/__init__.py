"""ablate: honest single-variable ablations for multi-objective robot RL."""

__version__ = "0.1.0"
