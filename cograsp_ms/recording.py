"""Off-screen videos with ManiSkill's RecordEpisode, staged so nothing half-written is left.

Frames are recorded into a hidden folder inside `video_dir`; `save()` moves the finished
mp4 to `video_dir/<name>.mp4` and `discard()` removes the staging folder (call it in a
`finally`), so an interrupted run leaves no partial video behind.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path


class StagedVideo:
    def __init__(self, env, video_dir: str | Path, name: str):
        from mani_skill.utils.wrappers.record import RecordEpisode

        self.name, self.target = name, Path(video_dir) / f"{name}.mp4"
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.staging = Path(tempfile.mkdtemp(prefix=".recording-", dir=self.target.parent))
        fps = env.unwrapped.control_freq
        self.env = RecordEpisode(env, str(self.staging), save_trajectory=False, save_video=True, video_fps=fps, save_on_reset=False)

    def save(self) -> str:
        self.env.flush_video(name=self.name)
        shutil.move(str(self.staging / f"{self.name}.mp4"), self.target)
        return str(self.target)

    def discard(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)
