"""ManiSkill agents of CoGrasp-MS (importing registers them)."""

from .dingo_gen3lite import DingoGen3Lite

__all__ = ["DingoGen3Lite"]
