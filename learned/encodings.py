"""The learned sampler's memory of encoded observations: a search hands one observation object to a node's
prior, value and every option's proposals, and revisits a node's observation while it expands the node, so
each is encoded once: found by the object, then by its content (image, tool pose, gripper, previous label)."""
from __future__ import annotations

from collections import OrderedDict
from typing import Any, Callable

import numpy as np

from tamp.state import gripper_opening

CACHED_ENCODINGS = 64  # encodings kept (a search revisits a node's observation while it expands the node)


def remember(cache: OrderedDict, key: Any, item: Any) -> None:
    """Put `item` in a least-recently-used cache of CACHED_ENCODINGS entries."""
    cache[key] = item
    cache.move_to_end(key)
    if len(cache) > CACHED_ENCODINGS:
        cache.popitem(last=False)


class EncodingCache:
    """Encodings by observation object and by observation content, the CACHED_ENCODINGS most recent of each."""

    def __init__(self) -> None:
        self.by_id: OrderedDict = OrderedDict()  # id(obs) -> (obs, Encoding)
        self.by_content: OrderedDict = OrderedDict()  # the observation's content -> Encoding

    def get(self, obs: Any, encode: Callable[[Any], Any]) -> Any:
        """`obs`'s encoding, `encode(obs)` only when neither the object nor its content was encoded lately."""
        hit = self.by_id.get(id(obs))
        if hit is not None and hit[0] is obs:
            return hit[1]
        if obs.image is None:
            raise ValueError("LearnedGoalSampler needs obs.image")
        prev = getattr(obs, "prev_label", None) or "none"
        key = (obs.image.tobytes(), tuple(np.round(obs.ee_pose, 6)), round(gripper_opening(obs.gripper), 6), prev)
        enc = self.by_content.get(key)
        if enc is None:
            enc = encode(obs)
        remember(self.by_content, key, enc)
        remember(self.by_id, id(obs), (obs, enc))  # holding obs keeps its id from being reused
        return enc

    def clear(self) -> None:
        self.by_id.clear()
        self.by_content.clear()
