"""Writing a stacking problem back as an explicit problem file's data (``--scene-out``)."""
from __future__ import annotations

import math

from .types import Problem


def scene_data(problem: Problem) -> dict:
    """The problem as an explicit problem file's data: every pose given, nothing sampled, so
    `parse_stack(scene_data(p), ...)` gives back the same scene (blocks, obstacles, start, goal)."""
    f = lambda x: float(x)  # noqa: E731  (plain floats for YAML)
    t, c = problem.table, problem.camera
    return {
        "name": problem.name,
        "domain": problem.domain,
        "episode_time_limit_s": f(problem.episode_time_limit_s),
        "table": {"size": [f(x) for x in t.size], "center_xy": [f(x) for x in t.center_xy], "top_z": f(t.top_z),
                  "color": [f(x) for x in t.color]},
        "camera": {"target": [f(x) for x in c.target], "distance": f(c.distance), "pitch_deg": math.degrees(c.pitch),
                   "yaw_deg": math.degrees(c.yaw), "fov_y_deg": math.degrees(c.fov_y), "width": int(c.width),
                   "height": int(c.height)},
        "robot": {"start_q": [f(x) for x in problem.start_q], "start_gripper": f(problem.start_gripper)},
        "blocks": [{"name": b.name, "color": [f(x) for x in b.color], "size": f(b.size),
                    "position": [f(x) for x in b.position], "yaw": f(b.yaw)} for b in problem.blocks],
        "obstacles": [{"name": o.name, "size": [f(x) for x in o.size], "position": [f(x) for x in o.position],
                       "yaw": f(o.yaw), "color": [f(x) for x in o.color]} for o in problem.obstacles],
        "goal": {**({"on": [list(pair) for pair in problem.goal.on]} if problem.goal.on else {}),
                 **({"any_stack": int(problem.goal.any_stack)} if problem.goal.any_stack else {})},
    }
