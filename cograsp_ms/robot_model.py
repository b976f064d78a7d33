"""Simulator-free kinematic model of one Dingo-O + Gen3-lite, read from the agent's URDF.

The planner, the candidate filter and the agent's IK helper all use this one model, so
"reachable" means the same thing everywhere. World poses are converted through the
holonomic base (x, y, yaw) and the fixed base-link height of the URDF.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import cache, lru_cache

import numpy as np

from cograsp_ms.arm_kinematics import IKResult, SerialChain
from cograsp_ms.paths import ROBOT_URDF
from cograsp_ms.writing import write_text_atomic

BASE_JOINTS = ("root_x_axis_joint", "root_y_axis_joint", "root_z_rotation_joint")
ARM_JOINTS = tuple(f"joint_{i}" for i in range(1, 7))
GRIPPER_JOINTS = ("left_finger_joint", "right_finger_joint")
CARRY_HEIGHT = 0.45
"""Height of the TCP above the floor while carrying (paper, Sec. II)."""
REACH_MIN, REACH_MAX = 0.35, 0.70
"""Reach annulus: horizontal distance from base centre to grasp point (paper constraints)."""
GRASP_RADIUS = 0.55
"""Distance from base centre to the grasped handle at every grasp candidate (paper, Appendix A)."""
ARM_PAYLOAD = 0.5
"""What one Gen3-lite lifts (kg, CPK): two carry 1 kg, three 1.5 kg."""
TEAM_SIZES = (2, 3)
"""How many robots may carry one object together (the task, the planner, the executor)."""
GRIPPER_OPEN_TRAVEL = 0.0525
"""Pad travel per side when the gripper is open: a 105 mm opening."""

# Seeds for the IK solver: elbow-up postures across the annulus (from ROBOT_FACTS section 4),
# then folded and elbow-down ones. The first is the preferred posture.
_IK_SEEDS_DEG = np.array(
    [
        [-8, -23, 97, 74, -31, -76],
        [-18, 20, 137, 54, -32, -58],
        [-6, -98, -47, 99, 39, -97],
        [-6, -41, 66, 70, -18, -71],
        [0, 20, 140, 90, -60, 0],
        [0, -30, 100, 90, -30, 0],
    ]
)


@lru_cache(maxsize=1)
def arm_chain() -> SerialChain:
    """Chassis link to TCP (fixed arm mount included)."""
    return SerialChain(ROBOT_URDF, "base_link", "tcp")


@cache
def _urdf_joint(name: str) -> ET.Element:
    for joint in ET.parse(str(ROBOT_URDF)).getroot().iter("joint"):
        if joint.get("name") == name:
            return joint
    raise ValueError(f"{ROBOT_URDF}: joint {name!r} not found")


@lru_cache(maxsize=1)
def base_link_height() -> float:
    """Height of base_link above the floor, from the yaw joint's origin in the URDF."""
    return float(_urdf_joint(BASE_JOINTS[2]).find("origin").get("xyz").split()[2])


BASE_MAX_SPEED = float(_urdf_joint(BASE_JOINTS[0]).find("limit").get("velocity"))
"""Dingo-O limit per planar axis (1.3 m/s, DC control_omni.yaml), from the URDF's virtual x joint."""
BASE_MAX_YAW_RATE = float(_urdf_joint(BASE_JOINTS[2]).find("limit").get("velocity"))
"""Dingo-O yaw-rate limit (4 rad/s), from the URDF's virtual yaw joint."""


@lru_cache(maxsize=1)
def chassis_box() -> tuple[float, float, float]:
    """(length, width, top above the floor) of base_link's collision box in the URDF: the
    footprint the planner, the candidates and the simulator all use."""
    for link in ET.parse(str(ROBOT_URDF)).getroot().iter("link"):
        if link.get("name") == "base_link":
            collision = link.find("collision")
            length, width, height = (float(v) for v in collision.find("geometry/box").get("size").split())
            z = float(collision.find("origin").get("xyz").split()[2])
            return length, width, base_link_height() + z + height / 2
    raise ValueError(f"{ROBOT_URDF}: no collision box on link 'base_link'")


FOOTPRINT = chassis_box()[:2]
"""Dingo-O chassis length x width (0.686 x 0.517 m, CPD), the base's collision box in plan view."""
CHASSIS_TOP = chassis_box()[2]
"""Top of the chassis collision box above the floor (m)."""


def base_frame(base_xy_yaw) -> np.ndarray:
    """World pose (4, 4) of base_link for a base configuration (x, y, yaw)."""
    x, y, yaw = (float(v) for v in base_xy_yaw)
    frame = np.eye(4)
    frame[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    frame[:3, 3] = [x, y, base_link_height()]
    return frame


def tcp_world_pose(base_xy_yaw, arm_q) -> np.ndarray:
    """World pose (4, 4) of the TCP for a base configuration and six arm joints."""
    return base_frame(base_xy_yaw) @ arm_chain().tip_pose(np.asarray(arm_q, dtype=float))[0]


def horizontal_grasp_pose(point, approach_yaw: float, closing_sign: float = 1.0) -> np.ndarray:
    """TCP pose (4, 4) grasping a vertical handle at `point`: approach horizontal along
    `approach_yaw`, fingers closing horizontally (tool x), tool y vertical."""
    approach = np.array([np.cos(approach_yaw), np.sin(approach_yaw), 0.0])
    closing = closing_sign * np.array([-np.sin(approach_yaw), np.cos(approach_yaw), 0.0])
    pose = np.eye(4)
    pose[:3, :3] = np.stack([closing, np.cross(approach, closing), approach], axis=1)
    pose[:3, 3] = point
    return pose


def solve_arm_ik(base_xy_yaw, tcp_target_world: np.ndarray, seed=None) -> IKResult:
    """Arm joints putting the TCP at a world pose from the given base configuration.

    With a `seed` (six joints, e.g. the current posture) the solver first continues from
    it alone, so consecutive waypoints stay on one IK branch; the fixed seeds are the
    fallback. Without one, the solution nearest the preferred posture wins.
    """
    target = np.linalg.inv(base_frame(base_xy_yaw)) @ tcp_target_world
    if seed is not None:
        result = arm_chain().inverse(target, np.asarray(seed, dtype=float)[None])
        if result.reachable:
            return result
    return arm_chain().inverse(target, np.deg2rad(_IK_SEEDS_DEG))


def solve_horizontal_grasp(base_xy_yaw, point, approach_yaw: float, seed=None) -> IKResult:
    """IK for a horizontal grasp of a vertical handle; tries both finger orientations."""
    results = [solve_arm_ik(base_xy_yaw, horizontal_grasp_pose(point, approach_yaw, sign), seed) for sign in (1.0, -1.0)]
    reachable = [r for r in results if r.reachable]
    if not reachable:
        return min(results, key=lambda r: r.position_error)
    ref = np.zeros(6) if seed is None else np.asarray(seed, dtype=float)
    return min(reachable, key=lambda r: float(np.linalg.norm(r.q - ref)))


def arm_only_urdf(root_link: str = "arm_base_link") -> str:
    """Path of a URDF holding only the arm below `root_link` (no base virtual joints),
    derived from the robot URDF; ManiSkill's EE controllers need such a chain for IK.
    Written once per URDF content into the temp directory, atomically."""
    import hashlib
    import tempfile
    from pathlib import Path

    text = ROBOT_URDF.read_text()
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    out = Path(tempfile.gettempdir()) / "cograsp-ms-urdf" / f"dingo_gen3lite_arm_{digest}.urdf"
    if out.exists():
        return str(out)
    root = ET.fromstring(text)
    children: dict[str, list[str]] = {}
    for joint in root.iter("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint.find("child").get("link"))
    keep, stack = set(), [root_link]
    while stack:
        link = stack.pop()
        keep.add(link)
        stack.extend(children.get(link, []))
    for node in list(root):
        if node.tag == "link" and node.get("name") not in keep:
            root.remove(node)
        elif node.tag == "joint" and node.find("child").get("link") not in keep - {root_link}:
            root.remove(node)
    write_text_atomic(out, ET.tostring(root, encoding="unicode"))
    return str(out)


FOOTPRINT_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array(FOOTPRINT) / 2
"""The footprint's corners in the base frame, counter-clockwise, (4, 2)."""


def footprint_polygon(base_xy_yaw):
    """The chassis outline in the plane for a base configuration (x, y, yaw)."""
    from shapely.geometry import Polygon

    x, y, yaw = (float(v) for v in base_xy_yaw)
    c, s = np.cos(yaw), np.sin(yaw)
    return Polygon(FOOTPRINT_CORNERS @ np.array([[c, s], [-s, c]]) + [x, y])


def overlapping_bases(poses) -> tuple[int, int] | None:
    """The first pair (i, j), i < j, of base configurations whose footprints intersect, or None."""
    feet = [footprint_polygon(pose) for pose in poses]
    for j in range(len(feet)):
        for i in range(j):
            if feet[i].intersects(feet[j]):
                return i, j
    return None


def arm_clear_of_chassis(arm_q, clearance: float = 0.01) -> bool:
    """ROBOT_FACTS' IK acceptance: every joint past the shoulder, and the TCP, stays
    `clearance` above the chassis wherever it is over the footprint."""
    pose, _, origins = arm_chain().forward(np.asarray(arm_q, dtype=float))
    points = np.vstack([origins[0, 2:], pose[0, :3, 3]]) + [0, 0, base_link_height()]
    over = (np.abs(points[:, 0]) <= FOOTPRINT[0] / 2) & (np.abs(points[:, 1]) <= FOOTPRINT[1] / 2)
    return bool(np.all(points[over, 2] >= CHASSIS_TOP + clearance))


def face_and_grasp(base_xy_yaw, point, seed) -> np.ndarray:
    """Arm joints grasping the vertical handle at `point` horizontally, approaching along
    the line from the base centre (the scripted policies' waypoints); raises if unreachable."""
    yaw = float(np.arctan2(point[1] - base_xy_yaw[1], point[0] - base_xy_yaw[0]))
    result = solve_horizontal_grasp(base_xy_yaw, point, yaw, seed=seed)
    if not result.reachable:
        raise RuntimeError(f"TCP target {np.round(point, 3)} is unreachable from base {np.round(base_xy_yaw, 3)}")
    return result.q
