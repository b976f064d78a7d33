"""Videos a person can read: a camera that follows the robots and the object, and an
inset with the top-down map, the planned path and the current phase.

`Legible` wraps an env below ManiSkill's RecordEpisode, whose frames come from
`env.render()`: before each frame it aims the overview camera at the two bases and the
object (an oblique view from a fixed side, as close as keeps all three in frame, smoothed
so it does not jitter), and after it draws the inset with OpenCV (ManiSkill's own
`info_on_video` crashes with numpy 2.4). The phase shown is the `phase` attribute of
`phase_source` (the executor), so the video says what the robots are doing.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import gymnasium as gym
import numpy as np

from cograsp_ms.recording import VIDEO_FPS, VIDEO_SIZE

ELEVATION = np.deg2rad(58.0)
"""Camera elevation: steep enough to see over the walls next to the robots."""
MARGIN = 0.9
"""Metres kept around the bases' and the object's centres (a base is 0.69 m long)."""
SMOOTHING = 0.12
"""Share of the way to the new aim the camera moves per control step."""
COLOURS = {"object": (40, 90, 220), "base": (230, 170, 0), "done": (60, 200, 60)}


@dataclass(frozen=True)
class VideoSettings:
    """Where a video goes, its size, frame rate and name (default: scenario and pair);
    `map_image` is the map the inset shows (the policy's observation), else the env's map
    camera is read at the first frame."""

    folder: str
    size: tuple[int, int] = VIDEO_SIZE
    fps: int = VIDEO_FPS
    map_image: np.ndarray | None = None
    name: str | None = None


def parse_size(text: str) -> tuple[int, int]:
    """'1280x720' -> (1280, 720); sides are multiples of 16, which the h264 writer would
    otherwise silently pad to."""
    width, sep, height = text.lower().partition("x")
    if not (
        sep
        and width.isdigit()
        and height.isdigit()
        and 64 <= int(width) <= 3840
        and 64 <= int(height) <= 2160
        and int(width) % 16 == 0
        and int(height) % 16 == 0
    ):
        raise ValueError(f"expected WIDTHxHEIGHT, multiples of 16 between 64x64 and 3840x2160, got {text!r}")
    return int(width), int(height)


class Legible(gym.Wrapper):
    def __init__(self, env, trajectory, title: str, map_image: np.ndarray | None = None, stride: int = 1):
        """`stride`: control steps per frame (the camera's smoothing is per control step)."""
        super().__init__(env)
        self.trajectory, self.title, self.map = trajectory, title, map_image
        self.smoothing = 1.0 - (1.0 - SMOOTHING) ** stride
        self.phase_source = None
        self.aim: np.ndarray | None = None  # (x, y, distance)

    def render(self):
        task = self.env.unwrapped
        if self.map is None:
            self.map = map_camera_image(task)
        self._follow(task)
        frame = np.ascontiguousarray(np.asarray(self.env.render().cpu())[0])
        phase = getattr(self.phase_source, "phase", "start")
        draw_inset(frame, self.map, task.scenario.map_extent, self.trajectory, self._positions(task), f"{self.title} | {phase}")
        return frame[None]

    def _positions(self, task) -> np.ndarray:
        """(3, 2): base 0, base 1, object centre in the plane."""
        bases = [a.base_pose_2d[0, :2].cpu().numpy() for a in task.agent.agents]
        return np.array([*bases, task.object.pose.p[0, :2].cpu().numpy()], dtype=float)

    def _follow(self, task) -> None:
        from mani_skill.utils import sapien_utils

        points = self._positions(task)
        centre = points.mean(0)
        camera = task._human_render_cameras["render_camera"].camera
        half_fov = 0.5 * float(camera.fovy)
        radius = np.linalg.norm(points - centre, axis=1).max() + MARGIN
        target = np.array([*centre, radius / np.tan(half_fov)])
        self.aim = target if self.aim is None else self.aim + self.smoothing * (target - self.aim)
        x, y, distance = self.aim
        eye = [x, y - distance * np.cos(ELEVATION), 0.3 + distance * np.sin(ELEVATION)]
        camera.set_local_pose(sapien_utils.look_at(eye, [x, y, 0.3]).sp)


def map_camera_image(task) -> np.ndarray:
    """The task's map_camera picture now, (H, W, 3) uint8."""
    task.scene.update_render(update_sensors=True, update_human_render_cameras=False)
    sensor = task._sensors["map_camera"]
    sensor.capture()
    return sensor.get_obs(rgb=True, depth=False, position=False, segmentation=False)["rgb"][0].cpu().numpy().astype(np.uint8)


def to_pixels(xy, extent, size: int) -> np.ndarray:
    """World (x, y) to (column, row) of a map image of `size` px: image up = +x, right = -y."""
    cx, cy, side = extent
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.stack([size / 2 * (1 - (xy[:, 1] - cy) / (side / 2)), size / 2 * (1 - (xy[:, 0] - cx) / (side / 2))], axis=1)


def draw_inset(frame: np.ndarray, map_image: np.ndarray, extent, trajectory, positions: np.ndarray, caption: str) -> None:
    """In place: the map (planned object and base paths, where the bases and the object are
    now) in the top-left corner, and a caption bar along the top."""
    height, width = frame.shape[:2]
    side = int(0.42 * height)
    scale = side / map_image.shape[0]
    inset = cv2.resize(np.ascontiguousarray(map_image[..., :3]), (side, side), interpolation=cv2.INTER_NEAREST)
    thick = max(1, side // 160)
    for k in range(trajectory.robots.shape[1]):
        path = (to_pixels(trajectory.robots[:, k, :2], extent, map_image.shape[0]) * scale).astype(np.int32)
        cv2.polylines(inset, [path], False, COLOURS["base"], thick, cv2.LINE_AA)
    path = (to_pixels(trajectory.object[:, :2], extent, map_image.shape[0]) * scale).astype(np.int32)
    cv2.polylines(inset, [path], False, COLOURS["object"], 2 * thick, cv2.LINE_AA)
    cv2.circle(inset, tuple(int(v) for v in path[-1]), 4 * thick, COLOURS["done"], thick, cv2.LINE_AA)
    now = (to_pixels(positions, extent, map_image.shape[0]) * scale).astype(np.int32)
    for k, point in enumerate(now):
        colour = COLOURS["object"] if k == 2 else COLOURS["base"]
        cv2.circle(inset, tuple(int(v) for v in point), 4 * thick, colour, -1, cv2.LINE_AA)
        cv2.circle(inset, tuple(int(v) for v in point), 4 * thick, (0, 0, 0), 1, cv2.LINE_AA)
    bar = max(24, height // 24)
    frame[:bar] = (0.35 * frame[:bar]).astype(np.uint8)
    cv2.putText(frame, caption, (10, int(bar * 0.72)), cv2.FONT_HERSHEY_SIMPLEX, bar / 40, (255, 255, 255), max(1, bar // 20), cv2.LINE_AA)
    top = bar + 8
    frame[top : top + side, 8 : 8 + side] = inset
    cv2.rectangle(frame, (7, top - 1), (8 + side, top + side), (255, 255, 255), 1)
