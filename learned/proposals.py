"""The network's imagined goals decoded into a sampler's proposals, best first.

Each hypothesis of an option's rows is decoded into the pose of the option's key goal (the domain's
`LearnedHooks.key_goal`) and stands for the domain's equivalent goals (`goal_variants`). It is scored by what
the network gave it (the value of its imagined future, its confidence, its heatmap mode's share), discounted
once per better hypothesis of the same heatmap mode (`same_mode_discount`), so the next mode is tried before a
mode's near-copies.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from tamp.protocol import GoalProposal

SAME_MODE_WEIGHT = 0.1  # a hypothesis's score, once per better one of its heatmap mode (same_mode_discount)


def same_mode_discount(score: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """(A, H) factors SAME_MODE_WEIGHT ** r for hypotheses scored `score` (A, H): r is how many of the same
    mode (`modes` (H,), the object located at the same heatmap mode) score higher. Those stand for nearly the same
    goal (their xy is the mode's), so the best of the next mode is tried before a mode's third hypothesis, or
    second when the next mode holds more than a tenth of the map."""
    rank = np.zeros(score.shape, int)
    for m in np.unique(modes):
        cols = np.flatnonzero(modes == m)
        order = np.argsort(-score[:, cols], axis=1, kind="stable")
        rank[np.arange(score.shape[0])[:, None], cols[order]] = np.arange(len(cols))
    return SAME_MODE_WEIGHT ** rank


def rows_per_option(wanted: int, n_hypotheses: int, variants: int) -> int:
    """How many network rows an option needs for `wanted` proposals (each row gives `n_hypotheses` hypotheses,
    each hypothesis `variants` goals)."""
    return max(1, -(-wanted // (n_hypotheses * variants)))


def decode_proposals(out: dict, actions: list, repeats: int, n_hypotheses: int, hooks: Any,
                     decode_pose: Callable[[np.ndarray], np.ndarray], skip: int, k: int) -> dict[Any, list[GoalProposal]]:
    """{option: its proposals ranked skip..skip + k} from the network's imagined output `out` ("arm", "score",
    "image": `repeats` rows per option of `actions`, in order); `hooks`: the domain's LearnedHooks."""
    per = repeats * out["arm"].shape[1]  # each row's hypotheses: N_H, times the heatmap's modes read apart
    arm, score = out["arm"].reshape(len(actions), per, -1), out["score"].reshape(len(actions), per)
    modes = (np.arange(per) % out["arm"].shape[1]) // n_hypotheses  # the heatmap mode (and level) each was imagined at
    score = score * same_mode_discount(score, modes)
    images = None if out["image"] is None else out["image"].reshape(len(actions), per, *out["image"].shape[2:])
    result = {}
    for j, action in enumerate(actions):
        props = []
        for i in range(per):
            X, gripper = hooks.key_goal(action, decode_pose(arm[j, i]))
            img = None if images is None else (np.clip(images[j, i].transpose(1, 2, 0), 0, 1) * 255).astype(np.uint8)
            for Xv in hooks.goal_variants(X):  # e.g. both grasps of a cube
                props.append(GoalProposal(pose=Xv, gripper=gripper, score=float(score[j, i]), image=img))
        props.sort(key=lambda p: -p.score)  # stable: the variants of a hypothesis stay side by side
        result[action] = props[skip:skip + k]
    return result
