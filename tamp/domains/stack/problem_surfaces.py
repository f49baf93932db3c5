"""The blocks-world keys of the stacking schema: named ``surfaces``, explicit blocks ``on`` a surface or a
block (start stacks), box-shaped blocks, and what rests on what in a scene."""
from __future__ import annotations

from typing import Any

from ...schema import Where, expect_color, expect_list, expect_mapping, expect_number, expect_str, expect_vec, get_field
from .footprints import footprint, footprints_overlap
from .problem_parse import BLOCK_ON_KEYS, DEFAULT_BLOCK_SIZE, MAX_BLOCKS, SURFACE_KEYS, Placed, at_most
from .types import BlockSpec, SurfaceSpec, TableSpec

REST_TOL = 1e-3  # m: an object whose bottom is this close to a top rests on it


def table_surface(table: TableSpec) -> SurfaceSpec:
    """The ``table`` section as the surface named "table"."""
    return SurfaceSpec("table", table.size, table.center_xy, table.top_z, 0.0, table.color)


def parse_surfaces(value: Any, where: Where) -> list[SurfaceSpec]:
    """The ``surfaces`` list: named boxes whose tops support blocks (names unique)."""
    items = expect_list(value, where, "a list of surfaces", 1)
    at_most(items, MAX_BLOCKS, "surfaces", where)
    out: list[SurfaceSpec] = []
    for i, item in enumerate(items):
        w = where.at(i)
        data = expect_mapping(item, w, SURFACE_KEYS, required=("name", "size", "center_xy", "top_z"))
        name = expect_str(data["name"], w.at("name"))
        if any(s.name == name for s in out):
            w.at("name").fail(f"surface name {name!r} is used twice")
        out.append(SurfaceSpec(
            name=name, size=expect_vec(data["size"], w.at("size"), 3, positive=True),
            center_xy=expect_vec(data["center_xy"], w.at("center_xy"), 2),
            top_z=expect_number(data["top_z"], w.at("top_z")),
            yaw=get_field(data, "yaw", w, expect_number, 0.0),
            color=get_field(data, "color", w, expect_color, SurfaceSpec.color)))
    return out


def expect_block_size(value: Any, where: Where) -> float | tuple[float, float, float]:
    """A cube's edge (a number) or a box's [x, y, z]."""
    if isinstance(value, (list, tuple)):
        return expect_vec(value, where, 3, positive=True)
    return expect_number(value, where, positive=True)


def surface_under(xy, supports: list[SurfaceSpec], z: float | None = None) -> SurfaceSpec | None:
    """The highest surface whose top holds the point `xy` (with `z`: the one whose top is at z)."""
    held = [s for s in supports if s.holds_xy(xy) and (z is None or abs(s.top_z - z) <= REST_TOL)]
    return max(held, key=lambda s: s.top_z) if held else None


def parse_block_list(value: list[Any], where: Where, table: TableSpec, supports: list[SurfaceSpec] | None
                     ) -> list[Placed]:
    """The list form of ``blocks``: each block given by `position`, and/or `on` a surface or another block
    (its z follows; its xy defaults to the block's below). Without `surfaces` (`supports` None) and `on`,
    a block rests on the table, as always."""
    if not value:
        where.fail("expected at least one block")
    at_most(value, MAX_BLOCKS, "blocks", where)
    names = [b.name for b in supports or []]
    raw = []
    for i, item in enumerate(value):
        w = where.at(i)
        data = expect_mapping(item, w, BLOCK_ON_KEYS, required=("name",))
        if "position" not in data and "on" not in data:
            w.at("position").fail("missing required key")
        name = expect_str(data["name"], w.at("name"))
        color = expect_color(data.get("color"), w.at("color"), default_name=name)
        size = get_field(data, "size", w, expect_block_size, DEFAULT_BLOCK_SIZE)
        position = expect_vec(data["position"], w.at("position"), (2, 3)) if "position" in data else None
        raw.append(dict(w=w, name=name, size=size, color=color, position=position,
                        yaw=get_field(data, "yaw", w, expect_number, 0.0),
                        on=get_field(data, "on", w, expect_str, None)))
    by_name = {r["name"]: r for r in raw}
    placed: dict[str, Placed] = {}
    carrying: dict[str, str] = {}  # bottom block -> the block given on it

    def place(r: dict, path: tuple[str, ...]) -> Placed:
        name, w, on = r["name"], r["w"], r["on"]
        if name in placed:
            return placed[name]
        h = BlockSpec(name, r["color"], r["size"], (0, 0, 0)).height
        pos = r["position"]
        if on is not None and pos is not None and len(pos) == 3:
            w.at("position").fail("give [x, y] with 'on' (z follows from what the block stands on)")
        if on is None or on in names:
            if pos is None:
                w.at("position").fail(f"a block on surface {on!r} needs a position [x, y]")
            if on is None and supports is None:
                z = pos[2] if len(pos) == 3 else table.top_z + h / 2
            elif on is None:  # with surfaces: [x, y] rests on the surface under it
                surface = surface_under(pos[:2], supports)
                if len(pos) == 3:
                    z = pos[2]
                elif surface is None:
                    w.at("position").fail(f"no surface under ({pos[0]:g}, {pos[1]:g}) "
                                          f"(surfaces: {', '.join(names)})")
                else:
                    z = surface.top_z + h / 2
            else:
                surface = next(s for s in supports if s.name == on)
                if not surface.holds_xy(pos[:2]):
                    w.at("position").fail(f"({pos[0]:g}, {pos[1]:g}) is off surface {on!r}")
                z = surface.top_z + h / 2
            spec = BlockSpec(name, r["color"], r["size"], (pos[0], pos[1], z), r["yaw"])
        else:
            if on == name:
                w.at("on").fail(f"block {name!r} cannot stand on itself")
            if on not in by_name:
                w.at("on").fail(f"unknown 'on' target {on!r} (surfaces: {', '.join(names) or 'none, only the table'}; "
                                f"blocks: {', '.join(by_name)})")
            if on in path:
                w.at("on").fail(f"the blocks' 'on' form a cycle through {name!r}")
            if on in carrying:
                w.at("on").fail(f"block {on!r} already carries {carrying[on]!r}")
            carrying[on] = name
            below = place(by_name[on], path + (name,)).spec
            if not below.is_cube:
                w.at("on").fail(f"block {name!r} cannot stand on {on!r}: a box (a blocker) is no support, "
                                "only a cube is")
            xy = below.position[:2] if pos is None else pos[:2]
            spec = BlockSpec(name, r["color"], r["size"], (xy[0], xy[1], below.position[2] + below.height / 2 + h / 2),
                             r["yaw"])
        placed[name] = Placed(spec, w.at("position") if pos is not None else w.at("on"), False)
        return placed[name]

    return [place(r, ()) for r in raw]


def rests_on(spec, others, supports: list[SurfaceSpec]) -> str | None:
    """What a block or obstacle rests on: a block of `others` (whose top its bottom meets over their
    footprints' overlap) or a surface of `supports` (its top holding the centre); None if nothing."""
    bottom = spec.position[2] - (spec.height if isinstance(spec, BlockSpec) else spec.size[2]) / 2
    mine = footprint(spec)
    for other in others:
        if other.name != spec.name and isinstance(other, BlockSpec) and abs(other.position[2] + other.height / 2 - bottom) \
                <= REST_TOL and footprints_overlap(mine, footprint(other)):
            return other.name
    s = surface_under(spec.position[:2], supports, bottom)
    return s.name if s is not None else None


def start_stacked(blocks: list[BlockSpec]) -> bool:
    """Whether some block starts on another block."""
    return any(rests_on(b, blocks, []) is not None for b in blocks)
