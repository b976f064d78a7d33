"""Every outcome of planning a pair, checking a trajectory or executing it, by one name.

The planner, the dense check, the executor, the CLI, datasets and reports all use this
enum, so a label, a success@k and a failure histogram mean the same thing everywhere.
`Reason` is a `str` enum: it compares equal to its value and serialises as one in JSON.
`code` is its stable small integer (datasets store reason codes as int8); new members are
appended at the end so codes never change meaning.
"""

from __future__ import annotations

from enum import Enum


class Reason(str, Enum):
    # a pair is feasible
    OK = "ok"
    """Planned (or executed) with a rigid formation."""
    OK_SWING = "ok_swing"
    """Planned (or executed) only because a base swings about its handle on the way."""
    # planning: screens before any search
    SAME_HANDLE = "same_handle"
    BASES_OVERLAP = "bases_overlap"
    GRASPS_CANNOT_HOLD = "grasps_cannot_hold"
    SINGLE_ROBOT_BLOCKED = "single_robot_blocked"
    # planning: search
    NO_PATH = "no_path"
    # the dense trajectory check (a planner that fails it after every repair reports it too)
    TOO_SPARSE = "too_sparse"
    REACH = "reach"
    OBJECT_WALL = "object_wall"
    BASE_WALL = "base_wall"
    BASE_TABLE = "base_table"
    BASE_BASE = "base_base"
    OUT_OF_BOUNDS = "out_of_bounds"
    # execution in full physics
    PLAN_INFEASIBLE = "plan_infeasible"
    DROPPED = "dropped"
    GRASP_SLIP = "grasp_slip"
    REACH_VIOLATION = "reach_violation"
    JOINT_LIMIT = "joint_limit"
    COLLISION = "collision"
    GOAL_MISSED = "goal_missed"
    # a pair is feasible (appended: codes never change meaning)
    OK_RADIAL = "ok_radial"
    """Planned (or executed) only because a base moves along the line to its handle (in or
    out within the reach annulus) on the way."""

    def __str__(self) -> str:
        return self.value

    @property
    def feasible(self) -> bool:
        return self in (Reason.OK, Reason.OK_SWING, Reason.OK_RADIAL)

    @property
    def code(self) -> int:
        return _CODES[self]

    @classmethod
    def from_code(cls, code: int) -> Reason:
        return _MEMBERS[int(code)]


_MEMBERS = list(Reason)
_CODES = {member: i for i, member in enumerate(_MEMBERS)}

FEASIBLE_CODES = tuple(member.code for member in Reason if member.feasible)
"""The codes of the labels that count as feasible (ok, ok_swing, ok_radial), for arrays of codes."""

SCREENS = (Reason.SAME_HANDLE, Reason.BASES_OVERLAP, Reason.GRASPS_CANNOT_HOLD, Reason.SINGLE_ROBOT_BLOCKED)
"""The planner's screens, run before any search of the pair (TransportPlanner.screen): a
pair labelled with one of them is what the `ce_screened` policy never tries."""
