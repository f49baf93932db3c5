"""The learned sampler's prior over options and its value, from an observation's encoding.

A fixed-vocabulary model reads each option's prior off the logit of its key label; a prompted one scores each
option of the problem it was told from its role, prompt and relation to the goal (the runtime's
`option_prior`). Either is kept to the options that can start after the observation's previous sub-action
(the domain's `can_follow`) and renormalized. The value is V(h), Platt-scaled where the weights' config.json
holds a calibration.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .platt import apply_platt


def label_prior(prior: np.ndarray, actions: list, index: dict[str, int], key_label: Callable[[Any], str]) -> dict:
    """{option: p(its key label | h)} of a fixed-vocabulary model's prior over its labels (`index`: label -> row)."""
    return {a: float(prior[index[key_label(a)]]) for a in actions}


def option_prior(runtime: Any, enc: Any, actions: list, prior_inputs: tuple) -> dict:
    """{option: its prior} of a prompted model (`prior_inputs`: the told problem's options as the network reads
    them: their roles' rows, prompts and goal relations)."""
    p = runtime.option_prior(enc, *prior_inputs)
    return {a: float(pa) for a, pa in zip(actions, p)}


def after_previous(scores: dict, prev_label: str, can_follow: Callable[[str, Any], bool] | None) -> dict:
    """The scores of the options that can start after `prev_label` (all where the domain has no `can_follow`),
    renormalized to sum to 1 (as they are where they sum to 0)."""
    if can_follow is None:
        return scores
    legal = {a: v for a, v in scores.items() if can_follow(prev_label, a)}
    total = sum(legal.values())
    return {a: v / total for a, v in legal.items()} if total > 0 else legal


def value(enc: Any, calibration: dict | None) -> float:
    """V(h) of an encoding: the predicted chance that the task succeeds, Platt-scaled by `calibration` (None:
    as the network gives it)."""
    return apply_platt(enc.value, calibration)
