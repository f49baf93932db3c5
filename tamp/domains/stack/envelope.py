"""What a stacking model's training worlds looked like, and how a scene differs from them: block count,
colours, block yaw (folded to the cube's quarter turn) and camera, read off worlds of the training
problem files. A failed learned solve names these differences (tamp.solve) instead of only counting
rejected proposals."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

ENVELOPE_WORLDS = 24  # worlds drawn from each training problem file to see its spread
COLOUR_TOL = 0.12  # RGB distance within which a colour counts as one the model saw
YAW_SLACK_DEG = 3.0  # a yaw this far beyond the trained range still counts as inside it


@dataclass
class Envelope:
    """The spread of a set of worlds."""

    blocks: tuple[int, int] = (10**6, 0)
    colours: dict[str, tuple] = field(default_factory=dict)
    max_yaw_deg: float = 0.0
    cameras: list = field(default_factory=list)

    def add(self, problem) -> None:
        n = len(problem.blocks)
        self.blocks = (min(self.blocks[0], n), max(self.blocks[1], n))
        for b in problem.blocks:
            self.colours.setdefault(b.name, tuple(float(c) for c in b.color[:3]))
        self.max_yaw_deg = max(self.max_yaw_deg, max((folded_yaw_deg(b.yaw) for b in problem.blocks), default=0.0))
        if problem.camera not in self.cameras:
            self.cameras.append(problem.camera)


def folded_yaw_deg(yaw: float) -> float:
    """|yaw| from the nearest face-aligned orientation of a cube (deg, 0-45)."""
    return float(np.degrees(abs((yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)))


def training_envelope(problem_names: list[str]) -> Envelope:
    """The envelope of ENVELOPE_WORLDS seeded training worlds of each problem file (or shipped name)."""
    from ...problem import load_problem

    env = Envelope()
    for name in problem_names:
        for seed in range(ENVELOPE_WORLDS):
            env.add(load_problem(name, seed=seed))
    return env


def differences(problem_names: list[str], problem) -> list[str]:
    """How `problem` lies outside the worlds of the training problem files, one phrase each ([] if inside)."""
    env = training_envelope(problem_names)
    out = []
    n = len(problem.blocks)
    if not env.blocks[0] <= n <= env.blocks[1]:
        lo, hi = env.blocks
        out.append(f"{n} blocks (trained on {lo}{'' if lo == hi else f'-{hi}'})")
    seen = list(env.colours.values())
    new = [b.name for b in problem.blocks
           if min(np.linalg.norm(np.subtract(b.color[:3], c)) for c in seen) > COLOUR_TOL]
    if new:
        out.append(f"block colours never in its training worlds: {', '.join(new)}")
    turned = [(b.name, folded_yaw_deg(b.yaw)) for b in problem.blocks
              if folded_yaw_deg(b.yaw) > env.max_yaw_deg + YAW_SLACK_DEG]
    if turned:
        name, deg = max(turned, key=lambda t: t[1])
        out.append(f"{name} turned {deg:.0f} deg from square (trained up to {env.max_yaw_deg:.0f} deg)")
    if problem.camera not in env.cameras:
        out.append("another camera than its training images'")
    unseen = out_of_view(problem)
    if unseen:
        more = f" and {len(unseen) - 6} more" if len(unseen) > 6 else ""
        out.append(f"out of the camera's view (the network cannot locate them): {', '.join(unseen[:6])}{more}")
    if problem.surfaces:  # the learned models were trained on one table in front of the robot, out of scope here
        out.append(f"a blocks world ({len(problem.surfaces)} surfaces: {', '.join(s.name for s in problem.surfaces)}; "
                   "trained on one table in front of the robot, which the camera sees)")
    boxes = [b.name for b in problem.blocks if not b.is_cube]
    if boxes:
        out.append(f"box-shaped blocks (trained on cubes): {', '.join(boxes)}")
    return out


def out_of_view(problem) -> list[str]:
    """The blocks whose centre lies outside the camera's image (or behind it): the network never sees them."""
    from ...scene import camera_pose, project_to_image

    c = problem.camera
    X = camera_pose(c)
    names = []
    for b in problem.blocks:
        p = np.asarray(b.position, float)
        uv = project_to_image(c, p[None])[0]
        ahead = (p - X[:3, 3]) @ X[:3, 2] > 0
        if not (ahead and 0 <= uv[0] < c.width and 0 <= uv[1] < c.height):
            names.append(b.name)
    return names
