"""Configuration of the goal-prediction network (Paxton et al., "Learning to Imagine Manipulation Goals").

Every knob the paper varied (number of hypotheses N_H, noise dimension, U-Net skips, dropout) is a
field of :class:`ModelConfig`, together with the layer sizes and the loss weights. Named presets:

* ``"paper"`` -- the paper's sizes (64 filters, 5x5 convs, 128-d keypoint state, Dense(128) transforms,
  Dense(64) robot state). Too slow for a 2-core CPU; kept for reference / GPU runs.
* ``"fast"`` -- the default: narrower (32 filters), 3x3 convs, no extra conv layers per level, so that
  ~20k samples train to useful accuracy in ~20 min on a 2-core CPU.
* ``"tiny"`` -- a few thousand parameters, for unit tests.

``get_config(name, **overrides)`` returns a preset with fields replaced; ``to_dict`` / ``from_dict``
round-trip through JSON (unknown keys are rejected so that a stale file fails loudly).
"""
from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any, Mapping

NORMS = ("group", "batch", "instance", "none")
# Inference reads this many modes of an object's heatmap apart, each its own hypotheses (TargetLocator.modes):
# the whole map's expectation, which training reads, can land between two blocks of similar colour.
LOCATE_MODES = 2
# A point far from any scene: the `exclude` of an inference row that leaves no pixel out (GoalPredictor.imagine).
NOWHERE = (0.0, 0.0, -1000.0)


@dataclass(frozen=True)
class ModelConfig:
    # ---- inputs ---------------------------------------------------------------------------------
    image_size: int = 64          # square RGB input/output; must be 16 * 2**k (encoder goes S -> S/2 -> S/4)
    arm_dim: int = 6              # ee pose: xyz and rpy/pi (the tool's pose: the same input for any arm)
    robot: str = "ur5"            # the arm the training images show (tamp.robot.ARMS; weights from before this
                                  # field were all trained on the UR5's data): a problem with another arm plans
                                  # with a note (learned.fallback.plan_sampler)
    gripper_dim: int = 1          # opening / the domain's gripper_max, in [0, 1]
    num_labels: int = 37          # size of the action-label vocabulary (prev label, action, next label)
    prompt_dim: int = 0           # > 0: labels are object-free roles ("pick:align") and each action comes with
                                  # a prompt vector naming its objects by appearance (stacking: the RGB of the
                                  # block and of its target), so any colour and any number of blocks can be
                                  # asked for; the prior then scores each concrete option (h, role, prompt,
                                  # option_goal_dim goal features) instead of one logit per label. 0: the
                                  # paper's fixed vocabulary of labels that name their objects
    goal_dim: int = 0             # > 0: V(h, goal) reads a fixed-size code of the task's goal (drawn goals)
    option_goal_dim: int = 0      # per-option goal features the prompted prior reads ("this pair is a goal pair")
    # ---- the knobs the paper varied ---------------------------------------------------------------
    target_keypoints: int = 8     # K action-selected keypoints: the action's embedding weights the
                                  # full-resolution features into K heatmaps whose soft-argmax tells the
                                  # transforms where the object of the action is (not in the paper: 0)
    target_to_heads: bool = True  # the target keypoints also feed the decoder's pose heads directly (a
                                  # linear path from "where the object is" to "where the tool goes")
    frame_fit: bool = True        # pose = F_a(tool pose, object position) + the network's residual, F_a a
                                  # per-label linear map least-squares fitted to the training frames before
                                  # training (learned.frames): "5 cm above the object" or "5 cm below the
                                  # tool" is then exact from the start and the network learns what varies
                                  # (grasp yaw, noise). Off: the heads predict absolute poses (the paper).
    object_anchor: bool = True    # a head reads the world position of the action's object off the target
                                  # keypoints (supervised, w_anchor); with frame_fit the fitted frame adds it
                                  # to the pose: "go to the object" is then an identity, not a pixel-to-metre
                                  # regression each head must learn (needs target_keypoints)
    object_yaw: bool = False      # a head reads the yaw of the action's object (modulo yaw_symmetry) off a crop
                                  # of the full-resolution features at its located pixel, as (cos, sin) of
                                  # yaw_symmetry x yaw (supervised, w_yaw); the transforms and pose heads read
                                  # it, so a grasp can turn with the block (needs target_keypoints)
    object_height: bool = False   # a head reads each object's height (its centre's z, m) off the same kind of crop,
                                  # and the anchor reads the action's object's position from its pixel and that
                                  # height (one pixel is a ray: the height says where on it); trained on every
                                  # seen object of a frame (w_height), not only on the action's, so raised
                                  # objects are seen often (needs object_anchor)
    height_unit: float = 0.05     # m: the height head reads z in this unit (about an object's height; training takes
                                  # the domain's LearnedHooks.height_unit unless --set gives one), so an object's
                                  # rise is a unit change in what the anchor's xy reads (in metres it was too small
                                  # a change for the anchor to learn from: it read every target at table height)
    camera_anchor: bool = False   # with object_height: the anchor is the camera ray through the object's pixel cut
                                  # at the height read there (learned.camera_ray: exact geometry, no learned head);
                                  # needs `camera`, which training sets from the dataset's camera
    camera: dict | None = None    # the CameraSpec fields of the camera the training images came from
    yaw_symmetry: int = 4         # the object's yaw symmetry: 4 for a cube (quarter turns look the same)
    arm_yaw_period: float = 0.0   # the period of the pose encoding's last dimension when it is a folded yaw
                                  # (0.5 for the stacking domain's yaw / pi folded by quarter turns; 0: not
                                  # periodic): its error is taken modulo the period, so a goal at the fold's
                                  # edge is not a 90 deg miss, and with object_yaw and frame_fit a label's fitted
                                  # frame may set the yaw to the object's (learned.frames)
    hypothesis_confidence: bool = True  # a head p(i | h, a) predicting which hypothesis the MHP loss picks
                                  # for this state and action (multiple-choice learning's scoring head), so
                                  # a planner can try the likely-right hypotheses first (not in the paper)
    n_hypotheses: int = 4         # N_H (paper: 1, 4, 8; used 4)
    noise_dim: int = 32           # z ~ U(0,1)^noise_dim concatenated to h before the transforms (0 or 32)
    skips: bool = True            # U-Net skips encoder -> image decoder at S/4, S/2, S
    dropout: float = 0.125        # paper: 0.125 - 0.25 best
    spatial_dropout: bool = True  # conv blocks drop whole channels (Dropout2d): ~6x cheaper on CPU than
                                  # the paper code's element-wise dropout (False); dense layers: element-wise
    # ---- sizes -----------------------------------------------------------------------------------
    filters: int = 32             # conv width F (paper 64)
    kernel_size: int = 3          # conv kernel (paper 5x5)
    extra_convs: int = 0          # additional stride-1 conv blocks per resolution level (encoder and decoder)
    h_dim: int = 64               # soft-argmax keypoint state: 2 * keypoint channels (paper 128 from 64 ch.)
    transform_dim: int = 64       # width of the transform MLP (paper Dense(128))
    transform_layers: int = 2     # dense layers in each transform T_i before the output Dense to h_dim
    state_dense: int = 32         # Dense on (ee, gripper) before tiling (paper 64)
    head_dim: int = 64            # hidden width of the arm/gripper/label/value/prior heads
    light_output: bool = True     # full-res decoder stage is linear: rgb = sigmoid(ConvT(x_S/2) + Conv(skip_S))
                                  # (no F-channel map per hypothesis at S: the CPU cost); False: paper-style
                                  # ConvT to F channels, fuse the S skip in a conv block, then conv to RGB
    norm: str = "group"           # normalisation in conv blocks: group | batch | instance | none
    residual_transform: bool = True  # h' = h + T_i(h, z, a): imagined states live in the encoder's h-space
    # ---- loss weights ----------------------------------------------------------------------------
    w_image: float = 0.7
    w_arm: float = 1.0
    w_gripper: float = 0.1
    w_label: float = 0.1
    w_min: float = 0.95           # (1 - lambda) * min_i c_i
    w_mean: float = 0.05          # lambda * mean_i c_i  (lambda = 0.05)
    w_value: float = 1.0          # BCE(V(h), success) on all samples
    w_prior: float = 1.0          # CE(p(a|h), action) on successful samples only
    w_locate: float = 1.0         # CE of the first target heatmap against the action's reference object's
                                  # pixel (target "ref_px"/"ref_valid", from the dataset's world states)
    w_anchor: float = 1.0         # L1 (m) of the object anchor against the reference object's centre ("ref_xyz")
    w_foot: float = 0.0           # CE of the second target heatmap against the pixel of the foot of the object's
                                  # column ("ref_foot_px": what it stands on at the bottom, the domain's column_foot): with
                                  # the first heatmap's pixel it tells the anchor how high the object stands
    w_height: float = 1.0         # with object_height: squared error (height units) of the height head and L1 (m) of
                                  # the anchor at every seen object's true pixel ("blocks_xyz")
    w_yaw: float = 1.0            # L1 of the object-yaw head's (cos, sin) against the reference object's ("ref_yaw")
    w_block_yaw: float = 0.0      # the same L1 for every seen object of the frame, cropped at its true
                                  # pixel ("blocks_px"): the head must read yaw off the image, for objects the
                                  # gripper is not already aligned with
    w_image_change: float = 0.0   # an extra per-hypothesis MAE over the pixels that change from start to goal
                                  # (the arm, the carried object): without it the U-Net skips copy the input,
                                  # which is right on all but those few pixels
    w_confidence: float = 0.1     # CE of the confidence head against the MHP winner
    w_latent: float = 0.0         # optional per-hypothesis MAE(h'_i, enc(goal)) when target has "h_goal"
    hue_augment: float = 0.0      # training only: the share of samples whose images and prompts are turned
                                  # alike by a random hue rotation (learned.augment), so the prompt match
                                  # reads colours it never saw (a prompted model; 0: off)

    def __post_init__(self) -> None:
        s = self.image_size
        if s < 16 or s % 16 or (s // 16) & (s // 16 - 1):
            raise ValueError(f"image_size must be 16 * 2**k, got {s}")
        if self.h_dim % 2:
            raise ValueError(f"h_dim must be even (2 coords per keypoint channel), got {self.h_dim}")
        if self.n_hypotheses < 1:
            raise ValueError("n_hypotheses must be >= 1")
        if self.noise_dim < 0 or self.extra_convs < 0 or self.transform_layers < 1:
            raise ValueError("noise_dim, extra_convs must be >= 0 and transform_layers >= 1")
        if self.kernel_size < 1 or self.kernel_size % 2 == 0:
            raise ValueError(f"kernel_size must be odd, got {self.kernel_size}")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"dropout must be in [0, 1), got {self.dropout}")
        if self.norm not in NORMS:
            raise ValueError(f"norm must be one of {NORMS}, got {self.norm!r}")
        if self.num_labels < 1:
            raise ValueError("num_labels must be >= 1")
        if min(self.prompt_dim, self.goal_dim, self.option_goal_dim) < 0:
            raise ValueError("prompt_dim, goal_dim and option_goal_dim must be >= 0")
        if self.option_goal_dim and not self.prompt_dim:
            raise ValueError("option_goal_dim needs prompt_dim > 0 (the prompted prior reads it)")
        if (self.object_anchor or self.target_to_heads or self.object_yaw) and not self.target_keypoints:
            raise ValueError("object_anchor, object_yaw and target_to_heads need target_keypoints > 0")
        if self.object_height and not self.object_anchor:
            raise ValueError("object_height needs object_anchor (the anchor reads the height)")
        if self.camera_anchor and not self.object_height:
            raise ValueError("camera_anchor needs object_height (the ray is cut at the height read)")
        if self.height_unit <= 0:
            raise ValueError("height_unit must be > 0")
        if self.yaw_symmetry < 1:
            raise ValueError("yaw_symmetry must be >= 1")
        if self.arm_yaw_period < 0:
            raise ValueError("arm_yaw_period must be >= 0")

    @property
    def target_dim(self) -> int:
        """What the transforms (and, with target_to_heads, the pose heads) read of the action's object:
        its 2K target coordinates, and the object-yaw head's (cos, sin) when there is one."""
        return 2 * self.target_keypoints + (2 if self.object_yaw else 0)

    @property
    def keypoints(self) -> int:
        """Channels fed to the spatial soft-argmax (h = their x, y expectations)."""
        return self.h_dim // 2

    def replace(self, **overrides: Any) -> "ModelConfig":
        return dataclasses.replace(self, **overrides)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ModelConfig":
        """The config of a saved dict, which must name every field but those of FILLED_IN: a checkpoint
        written by an older version of the network fails here, naming what it lacks (retrain it with
        today's code)."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown ModelConfig fields: {sorted(unknown)}")
        d = {**FILLED_IN, **d}
        missing = sorted(known - set(d))
        if missing:
            raise ValueError(f"the model config lacks the field(s) {', '.join(missing)}: written by an older "
                             "version of the network; retrain it with today's code")
        return cls(**dict(d))

    def to_json(self, **kw: Any) -> str:
        return json.dumps(self.to_dict(), **kw)

    @classmethod
    def from_json(cls, s: str) -> "ModelConfig":
        return cls.from_dict(json.loads(s))


# Fields added after checkpoints were shipped, with the value that does what a checkpoint saved without
# them did (the feature off): such a checkpoint loads unchanged.
FILLED_IN: dict[str, Any] = {"arm_yaw_period": 0.0, "w_block_yaw": 0.0, "w_foot": 0.0, "object_height": False,
                             "w_height": 0.0, "height_unit": 0.05,
                             "camera_anchor": False, "camera": None, "hue_augment": 0.0,
                             "robot": "ur5"}  # every model from before the field saw the UR5

PRESETS: dict[str, ModelConfig] = {
    # The paper's sizes: 5x5 convs with 64 filters, an extra stride-1 conv per level, 64 keypoint
    # channels -> 128-d h, Dense(128) transforms, robot state through Dense(64).
    "paper": ModelConfig(filters=64, kernel_size=5, extra_convs=1, h_dim=128, transform_dim=128,
                         state_dense=64, head_dim=128, spatial_dropout=False, light_output=False,
                         target_keypoints=0, target_to_heads=False, w_locate=0.0,
                         object_anchor=False, w_anchor=0.0, hypothesis_confidence=False, w_confidence=0.0,
                         frame_fit=False),
    # Default: 2-core-CPU-sized (see module docstring); the class defaults are this preset.
    "fast": ModelConfig(),
    # Unit tests.
    "tiny": ModelConfig(filters=8, kernel_size=3, h_dim=16, transform_dim=32, transform_layers=1,
                        state_dense=8, head_dim=32, num_labels=5, noise_dim=4),
}

DEFAULT_PRESET = "fast"


def get_config(name: str = DEFAULT_PRESET, **overrides: Any) -> ModelConfig:
    """A named preset with fields overridden, e.g. ``get_config("fast", n_hypotheses=8, skips=False)``."""
    try:
        base = PRESETS[name]
    except KeyError:
        raise KeyError(f"unknown preset {name!r}; choose from {sorted(PRESETS)}") from None
    return dataclasses.replace(base, **overrides)
