"""An independent checker for trajectory files, written against the spec files only.

It shares no code with the planner: it reads the scene and object JSON itself and tests
the sampled trajectory (interpolated to 5 mm / 0.5 degree) with shapely. Only the robot's
footprint comes from the package: the URDF's collision box, as robot_model reads it.
"""

import itertools
import json
import math

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon

from cograsp_ms.robot_model import FOOTPRINT


def footprint(x, y, yaw):
    box = shapely.box(-FOOTPRINT[0] / 2, -FOOTPRINT[1] / 2, FOOTPRINT[0] / 2, FOOTPRINT[1] / 2)
    return affinity.translate(affinity.rotate(box, yaw, origin=(0, 0), use_radians=True), x, y)


def densify(t_object, t_robots, step=0.005, turn=math.radians(0.5)):
    obj, rob = np.asarray(t_object), np.asarray(t_robots)
    out_o, out_r = [obj[0]], [rob[0]]
    for k in range(1, len(obj)):
        move = max(np.abs(obj[k, :2] - obj[k - 1, :2]).max(), np.abs(rob[k, :, :2] - rob[k - 1, :, :2]).max())
        spin = max(abs(obj[k, 2] - obj[k - 1, 2]), np.abs(rob[k, :, 2] - rob[k - 1, :, 2]).max())
        n = max(1, int(math.ceil(max(move / step, spin / turn))))
        for a in np.arange(1, n + 1) / n:
            out_o.append(obj[k - 1] + a * (obj[k] - obj[k - 1]))
            out_r.append(rob[k - 1] + a * (rob[k] - rob[k - 1]))
    return np.array(out_o), np.array(out_r)


def check_trajectory_file(trajectory_path, scene_path, object_path, reach=(0.35, 0.70)) -> list[str]:
    """Problems found (empty list: the trajectory is collision-free and within reach)."""
    traj = json.loads(open(trajectory_path).read())
    scene = json.loads(open(scene_path).read())
    obj = json.loads(open(object_path).read())
    walls = shapely.union_all([Polygon(w) for w in scene["walls"]])
    tables = []
    for t in scene["tables"]:
        box = shapely.box(-t["size"][0] / 2, -t["size"][1] / 2, t["size"][0] / 2, t["size"][1] / 2)
        tables.append(affinity.translate(affinity.rotate(box, t.get("yaw", 0.0), origin=(0, 0), use_radians=True), *t["centre"]))
    tables = shapely.union_all(tables)
    (x0, y0), (x1, y1) = scene["bounds"]
    bounds = shapely.box(x0, y0, x1, y1)
    outline = shapely.union_all([Polygon(obj["polygon"])] + [Point(h["position"]).buffer(h["radius"]) for h in obj["handles"]])
    o_samples, r_samples = densify(traj["object"], traj["robots"])
    start = np.asarray(traj["object"][0])
    c, s = math.cos(start[2]), math.sin(start[2])
    grasp_local = [((gx - start[0]) * c + (gy - start[1]) * s, -(gx - start[0]) * s + (gy - start[1]) * c) for gx, gy in traj["grasp_points"]]
    problems = []
    for (ox, oy, oyaw), robots in zip(o_samples, r_samples):
        body = affinity.translate(affinity.rotate(outline, oyaw, origin=(0, 0), use_radians=True), ox, oy)
        if body.intersects(walls):
            problems.append("object hits a wall")
        feet = [footprint(*r) for r in robots]
        for k, foot in enumerate(feet):
            if foot.intersects(walls) or foot.intersects(tables) or not bounds.contains(foot):
                problems.append(f"base {k} hits a wall/table or leaves the map")
            gl = grasp_local[k]
            gx = ox + math.cos(oyaw) * gl[0] - math.sin(oyaw) * gl[1]
            gy = oy + math.sin(oyaw) * gl[0] + math.cos(oyaw) * gl[1]
            d = math.hypot(robots[k][0] - gx, robots[k][1] - gy)
            if not reach[0] - 1e-6 <= d <= reach[1] + 1e-6:
                problems.append(f"base {k} out of reach ({d:.3f} m)")
        if any(a.intersects(b) for a, b in itertools.combinations(feet, 2)):
            problems.append("bases collide")
        if problems:
            break
    return problems
