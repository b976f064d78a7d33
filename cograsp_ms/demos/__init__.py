"""Demonstration datasets: executed carries saved as ManiSkill trajectory files.

`cograsp demos` runs planned grasp pairs of a split in full physics and writes the
successful episodes as `trajectory.h5` + `trajectory.json` in ManiSkill's format (what
`RecordEpisode` writes, so `mani_skill.trajectory.replay_trajectory` converts them to any
observation mode and `ManiSkillTrajectoryDataset` loads them); `cograsp replay` is a thin
front end to that replay tool. The multi-agent action is stored flat (actions.py), the
layout ManiSkill's replay tool assumes for Dict action spaces.
"""
