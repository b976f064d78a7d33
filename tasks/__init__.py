"""ManiSkill tasks of CoGrasp-MS (importing registers them)."""

from .cograsp_transport import CoGraspTransportEnv
from .handle_lift import HandleLiftEnv

__all__ = ["CoGraspTransportEnv", "HandleLiftEnv"]
