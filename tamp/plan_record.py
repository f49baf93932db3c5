"""What a plan JSON records beyond the steps themselves: the scene it belongs to (`tamp.scene_id`), and per
trajectory the joint names, the joint velocities and the absolute start time of the step."""
from __future__ import annotations

from typing import Any

from .scene_id import scene_record


def annotate(doc: dict, plan: Any, world: Any, problem: Any) -> dict:
    """`doc` (solve.result_json's plan JSON) with "scene" and each step's trajectory's "joint_names" (where the
    world names its joints), "qd" and "t_start" (s from the plan's start; its "t" stays relative to it)."""
    scene = scene_record(problem)
    if scene is not None:
        doc["scene"] = scene
    names = getattr(world, "joint_names", None)
    t_start = 0.0
    for item, step in zip(doc.get("plan", []), plan.steps if plan is not None else ()):
        traj = item["trajectory"]
        if names is not None:
            traj["joint_names"] = list(names)
        traj["t_start"] = t_start
        traj["qd"] = [[float(x) for x in v] for v in step.trajectory.qd]  # exact, as t and q
        t_start += float(step.trajectory.duration)
    return doc
