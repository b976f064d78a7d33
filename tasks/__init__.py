"""ManiSkill tasks of CoGrasp-MS (importing registers them)."""

from .handle_lift import HandleLiftEnv
