"""Off-screen videos with ManiSkill's RecordEpisode, staged so nothing half-written is left.

`Filming` wraps an env for the length of a `with` block: frames go to a hidden folder
beside the target (`.<name>.mp4.recording-<pid>-XXXX/`), `save()` moves the finished mp4
to `video_dir/<name>.mp4`, and leaving the block closes the env and removes the staging
folder, so an interrupted run leaves no partial video behind; one killed before it could
clean up leaves a folder the next recording of that video removes. Without a
`video_dir` it only closes the env (nothing is filmed).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from cograsp_ms.writing import remove_stale, staging_prefix

VIDEO_SIZE = (1280, 720)
"""Default video resolution: the robots' grasps stay legible (video.py frames them large)."""
VIDEO_FPS = 10
"""Default frame rate: every second control step. Frames, not physics, bound a filmed run on
the CPU (lavapipe renders a 1280x720 frame in about 0.28 s on 2 cores, the physics of a
control step takes 0.03 s), and the robots move a few centimetres per frame at 10 fps."""


def frame_stride(fps: int, control_freq: int) -> int:
    """Control steps per video frame; `fps` must divide the control frequency."""
    if fps < 1 or control_freq % fps:
        raise ValueError(f"video fps must divide the control frequency ({control_freq} Hz), got {fps}")
    return control_freq // fps


class Filming:
    def __init__(self, env, video_dir: str | Path | None, name: str, fps: int | None = None):
        """`fps`: frames per second of the video (default: one per control step)."""
        self.env, self.name, self.staging = env, name, None
        if video_dir is None:
            return
        from mani_skill.utils.wrappers.record import RecordEpisode

        self.target = Path(video_dir) / f"{name}.mp4"
        self.target.parent.mkdir(parents=True, exist_ok=True)
        remove_stale(self.target, "recording")
        self.staging = Path(tempfile.mkdtemp(prefix=staging_prefix(self.target, "recording"), dir=self.target.parent))
        fps = fps or env.unwrapped.control_freq
        stride = frame_stride(fps, env.unwrapped.control_freq)
        self.env = RecordEpisode(
            env,
            str(self.staging),
            save_trajectory=False,
            save_video=True,
            video_fps=fps,
            save_on_reset=False,
            save_video_trigger=lambda steps: steps % stride == 0,
        )

    def save(self) -> str | None:
        """Path of the finished video (None when not filming)."""
        if self.staging is None:
            return None
        self.env.flush_video(name=self.name)
        shutil.move(str(self.staging / f"{self.name}.mp4"), self.target)
        return str(self.target)

    def __enter__(self) -> Filming:
        return self

    def __exit__(self, *exc) -> None:
        self.env.close()
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
