"""Several datasets of one domain read for a prompted model (labels as the domain's roles, objects named by
appearance) and the columns such a model reads of a shard's frames: role indices, prompts, goal codes and
the prior's candidate options."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tamp.datagen.store import Dataset

from .migrate import recorded_domain


MAX_OPTIONS = 12  # the prompted prior's candidate options per frame, padded (a frame's object count bounds them)


def prompted_columns(prompts: Any, vocab: tuple[str, ...], objects: tuple[str, ...], cols: dict, fr: dict,
                     nxt: np.ndarray, idx: np.ndarray) -> dict[str, np.ndarray]:
    """A prompted model's view of frames `idx`: role indices for action / prev_label / next_label, the
    action's prompt, the trial's goal code, and for the prior the candidate options of each option-start
    frame (the taken one first; options_mask marks real ones, prior_valid the frames that have them)."""
    roles = {r: i for i, r in enumerate(prompts.roles)}
    role_of = np.array([roles[prompts.role(label)] for label in vocab], np.int64)
    key_roles = {roles[r] for r in prompts.key_roles}
    n = len(idx)
    out = {"action": role_of[fr["label"][idx]], "prev_label": role_of[fr["prev_label"][idx]],
           "next_label": role_of[nxt[idx]],
           "prompt": np.zeros((n, prompts.prompt_dim), np.float32),
           "goal_code": np.zeros((n, prompts.goal_dim), np.float32),
           "options_label": np.zeros((n, MAX_OPTIONS), np.int64),
           "options_prompt": np.zeros((n, MAX_OPTIONS, prompts.prompt_dim), np.float32),
           "options_goal": np.zeros((n, MAX_OPTIONS, prompts.option_goal_dim), np.float32),
           "options_mask": np.zeros((n, MAX_OPTIONS), bool), "prior_valid": np.zeros(n, np.float32)}
    per_trial = {}  # trial -> (each object's colour, the goal): a trial's colours and goal do not change
    for row, i in enumerate(idx):
        trial = int(fr["trial"][i])
        if trial not in per_trial:
            rgba = cols["object_rgba"][fr["start"][i]]
            text = str(cols["goal"][trial])  # "" in shards written before goals were stored
            per_trial[trial] = ({name: tuple(rgba[j, :3]) for j, name in enumerate(objects) if not np.isnan(rgba[j, 0])},
                                prompts.parse_goal(text) if text else None)
        rgb, goal = per_trial[trial]
        o, t = int(cols["object"][i]), int(cols["target"][i])
        label = vocab[fr["label"][i]]
        if o < 0 or objects[o] not in rgb:
            continue  # a frame without its object (an old shard): no prompt, no prior
        opt = prompts.option(label, objects[o], objects[t] if t >= 0 else None)
        out["prompt"][row] = prompts.prompt(opt, rgb)
        if goal is not None:
            out["goal_code"][row] = prompts.goal_code(goal, rgb)
        if out["action"][row] in key_roles and goal is not None:
            cands = [opt] + [a for a in prompts.alternatives(opt, list(rgb)) if a != opt]
            for c, a in enumerate(cands[:MAX_OPTIONS]):
                out["options_label"][row, c] = out["action"][row]
                out["options_prompt"][row, c] = prompts.prompt(a, rgb)
                out["options_goal"][row, c] = prompts.option_goal(goal, a)
                out["options_mask"][row, c] = True
            out["prior_valid"][row] = 1.0
    return out


@dataclass
class PromptedDataset(Dataset):
    """One or more datasets of a domain read for a prompted model: labels as the domain's roles (its
    `PromptHooks.roles` is the vocabulary), each shard with its own dataset's objects and camera."""

    parts: list = field(default_factory=list)

    def part_of(self, shard: Path) -> Dataset:
        return next(p for p in self.parts if shard in p.shards)


def prompted(datasets: list[Dataset]) -> PromptedDataset:
    """Datasets of one domain with prompt hooks as one PromptedDataset (ValueError naming the one that
    does not fit: another domain, or a domain without prompts)."""
    from tamp.registry import get_domain

    domains = {recorded_domain(d.manifest) for d in datasets}
    if len(domains) != 1:
        raise ValueError(f"{', '.join(str(d.root) for d in datasets)}: datasets of different domains "
                         f"({', '.join(sorted(domains))}) cannot train one model")
    domain = domains.pop()
    hooks = get_domain(domain).learned
    if hooks is None or hooks.prompt is None:
        raise ValueError(f"{datasets[0].root}: the {domain!r} domain has no prompted (object-free) labels")
    counts = [d.manifest.get("counts", {}) for d in datasets]
    manifest = {"label_vocabulary": list(hooks.prompt.roles), "domain": domain,
                "parts": [str(d.root) for d in datasets],
                "shards": [dict(e, file=f"{d.root.name}/{e['file']}") for d in datasets for e in d.manifest["shards"]],
                "counts": {k: sum(c.get(k, 0) for c in counts) for k in ("trials", "successes", "frames")},
                "problem": datasets[0].manifest.get("problem", ""), "camera": datasets[0].manifest.get("camera")}
    return PromptedDataset(datasets[0].root, manifest, [s for d in datasets for s in d.shards], list(datasets))
