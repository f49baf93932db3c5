"""Checking YAML problem files: typed field checks (the one-line `ProblemError` and the strict YAML
reader live in `tamp.yaml_read` and are re-exported here).

Every domain's schema (tamp.domains.<name>.problem) is written with these helpers, so every
mistake in any problem file reads the same: one line ``"<path>: <field>: <message>"``, where
field is a dotted/indexed path such as ``blocks[2].position`` or ``goal.on[0]``; an error that
concerns the whole file has no field and reads ``"<path>: <message>"``.
"""
from __future__ import annotations

import itertools
import math
import sys
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from typing import Any, NoReturn

import numpy as np

from .types import RGBA, CameraSpec
from .yaml_read import ProblemError

__all__ = ["Checker", "MAX_SPOTS", "Where", "describe", "expect_color", "expect_int", "expect_list", "expect_mapping",
           "expect_number", "expect_range", "expect_spots", "expect_str", "expect_vec", "get_field", "number",
           "parse_camera", "renamed_key", "vec"]

SPLITS = ("train", "test")  # a problem file's training worlds and its held-out ones (where it holds some out)

PALETTE: dict[str, RGBA] = {
    "red": (0.85, 0.12, 0.12, 1.0),
    "green": (0.15, 0.70, 0.20, 1.0),
    "blue": (0.15, 0.30, 0.85, 1.0),
    "yellow": (0.95, 0.85, 0.10, 1.0),
    "orange": (1.00, 0.55, 0.10, 1.0),
    "purple": (0.55, 0.25, 0.75, 1.0),
    "cyan": (0.10, 0.80, 0.85, 1.0),
    "magenta": (0.90, 0.20, 0.70, 1.0),
    "white": (0.95, 0.95, 0.95, 1.0),
    "black": (0.08, 0.08, 0.08, 1.0),
    "grey": (0.50, 0.50, 0.50, 1.0),
    "gray": (0.50, 0.50, 0.50, 1.0),
}

SPOT_GRID_KEYS = ("x", "y")
CAMERA_KEYS = ("target", "distance", "pitch_deg", "yaw_deg", "fov_y_deg", "width", "height")

# --------------------------------------------------------------------------------------------
# Typed field checking


@dataclass(frozen=True)
class Where:
    """The place of a value: the file it came from and its field path inside it."""

    source: str
    field: str = ""

    def at(self, key: str | int) -> Where:
        """The place of mapping key `key` (a name) or list index `key` (an int) below this one."""
        if isinstance(key, int):
            return Where(self.source, f"{self.field}[{key}]")
        return Where(self.source, f"{self.field}.{key}" if self.field else key)

    def named(self, name: str) -> Where:
        """The place of the list item called `name`, e.g. ``blocks[red]``."""
        return Where(self.source, f"{self.field}[{name}]")

    def fail(self, message: str) -> NoReturn:
        """Raise a ProblemError about the value here."""
        raise ProblemError(self.source, self.field, message)


class _Full(Exception):
    """The rendering reached its length limit."""


def describe(value: Any, limit: int = 60) -> str:
    """A short YAML-flavoured rendering of `value` for error messages.

    Never longer than `limit` characters, and bounded work whatever the value: the rendering
    stops as soon as it has more than `limit` characters, long strings and huge numbers are cut
    before they are rendered, and nesting deeper than a few levels is shown as ``...``.
    """
    limit = max(int(limit), 3)
    parts: list[str] = []
    room = [limit + 1]  # characters still wanted; one more than fits tells that the text was cut

    def put(text: str) -> None:
        parts.append(text[: room[0]])
        room[0] -= len(text)
        if room[0] <= 0:
            raise _Full

    def render(v: Any, depth: int) -> None:
        if isinstance(v, bool):
            put("true" if v else "false")
        elif v is None:
            put("null")
        elif isinstance(v, (list, tuple)):
            if depth >= 8:
                put("[...]")
                return
            put("[")
            for i, item in enumerate(v):
                if i:
                    put(", ")
                render(item, depth + 1)
            put("]")
        elif isinstance(v, dict):
            if depth >= 8:
                put("a mapping {...}")
                return
            put("a mapping {")
            for i, key in enumerate(v):
                if i:
                    put(", ")
                render(key, 8)  # a key is shown flat
                put(": ...")
            put("}")
        elif isinstance(v, str):
            put(repr(v[: limit + 1]) if len(v) > limit else repr(v))
        elif isinstance(v, int):
            put(repr(v) if v.bit_length() <= 256 else "a very large whole number")
        elif isinstance(v, float):
            put(repr(v))
        else:
            put(f"a {type(v).__name__}")

    try:
        render(value, 0)
    except _Full:
        pass
    text = "".join(parts)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _is_number(value: Any) -> bool:
    """Whether `value` is an int or float (a bool is not a number)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def expect_mapping(
    value: Any, where: Where, allowed: Collection[str], required: Collection[str] = ()
) -> dict[str, Any]:
    """`value` as a mapping with string keys, all in `allowed`, including every `required` one."""
    if not isinstance(value, dict):
        where.fail(f"expected a mapping, got {describe(value)}")
    for key in value:
        if not isinstance(key, str):
            where.fail(f"keys must be names, got {describe(key)}")
        if key not in allowed:
            where.at(key).fail(f"unknown key {key!r} (allowed: {', '.join(allowed)})")
    for key in required:
        if key not in value:
            where.at(key).fail("missing required key")
    return value


def expect_list(value: Any, where: Where, what: str = "a list", min_len: int = 0) -> list[Any]:
    """`value` as a list (a tuple is accepted too) of at least `min_len` items."""
    if not isinstance(value, (list, tuple)):
        where.fail(f"expected {what}, got {describe(value)}")
    if len(value) < min_len:
        need = "not empty" if min_len == 1 else f"at least {min_len} items"
        where.fail(f"expected {what} ({need}), got {describe(value)}")
    return list(value)


def expect_str(value: Any, where: Where) -> str:
    """`value` as a non-empty string."""
    if not isinstance(value, str):
        where.fail(f"expected a name (a string), got {describe(value)}")
    if not value.strip():
        where.fail("expected a non-empty name")
    return value


def expect_number(
    value: Any,
    where: Where,
    *,
    positive: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
) -> float:
    """`value` as a finite float, optionally > 0 and within [minimum, maximum]."""
    if not _is_number(value):
        where.fail(f"expected a number, got {describe(value)}")
    number = float(value)
    if not math.isfinite(number):
        where.fail(f"expected a finite number, got {describe(value)}")
    if positive and number <= 0:
        where.fail(f"expected a positive number, got {describe(value)}")
    if minimum is not None and number < minimum:
        where.fail(f"expected a number >= {minimum:g}, got {describe(value)}")
    if maximum is not None and number > maximum:
        where.fail(f"expected a number <= {maximum:g}, got {describe(value)}")
    return number


def expect_int(value: Any, where: Where, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """`value` as an int (not a bool, not a float) within [minimum, maximum]."""
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        where.fail(f"expected a whole number, got {describe(value)}")
    number = int(value)
    if minimum is not None and number < minimum:
        where.fail(f"expected a whole number >= {minimum}, got {number}")
    if maximum is not None and number > maximum:
        where.fail(f"expected a whole number <= {maximum}, got {number}")
    return number


def expect_vec(value: Any, where: Where, n: int | Sequence[int], *, positive: bool = False) -> tuple[float, ...]:
    """`value` as a tuple of `n` finite floats (`n` may list several allowed lengths)."""
    lengths = (n,) if isinstance(n, int) else tuple(n)
    what = "a list of " + " or ".join(str(k) for k in lengths) + " numbers"
    if not isinstance(value, (list, tuple)) or len(value) not in lengths:
        where.fail(f"expected {what}, got {describe(value)}")
    return tuple(expect_number(v, where.at(i), positive=positive) for i, v in enumerate(value))


def expect_range(value: Any, where: Where) -> tuple[float, float]:
    """`value` as an interval [lo, hi] with lo <= hi."""
    lo, hi = expect_vec(value, where, 2)
    if lo > hi:
        where.fail(f"lower bound {lo:g} is above upper bound {hi:g}")
    return lo, hi


def expect_color(value: Any, where: Where, default_name: str | None = None) -> RGBA:
    """`value` as RGBA: a palette name, [r, g, b] or [r, g, b, a] in [0, 1]; null means the
    palette colour called `default_name`."""
    if value is None and default_name is not None:
        value = default_name
        if value not in PALETTE:
            where.fail(f"no colour given and {value!r} is not a palette colour ({', '.join(PALETTE)})")
    if isinstance(value, str):
        if value not in PALETTE:
            where.fail(f"unknown colour {value!r} (palette: {', '.join(PALETTE)})")
        return PALETTE[value]
    if not isinstance(value, (list, tuple)) or len(value) not in (3, 4):
        where.fail(f"expected a palette name or a list of 3 or 4 numbers (RGB or RGBA), got {describe(value)}")
    rgba = [expect_number(v, where.at(i), minimum=0.0, maximum=1.0) for i, v in enumerate(value)]
    return (rgba[0], rgba[1], rgba[2], rgba[3] if len(rgba) == 4 else 1.0)


MAX_SPOTS = 100_000  # candidate spots of one distribution (a grid counts x values times y values)


def expect_spots(value: Any, where: Where) -> tuple[tuple[float, float], ...]:
    """Candidate (x, y) spots: a list of [x, y] pairs or a grid mapping {x: [...], y: [...]};
    at most MAX_SPOTS of them, none listed twice."""
    if isinstance(value, dict):
        grid = expect_mapping(value, where, SPOT_GRID_KEYS, required=SPOT_GRID_KEYS)
        axes = []
        for key in SPOT_GRID_KEYS:
            values = expect_list(grid[key], where.at(key), "a list of numbers", 1)
            if len(values) > MAX_SPOTS:
                where.at(key).fail(f"too many spots: {len(values)} values (at most {MAX_SPOTS} spots)")
            axes.append([expect_number(v, where.at(key).at(i)) for i, v in enumerate(values)])
        if len(axes[0]) * len(axes[1]) > MAX_SPOTS:
            where.fail(f"too many spots: a grid of {len(axes[0])} x {len(axes[1])} (at most {MAX_SPOTS} spots)")
        spots = tuple(itertools.product(*axes))
    else:
        items = expect_list(value, where, "a list of [x, y] spots or a mapping {x: [...], y: [...]}", 1)
        if len(items) > MAX_SPOTS:
            where.fail(f"too many spots: {len(items)} (at most {MAX_SPOTS})")
        spots = tuple(expect_vec(item, where.at(i), 2) for i, item in enumerate(items))
    first: dict[tuple[float, float], int] = {}
    for i, spot in enumerate(spots):
        if spot in first:
            where.fail(f"spot {describe(list(spot))} is listed twice (items {first[spot]} and {i})")
        first[spot] = i
    return spots


Checker = Callable[[Any, Where], Any]


def number(**bounds: Any) -> Checker:
    """A checker of numbers with the given `expect_number` bounds."""
    return lambda value, where: expect_number(value, where, **bounds)


def vec(n: int | Sequence[int], **bounds: Any) -> Checker:
    """A checker of lists of `n` numbers."""
    return lambda value, where: expect_vec(value, where, n, **bounds)


def renamed_key(data: dict[str, Any], old: str, new: str, where: Where) -> dict[str, Any]:
    """`data` with a deprecated key `old` read as `new` (one line on stderr says so); both at once fail."""
    if old not in data:
        return data
    if new in data:
        where.at(old).fail(f"is the old name of {new!r}; give only {new!r}")
    print(f"{where.source}: {where.at(old).field}: deprecated name, read as {new!r}", file=sys.stderr)
    return {(new if k == old else k): v for k, v in data.items()}


def get_field(data: dict[str, Any], key: str, where: Where, check: Checker, default: Any) -> Any:
    """`check(data[key])` at the key's place, or `default` when the key is absent."""
    return check(data[key], where.at(key)) if key in data else default


# --------------------------------------------------------------------------------------------
# Sections every domain shares


def parse_camera(value: Any, where: Where, base: CameraSpec | None = None) -> CameraSpec:
    """The ``camera`` section (angles in degrees in the file, radians in the result); absent keys
    take `base`'s values (default: the stacking task's camera)."""
    data = expect_mapping(value, where, CAMERA_KEYS)
    base = base or CameraSpec()

    def degrees(key: str, default: float, **bounds: float) -> float:
        """The angle at `key`, converted to radians."""
        if key not in data:
            return default
        return math.radians(expect_number(data[key], where.at(key), **bounds))

    fov = degrees("fov_y_deg", base.fov_y, positive=True)
    if fov >= math.pi:
        where.at("fov_y_deg").fail(f"expected a field of view below 180 degrees, got {data['fov_y_deg']!r}")
    return CameraSpec(
        target=get_field(data, "target", where, vec(3), base.target),
        distance=get_field(data, "distance", where, number(positive=True), base.distance),
        pitch=degrees("pitch_deg", base.pitch),
        yaw=degrees("yaw_deg", base.yaw),
        fov_y=fov,
        width=get_field(data, "width", where, lambda v, w: expect_int(v, w, minimum=1), base.width),
        height=get_field(data, "height", where, lambda v, w: expect_int(v, w, minimum=1), base.height),
    )
