"""`LearnedGoalSampler`: the GoalSampler protocol from pixels and the robot's own state.

For an option it imagines the goal of the option's key sub-action (the domain says which:
stacking: pick's align, 5 cm above the grasp, place's align_with_stack, 4 cm above the release;
navigation: the drive's standoff pose) with every hypothesis of the network, and returns the
key goal under it. The domain (tamp.domains, `LearnedHooks`) also gives the pose encoding and
the shipped weights file. Each proposal is scored by the value of its
imagined future V(h'), times the network's confidence that this hypothesis is the right one
(when the model has that head), times the share of the object's heatmap its mode holds (each of the
LOCATE_MODES strongest modes is imagined apart, and a mode's later hypotheses are discounted:
`learned.proposals.same_mode_discount`), so the planner tries promising goals first, before any geometry; each
stands for the domain's equivalent goals (`goal_variants`). Asked again for an option (`skip=`), it gives its
next-ranked proposals. It never reads the true world state: only `obs.image`, `obs.ee_pose`,
`obs.gripper`, `obs.prev_label` (and the problem's declared rest heights, `LearnedHooks.rest_heights`).

The sampler holds what it was told and asks its parts: `learned.loading` opens the weights (ONNX Runtime, or
torch), `learned.encodings` keeps each observation's encoding, `learned.proposals` decodes the imagined goals
and `learned.prior_value` gives the prior and the value.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tamp.errors import UserError
from tamp.registry import DEFAULT_DOMAIN, domain_of, get_domain
from tamp.protocol import GoalProposal
from tamp.state import Observation, gripper_opening
from tamp.types import CameraSpec

from . import prior_value, shipped
from .config import NOWHERE
from .encodings import EncodingCache
from .loading import open_weights, read_model, torch_runtime
from .pose import encoding_for
from .proposals import decode_proposals, rows_per_option
from .weights_domain import label_objects

if TYPE_CHECKING:
    from .model import GoalPredictor
    from .runtime import Encoding

Action = object  # an option of the sampler's domain


def _rest_levels(hooks: Any, problem: Any) -> np.ndarray | None:
    """The heights (m) the problem's objects can rest at (the domain's `rest_heights`), at least two (a model
    reads the two nearest its height reading: a lone level is paired with one far off, which scores nil)."""
    if hooks.rest_heights is None:
        return None
    levels = np.unique(np.asarray(hooks.rest_heights(problem), np.float32))
    if levels.size == 0:
        return None
    return levels if levels.size >= 2 else np.append(levels, levels[0] + np.float32(100.0))


class LearnedGoalSampler:
    """Goal proposals, action prior and value from the trained GoalPredictor."""

    needs_image = True
    ranked = True  # asked again for an option (skip=n), it gives its next-ranked proposals (tamp.protocol)
    name = "learned"  # how a solve's result names it

    def __init__(self, model: GoalPredictor, vocabulary: tuple[str, ...], device: str | None = None,
                 seed: int = 0, domain: str = DEFAULT_DOMAIN, source: str | Path | None = None, *,
                 images: bool = False, threads: int | None = None, runtime: Any = None) -> None:
        """`images`: also decode each proposal's imagined goal image (off for planning: the poses
        alone skip the decoder's convolutions). `threads`: torch's intra-op threads, set when the
        sampler is built (default 1, or $TAMP_TORCH_THREADS; 0 keeps torch's setting: learned.threads).
        `runtime`: what runs the network (`learned.onnx_runtime.OnnxRuntime`); default a TorchRuntime of `model`."""
        if runtime is None:
            from .runtime import TorchRuntime  # imports torch: only once a torch-run sampler is built

            runtime = TorchRuntime(model, device, threads)
        self.runtime, self._model, self.cfg, self.device = runtime, model, runtime.cfg, runtime.device
        if len(vocabulary) != self.cfg.num_labels:
            raise UserError(f"weights: the model has {self.cfg.num_labels} labels but the vocabulary has "
                            f"{len(vocabulary)}")
        self.images = images  # decode the imagined goal images (--imagine, evaluation); poses alone otherwise
        self.vocab = tuple(vocabulary)
        self.source = str(source) if source is not None else "the given model"  # names the weights in errors
        self.index = {l: i for i, l in enumerate(self.vocab)}
        self.domain = domain
        self.hooks = get_domain(domain).learned
        self.encode_ee, self.decode_pose, self.gripper_max = encoding_for(domain)
        # a prompted model names objects by appearance: it learns the problem's objects and goal from
        # `use_problem` (check_problem calls it), and its options are the problem's
        self.prompts = self.hooks.prompt if self.cfg.prompt_dim else None
        if self.cfg.prompt_dim and self.prompts is None:
            raise UserError(f"{self.source}: a prompted model, but the {domain!r} domain has no prompt hooks")
        self.actions = [] if self.prompts else list(self.hooks.actions(self.vocab))
        self.colours: dict | None = None  # {object: appearance} of the problem in use (prompted models)
        self.levels: np.ndarray | None = None  # the heights objects of that problem rest at (domain hook rest_heights)
        self.goal: Any = None  # that problem's goal
        self._goal_code: np.ndarray | None = None
        self._prior_inputs: tuple | None = None  # the problem's options as the prompted prior reads them
        self.rng = np.random.default_rng(seed)  # the transforms' noise z, drawn per call
        self.encodings = EncodingCache()  # each observation encoded once (learned.encodings)
        self._run_config: dict | None = None  # the config.json beside the weights, read on first use

    @classmethod
    def load(cls, path: str | Path | None = None, device: str | None = None, seed: int = 0,
             domain: str = DEFAULT_DOMAIN, *, images: bool = False, threads: int | None = None,
             runtime: str = "auto") -> "LearnedGoalSampler":
        """The domain's shipped weights (stacking: learned/weights/model.pt) unless a path or a shipped name is
        given (`learned.shipped`: "stack_prompted", "navigate", "default"; a file that exists wins).

        `runtime`: "onnx" runs the weights' ONNX export (`python -m learned.export`) on ONNX Runtime,
        without importing torch; "torch" the GoalPredictor itself; "auto" (default) the export when
        it exists, was made from exactly this file, onnxruntime is installed and neither images nor
        a device were asked for, else torch. Weights of another domain are refused here (by the
        domain the file stores, or, in files that store none, by which domain its label vocabulary
        is); so is an unreadable file. Each is a one-line UserError naming the file."""
        opened = open_weights(path, device, domain, images=images, threads=threads, runtime=runtime)
        return cls(opened.model, opened.vocabulary, device=device, seed=seed, domain=domain, source=opened.path,
                   images=images, threads=threads, runtime=opened.runtime)

    @property
    def run_config(self) -> dict:
        """The config.json beside the weights (their training run's record; {} without one), read once."""
        if self._run_config is None:
            self._run_config = shipped.weights_config(self.source)
        return self._run_config

    def training_problems(self) -> list[str]:
        """The problem files (or shipped names) of the datasets these weights were trained on, from the
        config.json beside them ([] when it does not say)."""
        info = self.run_config.get("dataset") or {}
        if info.get("problems"):
            return list(info["problems"])
        # older configs name only the dataset folders, which the model cards name after their problem files
        from tamp.problem import shipped_problems

        shipped = set(shipped_problems())
        return [Path(p).name for p in info.get("parts", [info.get("root", "")]) if Path(p).name in shipped]

    def scene_differences(self, problem: Any) -> list[str]:
        """How `problem` lies outside the worlds these weights were trained on (the domain's phrases; [] when
        it cannot be told)."""
        names = self.training_problems()
        if not names or self.hooks.scene_differences is None:
            return []
        try:
            return self.hooks.scene_differences(names, problem)
        except Exception:  # noqa: BLE001 - a training problem file that no longer loads: nothing to tell
            return []

    @property
    def model(self) -> "GoalPredictor":
        """The GoalPredictor behind the sampler (read from the weights file, importing torch, when the
        sampler runs their ONNX export)."""
        if self._model is None:
            self._model = read_model(self.source)
        return self._model

    def check_problem(self, problem: Any) -> None:
        """Refuse, before any planning, a problem with options these weights cannot imagine.

        The search asks the sampler about every legal option sooner or later (an option missing
        from the prior is still tried), so any object of the problem the weights were not trained
        on (a label of the problem's vocabulary missing from the model's) is refused, whether or
        not the goal names it. One-line UserError naming the problem file, the weights and the objects.
        """
        d = domain_of(problem)
        source = getattr(problem, "source", None) or getattr(problem, "name", "the problem")
        if d.name != self.domain:
            raise UserError(f"{source}: a problem of the {d.name!r} domain, but the learned sampler's weights "
                            f"({self.source}) are of the {self.domain!r} domain")
        if self.prompts is not None:  # any object the domain can describe: nothing to refuse
            self.use_problem(problem)
            return
        what = self.unknown_to_weights(problem)
        if not what:
            return
        known = list(dict.fromkeys(o for label in self.vocab for o in label_objects(label)))
        names = shipped.prompted_for(self.domain)
        prompted = (f", --weights {' or '.join(names)} (shipped models that name objects by colour)" if len(names) > 1
                    else "".join(f", --weights {n} (a shipped model that names objects by colour)" for n in names))
        raise UserError(f"{source}: the learned sampler's weights ({self.source}) were not trained on {what} "
                        f"(they know {', '.join(known) or 'no objects'}); use a problem of those objects{prompted}, "
                        "or --sampler geometric")

    def unknown_to_weights(self, problem: Any) -> str:
        """What of `problem` a fixed-vocabulary model was not trained on, as a phrase ("object 'cyan'", "the
        labels ..."); "" when it knows everything (and always for a prompted model)."""
        if self.prompts is not None:
            return ""
        d = domain_of(problem)
        missing = [label for label in d.vocabulary(problem) if label not in self.index]
        if not missing:
            return ""
        named = {o for label in missing for o in label_objects(label)}
        unknown = [o for o in d.object_names(problem) if o in named]
        return (f"{'object' if len(unknown) == 1 else 'objects'} {', '.join(map(repr, unknown))}" if unknown
                else f"the label{'s' if len(missing) > 1 else ''} {', '.join(map(repr, missing[:3]))}")

    def use_problem(self, problem: Any) -> None:
        """Tell a prompted model the problem it plans for: its objects' appearance (the prompts), its goal
        (the value and prior read it) and its options. A fixed-vocabulary model needs none of it."""
        self._check_camera(problem)
        self.levels = _rest_levels(self.hooks, problem)
        if self.prompts is None:
            return
        d = domain_of(problem)
        self.colours = self.prompts.colours(problem)
        self.goal = problem.goal
        self._goal_code = np.asarray(self.prompts.goal_code(problem.goal, self.colours), np.float32)
        self.actions = [a for a in self.hooks.actions(d.vocabulary(problem)) if self._describable(a)]
        self._prior_inputs = None if not self.actions else (  # fixed for the problem: made once, not per node
            np.array([self.index[self.prompts.role(self.hooks.key_label(a))] for a in self.actions]),
            self._prompts_of(self.actions),
            np.stack([self.prompts.option_goal(self.goal, a) for a in self.actions]).astype(np.float32))
        self.forget()  # V(h) depends on the goal

    def _check_camera(self, problem: Any) -> None:
        """A warning when the problem's camera is not the one a camera-anchored model was trained with: its
        images then look different and its ray geometry is another camera's."""
        trained, camera = self.cfg.camera, getattr(problem, "camera", None)
        if trained and camera is not None and CameraSpec.from_fields(trained) != camera:
            print(f"warning: {self.source}: the problem's camera differs from the one the model was trained with; "
                  "its goals may be off (retrain on data from this camera)", file=sys.stderr)

    @property
    def trained_robot(self) -> str:
        """The arm the weights' training images show (`ModelConfig.robot`; "ur5" for weights from before it)."""
        return self.cfg.robot

    def can_propose(self, action: Action) -> bool:
        """Whether these weights can imagine `action`'s goal: its key label is one they were trained on and, for a
        prompted model, every object it names has an appearance in the problem told (a surface has none: a place
        on a table is an option no shipped model was trained on). `propose` gives [] for any other option."""
        label = self.hooks.key_label(action)
        if self.prompts is None:
            return label in self.index
        return self.prompts.role(label) in self.index and self.colours is not None and self._describable(action)

    def untrained_objects(self, problem: Any) -> tuple[str, ...]:
        """The objects `problem`'s options name that these weights cannot imagine a goal at (a fixed-vocabulary
        model: those of labels it lacks; a prompted one: those without an appearance, e.g. a goal's table)."""
        d = domain_of(problem)
        known = set(self.prompts.colours(problem)) if self.prompts is not None else None
        found = []
        for label in d.vocabulary(problem):
            key = self.prompts.role(label) if self.prompts is not None else label
            for o in label_objects(label):
                if (key not in self.index or (known is not None and o not in known)) and o not in found:
                    found.append(o)
        return tuple(found)

    def _describable(self, action: Action) -> bool:
        try:
            self.prompts.prompt(action, self.colours)
            return True
        except KeyError:  # an object absent from this world
            return False

    def _label_index(self, label: str) -> int:
        """The network's index of a label (a prompted model's: of the label's role); 0 ("none") if unknown."""
        return self.index.get(self.prompts.role(label) if self.prompts is not None else label, 0)

    def _require_problem(self) -> None:
        """A prompted model cannot run before `use_problem`: a one-line UserError saying so."""
        if self.prompts is not None and self.colours is None:
            raise UserError(f"{self.source}: a prompted model must be told the problem first: "
                            "sampler.use_problem(problem) (tamp.solve does it through check_problem)")

    def _prompts_of(self, actions: list) -> np.ndarray:
        self._require_problem()
        return np.stack([self.prompts.prompt(a, self.colours) for a in actions]).astype(np.float32)

    def _encode_with(self, runtime: Any, obs: Observation) -> Any:
        """`obs` through `runtime`'s encoder (with the goal's code for a goal-conditioned model)."""
        self._require_problem()
        goal = {} if self._goal_code is None else {"goal": self._goal_code}
        prev = getattr(obs, "prev_label", None) or "none"
        return runtime.encode(obs.image, self.encode_ee(obs.ee_pose), gripper_opening(obs.gripper) / self.gripper_max,
                              self._label_index(prev), **goal)

    # -- the network on one observation --------------------------------------------------------
    def encode(self, obs: Observation) -> Encoding:
        """The observation through the encoder, once: cached by the observation object (a search hands
        the same one to a node's prior, value and every option's proposals), then by its content."""
        return self.encodings.get(obs, lambda o: self._encode_with(self.runtime, o))

    def forget(self) -> None:
        """Drop the cached encodings (a benchmark timing the encoder; memory)."""
        self.encodings.clear()

    # -- the protocol ------------------------------------------------------------------------
    def propose(self, obs: Observation, action: Action, k: int, skip: int = 0) -> list[GoalProposal]:
        """k imagined key goals of `action`, best first; `skip`: those ranked after the first `skip` (a planner
        asking again for more, having drawn `skip`)."""
        return self.propose_many(obs, [action], k, skip)[action]

    def propose_many(self, obs: Observation, actions: list[Action], k: int,
                     skip: int = 0) -> dict[Action, list[GoalProposal]]:
        """`propose` for several options of one observation in one batched pass of the network (the
        observation encoded once); the same proposals as asking one by one with the same noise."""
        return self._imagined(obs, actions, k, self.images, skip)

    def imagine(self, obs: Observation, action: Action, k: int) -> list[GoalProposal]:
        """k imagined key goals of `action`, each with its imagined goal image (the scene as the network
        pictures it there: the arm at the goal, a held object carried), best imagined value first. The
        same poses and scores as `propose` with the same noise; images need the torch runtime, which is
        loaded here when the sampler runs the ONNX export."""
        return self._imagined(obs, [action], k, True)[action]

    def _image_runtime(self) -> Any:
        if getattr(self.runtime, "draws_images", True):
            return self.runtime
        if getattr(self, "_torch_runtime", None) is None:
            self._torch_runtime = torch_runtime(self.model)
        return self._torch_runtime

    def _imagined(self, obs: Observation, actions: list[Action], k: int,
                  images: bool, skip: int = 0) -> dict[Action, list[GoalProposal]]:
        asked = list(dict.fromkeys(actions))
        if self.prompts is not None:
            self._require_problem()
        actions = [a for a in asked if self.can_propose(a)]  # no goal imagined for an option never trained on
        if not actions:
            return {a: [] for a in asked}
        n_h = self.cfg.n_hypotheses
        variants = len(self.hooks.goal_variants(np.eye(4)))
        repeats = rows_per_option(skip + k, n_h, variants)
        labels = [self.hooks.key_label(a) for a in actions]
        if self.prompts is not None:
            labels = [self.prompts.role(label) for label in labels]
        rows = np.repeat([self.index[label] for label in labels], repeats)
        d = self.cfg.noise_dim
        noise = self.rng.random((len(rows), n_h, d), dtype=np.float32) if d else None
        prompts = None if self.prompts is None else np.repeat(self._prompts_of(actions), repeats, axis=0)
        extra = {} if prompts is None else {"prompts": prompts}
        if self.levels is not None:
            extra["levels"] = self.levels
        held = self.hooks.held_point
        if held is not None and self.cfg.camera_anchor:  # a place's target is not the block in the hand
            points = [held(a, obs) for a in actions]
            if any(p is not None for p in points):
                extra["exclude"] = np.repeat([NOWHERE if p is None else p for p in points], repeats, axis=0
                                             ).astype(np.float32)
        runtime = self._image_runtime() if images else self.runtime
        # the torch runtime's own encoding when it draws images for an ONNX sampler (not cached: imagining is rare)
        enc = self.encode(obs) if runtime is self.runtime else self._encode_with(runtime, obs)
        out = runtime.imagine(enc, rows, noise, images=images, **extra)
        decoded = decode_proposals(out, actions, repeats, n_h, self.hooks, self.decode_pose, skip, k)
        return {a: decoded.get(a, []) for a in asked}

    def prior(self, obs: Observation) -> dict[Action, float]:
        """p(a|h) over the options that can start after the observation's previous sub-action (the domain's
        `can_follow`: e.g. a held object is placed, not picked), renormalized; a prompted model scores each option
        of the problem from its role, prompt and relation to the goal."""
        if self.prompts is not None:
            scores = ({} if self._prior_inputs is None else  # no problem told yet, or one without options
                      prior_value.option_prior(self.runtime, self.encode(obs), self.actions, self._prior_inputs))
        else:
            scores = prior_value.label_prior(self.encode(obs).prior, self.actions, self.index, self.hooks.key_label)
        return prior_value.after_previous(scores, obs.prev_label, self.hooks.can_follow)

    def value(self, obs: Observation) -> float:
        """V(h): the predicted chance that the task succeeds from this observation (calibrated on held-out
        trials where the weights' config.json holds a `value_calibration`: python -m learned.calibrate)."""
        return prior_value.value(self.encode(obs), self.value_calibration)

    @property
    def value_calibration(self) -> dict | None:
        """The Platt scale of V(h) in the config.json beside the weights (None: uncalibrated)."""
        return self.run_config.get("value_calibration")
