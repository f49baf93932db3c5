"""Scene-building helpers shared by every domain's world: model templates, the camera, rendering.

A domain's world fills its model templates from `tamp/models/` (`fill_model`), adds the problem's
camera (`camera_pose`, `add_camera`) and renders RGB observations (`render_rgb`); `project_to_image`
maps world points to pixels for supervision and metrics.
"""
from __future__ import annotations

import logging

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform
from pydrake.planning import RobotDiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from .resources import MODELS
from .types import CameraSpec

logging.getLogger("drake").setLevel(logging.WARNING)  # one INFO line per checker context otherwise

RENDERER = "vtk"


def camera_pose(spec: CameraSpec) -> np.ndarray:
    """Camera pose (Drake convention: z forward, x right, y down) aimed at spec.target.

    Angles follow pybullet's computeViewMatrixFromYawPitchRoll (the seed task's source): yaw 0
    looks along +y and yaw turns the view about world z, so the viewing heading is yaw + pi/2;
    negative pitch looks down (-90: straight down, image right along the heading turned by -90 deg).
    The camera stands `distance` back from the target.
    """
    heading = spec.yaw + np.pi / 2
    f = np.array([np.cos(spec.pitch) * np.cos(heading), np.cos(spec.pitch) * np.sin(heading), np.sin(spec.pitch)])
    right = np.array([np.sin(heading), -np.cos(heading), 0.0])  # = cross(f, z) normalised; defined at pitch +-90 too
    down = np.cross(f, right)
    X = np.eye(4)
    X[:3, 0], X[:3, 1], X[:3, 2] = right, down, f
    X[:3, 3] = np.asarray(spec.target) - spec.distance * f
    return X


def project_to_image(spec: CameraSpec, points) -> np.ndarray:
    """Pixel coordinates (u, v) of world points (N, 3) in the camera's image, (N, 2).

    Pinhole model of Drake's CameraInfo(width, height, fov_y): principal point at the image
    centre, u to the right and v down, pixel i spanning [i, i + 1). Points behind the camera
    come out mirrored; callers project only what the camera looks at.
    """
    X = camera_pose(spec)
    p = (np.asarray(points, float).reshape(-1, 3) - X[:3, 3]) @ X[:3, :3]  # camera frame
    focal = 0.5 * spec.height / np.tan(0.5 * spec.fov_y)
    return np.stack([0.5 * spec.width + focal * p[:, 0] / p[:, 2],
                     0.5 * spec.height + focal * p[:, 1] / p[:, 2]], axis=1)


def fill_model(template: str, **values) -> str:
    """A model template of tamp/models/ with its {fields} filled (floats to 9 significant digits)."""
    text = (MODELS / template).read_text()
    return text.format(**{k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in values.items()})


def add_camera(builder: RobotDiagramBuilder, spec: CameraSpec, X_world_camera: np.ndarray,
               clipping: tuple[float, float], depth_range: tuple[float, float]) -> RgbdSensor:
    """A VTK-rendered RGB(-D) camera of `spec` at X_world_camera, wired to the builder's scene graph;
    `clipping` (near, far) and `depth_range` (inside it) in metres."""
    scene_graph = builder.scene_graph()
    scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
    near, far = clipping
    core = RenderCameraCore(RENDERER, CameraInfo(spec.width, spec.height, spec.fov_y), ClippingRange(near, far),
                            RigidTransform())
    sensor = RgbdSensor(scene_graph.world_frame_id(), RigidTransform(X_world_camera), ColorRenderCamera(core, False),
                        DepthRenderCamera(core, DepthRange(*depth_range)))
    b = builder.builder()
    b.AddSystem(sensor)
    b.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def render_rgb(plant, sensor: RgbdSensor, root_context, positions: np.ndarray) -> np.ndarray:
    """The sensor's RGB image, uint8 (H, W, 3), with the plant at `positions` in root_context."""
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root_context), positions)
    image = sensor.color_image_output_port().Eval(sensor.GetMyContextFromRoot(root_context))
    return np.array(image.data[:, :, :3], dtype=np.uint8)
