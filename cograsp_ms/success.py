"""What counts as a successful transport: the thresholds shared by the task's `evaluate()`,
the executor's per-step checks and the plan view, defined once."""

GOAL_TOLERANCE = 0.25
"""Planar distance of the object centre to the goal counted as arrived (m)."""
UPRIGHT_DEG = 15.0
"""The object counts as upright while its normal stays within this angle of vertical."""
SLIP_LIMIT = 0.02
"""Largest allowed drift of a handle in its gripper frame during the carry (m)."""
REACH_TOLERANCE = 0.01
"""Slack on the reach annulus while executing: the bases track their targets with a small lag (m)."""
