"""`LearnedGoalSampler`: the GoalSampler protocol from pixels and the robot's own state.

For an option it imagines the goal of the option's first sub-action (pick: align, 5 cm above
the grasp; place: align_with_stack, 4 cm above the release) with every hypothesis of the
network, and returns the key goal under it. Each proposal is scored by the value of its
imagined future V(h'), times the network's confidence that this hypothesis is the right one for
the scene (when the model has that head), so the planner tries promising goals first, before
any geometry. It
never reads the true world state: only `obs.image`, `obs.ee_pose`, `obs.gripper`, `obs.prev_label`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from tamp.cli import UserError
from tamp.options import Action, all_actions
from tamp.samplers import GRIPPER_OPEN, GoalProposal
from tamp.skills import PICK_ALIGN_UP, PLACE_ALIGN_UP, raised
from tamp.state import Observation

from .model import GoalPredictor, load_checkpoint
from .pose import GRIPPER_MAX, YAW_PERIOD, decode_pose, encode_ee

WEIGHTS = Path(__file__).resolve().parent / "weights" / "model.pt"


SYMMETRIC_GRASPS = 2  # each hypothesis at its folded yaw and turned by -YAW_PERIOD (learned.pose)


def turned(X: np.ndarray, angle: float) -> np.ndarray:
    """The pose X turned by `angle` about the world z axis through its own origin."""
    c, s = np.cos(angle), np.sin(angle)
    Y = np.array(X, dtype=float)
    Y[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ Y[:3, :3]
    return Y


def weights_available(path: str | Path = WEIGHTS) -> bool:
    """Whether the shipped (or given) weights file exists."""
    return Path(path).is_file()


def _blocks_of(vocab: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(l[len("pick("):-len("):align")] for l in vocab if l.startswith("pick(") and l.endswith("):align"))


class LearnedGoalSampler:
    """Goal proposals, action prior and value from the trained GoalPredictor."""

    needs_image = True

    def __init__(self, model: GoalPredictor, vocabulary: tuple[str, ...], device: str | None = None,
                 seed: int = 0) -> None:
        if len(vocabulary) != model.cfg.num_labels:
            raise UserError(f"weights: the model has {model.cfg.num_labels} labels but the vocabulary has "
                            f"{len(vocabulary)}")
        self.device = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))
        self.model = model.to(self.device).eval()
        self.vocab = tuple(vocabulary)
        self.index = {l: i for i, l in enumerate(self.vocab)}
        self.blocks = _blocks_of(self.vocab)
        self.generator = torch.Generator(device="cpu").manual_seed(seed)
        self._cache: dict = {}

    @classmethod
    def load(cls, path: str | Path = WEIGHTS, device: str | None = None, seed: int = 0) -> "LearnedGoalSampler":
        """The shipped weights (learned/weights/model.pt) unless a path is given."""
        path = Path(path)
        if not path.is_file():
            raise UserError(f"{path}: weights file not found (train one: see learned/weights/MODEL_CARD.md)")
        try:
            model, ckpt = load_checkpoint(path)
        except Exception as err:  # a truncated or foreign file
            raise UserError(f"{path}: not a GoalPredictor checkpoint ({type(err).__name__}: {err})") from None
        vocab = ckpt.get("vocabulary") or ckpt.get("label_vocabulary")
        if not vocab:
            raise UserError(f"{path}: checkpoint has no label vocabulary")
        return cls(model, tuple(vocab), device=device, seed=seed)

    # -- the network on one observation --------------------------------------------------------
    def _inputs(self, obs: Observation, n: int):
        if obs.image is None:
            raise ValueError("LearnedGoalSampler needs obs.image")
        img = torch.from_numpy(np.ascontiguousarray(obs.image)).permute(2, 0, 1).float().div(255.0)
        ee = torch.from_numpy(encode_ee(obs.ee_pose)).float()
        grip = torch.tensor([obs.gripper / GRIPPER_MAX], dtype=torch.float32)
        prev = torch.tensor(self.index.get(getattr(obs, "prev_label", None) or "none", 0))
        rep = lambda t: t.unsqueeze(0).expand(n, *t.shape).to(self.device)
        return rep(img), rep(ee), rep(grip), rep(prev)

    @torch.no_grad()
    def _run(self, obs: Observation, label: str, repeats: int = 1) -> dict:
        image, ee, grip, prev = self._inputs(obs, repeats)
        action = torch.full((repeats,), self.index[label], dtype=torch.long, device=self.device)
        cfg = self.model.cfg
        noise = None
        if cfg.noise_dim:
            noise = torch.rand((repeats, cfg.n_hypotheses, cfg.noise_dim), generator=self.generator).to(self.device)
        return self.model(image, ee, grip, prev, action, noise=noise)

    @torch.no_grad()
    def _encode(self, obs: Observation) -> torch.Tensor:
        key = (obs.image.tobytes(), tuple(np.round(obs.ee_pose, 6)), round(obs.gripper, 6),
               getattr(obs, "prev_label", None))
        if key not in self._cache:
            image, ee, grip, prev = self._inputs(obs, 1)
            h, _ = self.model.encode(image, ee, grip, prev)
            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = h
        return self._cache[key]

    # -- the protocol ------------------------------------------------------------------------
    def propose(self, obs: Observation, action: Action, k: int) -> list[GoalProposal]:
        """k imagined key goals of `action`, best imagined value first."""
        n_h = self.model.cfg.n_hypotheses
        repeats = max(1, -(-k // (n_h * SYMMETRIC_GRASPS)))
        if action.kind == "pick":
            label, up, gripper = f"pick({action.block}):align", PICK_ALIGN_UP, 0.05
        else:
            label, up, gripper = f"place(on={action.target}):align_with_stack", PLACE_ALIGN_UP, GRIPPER_OPEN
        if label not in self.index:
            raise ValueError(f"{action}: block not in this model's vocabulary ({', '.join(self.blocks)})")
        out = self._run(obs, label, repeats)
        arm = out["arm"].reshape(-1, out["arm"].shape[-1]).cpu().numpy()
        value = out["value_next"]
        if out.get("confidence_logits") is not None:  # the imagined value, weighted by how likely this
            value = value * torch.softmax(out["confidence_logits"], dim=-1)  # hypothesis is the right one
        value = value.reshape(-1).cpu().numpy()
        images = out["image"].reshape(-1, *out["image"].shape[2:]).cpu().numpy()
        props = []
        for i in range(len(arm)):
            X = raised(decode_pose(arm[i]), -up)
            img = (np.clip(images[i].transpose(1, 2, 0), 0, 1) * 255).astype(np.uint8)
            for turn in range(SYMMETRIC_GRASPS):  # the folded yaw, and the same grasp turned by YAW_PERIOD
                props.append(GoalProposal(pose=turned(X, -turn * YAW_PERIOD), gripper=gripper,
                                          score=float(value[i]), image=img))
        props.sort(key=lambda p: -p.score)  # stable: a hypothesis' two grasps stay side by side
        return props[:k]

    def prior(self, obs: Observation) -> dict[Action, float]:
        """p(a|h) over every option of the vocabulary's blocks (the planner keeps the legal ones)."""
        with torch.no_grad():
            p = torch.softmax(self.model.prior_logits(self._encode(obs)), dim=-1)[0].cpu().numpy()
        out = {}
        for a in all_actions(self.blocks):
            label = f"pick({a.block}):align" if a.kind == "pick" else f"place(on={a.target}):align_with_stack"
            out[a] = float(p[self.index[label]])
        return out

    def value(self, obs: Observation) -> float:
        """V(h): the predicted chance that the task succeeds from this observation."""
        with torch.no_grad():
            return float(self.model.value(self._encode(obs)).reshape(-1)[0])
