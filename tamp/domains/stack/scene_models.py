"""The stacking scene's Drake models, shared by the planning World and the simulator: the table (or the
named surfaces), the obstacles and the blocks (cubes, or boxes), added to a plant from tamp/models/."""
from __future__ import annotations

from ...scene import fill_model


def _rgba(c) -> dict:
    return dict(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))


def add_supports(parser, problem) -> dict[str, str]:
    """Weld the table (a problem without surfaces: body "table_top") or every surface (body = its name);
    returns support name -> body name."""
    if not problem.surfaces:
        t = problem.table
        parser.AddModelsFromString(fill_model(
            "table.sdf", cx=float(t.center_xy[0]), cy=float(t.center_xy[1]), cz=float(t.top_z - t.size[2] / 2),
            sx=float(t.size[0]), sy=float(t.size[1]), sz=float(t.size[2]), **_rgba(t.color)), "sdf")
        return {"table": "table_top"}
    for s in problem.surfaces:
        parser.AddModelsFromString(fill_model(
            "surface.sdf", name=s.name, cx=float(s.center_xy[0]), cy=float(s.center_xy[1]),
            cz=float(s.top_z - s.size[2] / 2), yaw=float(s.yaw), sx=float(s.size[0]), sy=float(s.size[1]),
            sz=float(s.size[2]), **_rgba(s.color)), "sdf")
    return {s.name: s.name for s in problem.surfaces}


def add_obstacles(parser, problem) -> list:
    """The static box obstacles; returns their model instances."""
    return [parser.AddModelsFromString(fill_model(
        "obstacle.sdf", name=o.name, x=float(o.position[0]), y=float(o.position[1]), z=float(o.position[2]),
        yaw=float(o.yaw), sx=float(o.size[0]), sy=float(o.size[1]), sz=float(o.size[2]), **_rgba(o.color)),
        "sdf")[0] for o in problem.obstacles]


def add_block(parser, blk, mass: float):
    """One free block (a cube from block.sdf, whose mass is 0.1 kg; a box from box_block.sdf); its instance."""
    if blk.is_cube:
        return parser.AddModelsFromString(fill_model(
            "block.sdf", name=blk.name, size=float(blk.size), inertia=float(mass * blk.size**2 / 6),
            **_rgba(blk.color)), "sdf")[0]
    x, y, z = (float(v) for v in blk.dims)
    return parser.AddModelsFromString(fill_model(
        "box_block.sdf", name=blk.name, mass=float(mass), ixx=mass * (y * y + z * z) / 12,
        iyy=mass * (x * x + z * z) / 12, izz=mass * (x * x + y * y) / 12, sx=x, sy=y, sz=z,
        **_rgba(blk.color)), "sdf")[0]
