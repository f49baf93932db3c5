"""Writing a stacking problem back as an explicit problem file's data (``--scene-out``)."""
from __future__ import annotations

import math

from .types import Problem


def scene_data(problem: Problem) -> dict:
    """The problem as an explicit problem file's data: every pose given, nothing sampled, so
    `parse_stack(scene_data(p), ...)` gives back the same scene (blocks, obstacles, start, goal)."""
    f = lambda x: float(x)  # noqa: E731  (plain floats for YAML)
    t, c = problem.table, problem.camera
    size = lambda b: f(b.size) if b.is_cube else [f(x) for x in b.size]  # noqa: E731
    surfaces = [{"name": s.name, "size": [f(x) for x in s.size], "center_xy": [f(x) for x in s.center_xy],
                 "top_z": f(s.top_z), "yaw": f(s.yaw), "color": [f(x) for x in s.color]} for s in problem.surfaces]
    goal = problem.goal
    out = {
        "name": problem.name,
        "domain": problem.domain,
        "episode_time_limit_s": f(problem.episode_time_limit_s),
        "table": {"size": [f(x) for x in t.size], "center_xy": [f(x) for x in t.center_xy], "top_z": f(t.top_z),
                  "color": [f(x) for x in t.color]},
        "camera": {"target": [f(x) for x in c.target], "distance": f(c.distance), "pitch_deg": math.degrees(c.pitch),
                   "yaw_deg": math.degrees(c.yaw), "fov_y_deg": math.degrees(c.fov_y), "width": int(c.width),
                   "height": int(c.height)},
        "robot": {"start_q": [f(x) for x in problem.start_q], "start_gripper": f(problem.start_gripper)},
        "blocks": [{"name": b.name, "color": [f(x) for x in b.color], "size": size(b),
                    "position": [f(x) for x in b.position], "yaw": f(b.yaw)} for b in problem.blocks],
        "obstacles": [{"name": o.name, "size": [f(x) for x in o.size], "position": [f(x) for x in o.position],
                       "yaw": f(o.yaw), "color": [f(x) for x in o.color]} for o in problem.obstacles],
        "goal": {**({"on": [list(pair) for pair in goal.on]} if goal.on else {}),
                 **({"any_stack": int(goal.any_stack)} if goal.any_stack else {}),
                 **({"at_pose": [{"object": g.object, "position": [f(x) for x in g.position], "yaw": f(g.yaw)}
                                 for g in goal.at_pose]} if goal.at_pose else {})},
    }
    if surfaces:  # a blocks world: its surfaces (the table among them, if it has one), no `table` key
        del out["table"]
        out = {**{k: v for k, v in out.items() if k not in ("camera", "robot", "blocks", "obstacles", "goal")},
               "surfaces": surfaces, **{k: out[k] for k in ("camera", "robot", "blocks", "obstacles", "goal")}}
    return out
