"""Builds a Scenario's walls, tables, object and goal marker into a ManiSkill scene."""

from __future__ import annotations

import numpy as np
import sapien
from mani_skill.utils.building.ground import build_ground
from mani_skill.utils.scene_builder.scene_builder import SceneBuilder
from shapely.geometry import Polygon

from cograsp_ms import prisms
from cograsp_ms.scenario import Scenario
from cograsp_ms.sim_settings import HANDLE_MATERIAL

UPRIGHT_CYLINDER = [np.sqrt(0.5), 0, np.sqrt(0.5), 0]
"""ManiSkill cylinders lie along x; this turns one upright."""
WALL_COLOR = [0.78, 0.76, 0.72, 1]
TABLE_COLOR = [0.55, 0.42, 0.30, 1]
PANEL_COLOR = [0.20, 0.40, 0.80, 1]
HANDLE_COLOR = [0.97, 0.97, 0.97, 1]


def _render_material(color):
    return sapien.render.RenderMaterial(base_color=color)


def add_prism(builder, shape: Polygon, z0: float, height: float, color, collision: bool = True, material=None, density=1000.0):
    """A vertical prism over `shape` from z0 to z0 + height: boxes for rectangles, convex
    meshes for other convex pieces, one visual mesh for the whole outline."""
    if prisms.is_rectangle(shape):
        centre, half, yaw = prisms.rectangle_box(shape)
        pose = sapien.Pose([centre[0], centre[1], z0 + height / 2], [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])
        size = [half[0], half[1], height / 2]
        if collision:
            builder.add_box_collision(pose, size, material=material, density=density)
        builder.add_box_visual(pose, size, material=_render_material(color))
        return
    base = sapien.Pose([0, 0, z0])
    if collision:
        for piece in prisms.convex_pieces(shape):
            builder.add_convex_collision_from_file(prisms.prism_mesh_file(piece, height), base, material=material, density=density)
    builder.add_visual_from_file(prisms.prism_mesh_file(shape, height), base, material=_render_material(color))


class ScenarioSceneBuilder(SceneBuilder):
    """Static walls and tables, the dynamic object with its handles, a goal marker."""

    def __init__(self, env, scenario: Scenario):
        super().__init__(env)
        self.scenario = scenario

    def build(self, build_config_idxs=None):
        scene, sc = self.scene, self.scenario
        self.ground = build_ground(scene)

        walls = scene.create_actor_builder()
        for shape in sc.scene.wall_shapes:
            add_prism(walls, shape, 0.0, sc.scene.wall_height, WALL_COLOR)
        walls.set_initial_pose(sapien.Pose())
        self.walls = walls.build_static(name="walls")

        tables = scene.create_actor_builder()
        for table in sc.scene.tables:
            # NOTE (cograsp): solid to the floor, as the planner models it: an obstacle for the bases
            add_prism(tables, table.shape, 0.0, table.height, TABLE_COLOR)
        tables.set_initial_pose(sapien.Pose())
        self.tables = tables.build_static(name="tables")

        self.object = self._build_object()
        self.goal_marker = self._build_goal_marker()
        self.scene_objects = [self.walls, self.tables, self.object]

    def _build_object(self):
        obj = self.scenario.obj
        handle_volume = sum(np.pi * h.radius**2 * h.height for h in obj.handles)
        density = obj.mass / (obj.shape.area * obj.thickness + handle_volume)
        material = sapien.physx.PhysxMaterial(**HANDLE_MATERIAL)
        builder = self.scene.create_actor_builder()
        add_prism(builder, obj.shape, 0.0, obj.thickness, PANEL_COLOR, material=material, density=density)
        for k, h in enumerate(obj.handles):
            pose = sapien.Pose([h.position[0], h.position[1], obj.handle_centre_z(k)], UPRIGHT_CYLINDER)
            builder.add_cylinder_collision(pose, h.radius, h.height / 2, material=material, density=density)
            builder.add_cylinder_visual(pose, h.radius, h.height / 2, material=_render_material(HANDLE_COLOR))
        x, y, yaw = self.scenario.start_pose
        builder.set_initial_pose(sapien.Pose([x, y, self.scenario.rest_height], [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]))
        return builder.build(name="object")

    def _build_goal_marker(self):
        builder = self.scene.create_actor_builder()
        radius = self.env.goal_tolerance
        builder.add_cylinder_visual(sapien.Pose([0, 0, 0.002], UPRIGHT_CYLINDER), radius, 0.002, material=_render_material([0.1, 0.8, 0.2, 1]))
        gx, gy = self.scenario.goal
        builder.set_initial_pose(sapien.Pose([gx, gy, 0]))
        return builder.build_kinematic(name="goal_marker")
