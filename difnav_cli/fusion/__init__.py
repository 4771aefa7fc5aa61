"""Fusion strategies; importing this package registers them in ``FUSIONS``."""

from difnav_cli.fusion.base import FUSIONS, FusionResult, FusionStrategy
from difnav_cli.fusion import dif  # noqa: F401  (registers)
from difnav_cli.fusion import blend, damn, mobc, priority, weighted_sum  # noqa: F401  (registers)

__all__ = ["FUSIONS", "FusionResult", "FusionStrategy"]
