"""The goal-prediction network's building blocks (learned.model.GoalPredictor puts them together): conv
blocks, the spatial soft-argmax, the encoder, the action's target locator, the transforms T_i, the object
yaw / height crops and the shared decoder. All sizes come from :class:`learned.config.ModelConfig`."""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from .config import ModelConfig

__all__ = ["ConvBlock", "SpatialSoftArgmax", "Encoder", "TargetLocator", "Transform", "ObjectYaw", "ObjectHeight",
           "Decoder", "mlp_head"]


def _norm(kind: str, channels: int) -> nn.Module:
    if kind == "group":
        groups = next(g for g in (8, 4, 2, 1) if channels % g == 0)
        return nn.GroupNorm(groups, channels)
    if kind == "batch":
        return nn.BatchNorm2d(channels)
    if kind == "instance":
        return nn.GroupNorm(channels, channels)
    return nn.Identity()


def _conv_dropout(cfg: ModelConfig) -> nn.Module:
    return nn.Dropout2d(cfg.dropout) if cfg.spatial_dropout else nn.Dropout(cfg.dropout)


class ConvBlock(nn.Sequential):
    """Conv (k x k, 'same' padding, stride 1 or 2) + norm + ReLU + dropout."""

    def __init__(self, cin: int, cout: int, cfg: ModelConfig, stride: int = 1, transpose: bool = False):
        k = cfg.kernel_size
        if transpose:  # exact 2x upsampling for odd k
            conv = nn.ConvTranspose2d(cin, cout, k, stride=2, padding=k // 2, output_padding=1,
                                      bias=cfg.norm == "none")
        else:
            conv = nn.Conv2d(cin, cout, k, stride=stride, padding=k // 2, bias=cfg.norm == "none")
        super().__init__(conv, _norm(cfg.norm, cout), nn.ReLU(inplace=True), _conv_dropout(cfg))


def _extra(cfg: ModelConfig) -> list[nn.Module]:
    return [ConvBlock(cfg.filters, cfg.filters, cfg) for _ in range(cfg.extra_convs)]


def _tile(x: Tensor, v: Tensor) -> Tensor:
    """Concatenate vector v (B,D) onto every pixel of x (B,C,H,W)."""
    return torch.cat([x, v[:, :, None, None].expand(-1, -1, x.shape[2], x.shape[3])], dim=1)


class SpatialSoftArgmax(nn.Module):
    """Per channel: softmax over pixels (learned temperature), expected (x, y) in [-1, 1].

    (B,C,H,W) -> (B, 2C), laid out [x_1, y_1, x_2, y_2, ...].
    """

    def __init__(self) -> None:
        super().__init__()
        self.log_temperature = nn.Parameter(torch.zeros(()))

    def logits(self, x: Tensor) -> Tensor:
        """The per-channel log-probabilities over pixels the expectation is taken under, (B,C,H*W)."""
        return torch.log_softmax(x.flatten(2) / self.log_temperature.exp(), dim=-1)

    def forward(self, x: Tensor) -> Tensor:
        b, c, hh, ww = x.shape
        p = torch.softmax(x.flatten(2) / self.log_temperature.exp(), dim=-1).view(b, c, hh, ww)
        ys = torch.linspace(-1.0, 1.0, hh, device=x.device, dtype=x.dtype)
        xs = torch.linspace(-1.0, 1.0, ww, device=x.device, dtype=x.dtype)
        ex = (p.sum(2) * xs).sum(-1)  # (B,C)
        ey = (p.sum(3) * ys).sum(-1)
        return torch.stack([ex, ey], dim=-1).flatten(1)

    def modes(self, x: Tensor, m: int, nms: int = 4, window: int = 3) -> tuple[Tensor, Tensor]:
        """The m strongest modes of one heatmap per row, x (B,1,H,W): each mode's own expected (x, y) over the
        (2 window + 1)^2 pixels around its peak, (B, m, 2), and the probability mass there, (B, m).

        The expectation over the whole map (forward) lands between two modes when the map has two (e.g. two
        blocks of similar colour) and is pulled toward a diffuse tail; at inference each mode is read apart.
        Peaks are local maxima over (2 nms + 1)^2 pixels; with fewer than m peaks the rest are other pixels."""
        b, _, hh, ww = x.shape
        p = torch.softmax(x.flatten(2) / self.log_temperature.exp(), dim=-1).view(b, hh, ww)
        peak = p == F.max_pool2d(p[:, None], 2 * nms + 1, 1, nms)[:, 0]
        top = torch.topk(torch.where(peak, p, p - 1.0).flatten(1), m, dim=-1).indices  # (B, m) flat pixel
        py, px = torch.div(top, ww, rounding_mode="floor"), top % ww
        iy = torch.arange(hh, device=x.device)[None, None, :]
        ix = torch.arange(ww, device=x.device)[None, None, :]
        in_y = ((iy - py[..., None]).abs() <= window).to(p.dtype)  # (B, m, H)
        in_x = ((ix - px[..., None]).abs() <= window).to(p.dtype)  # (B, m, W)
        local = p[:, None] * in_y[..., :, None] * in_x[..., None, :]  # (B, m, H, W)
        mass = local.sum((2, 3))
        local = local / mass.clamp_min(1e-12)[..., None, None]
        ys = torch.linspace(-1.0, 1.0, hh, device=x.device, dtype=x.dtype)
        xs = torch.linspace(-1.0, 1.0, ww, device=x.device, dtype=x.dtype)
        ex, ey = (local.sum(2) * xs).sum(-1), (local.sum(3) * ys).sum(-1)
        return torch.stack([ex, ey], dim=-1), mass


MASKED_LOGIT = 1e4  # subtracted from a masked pixel's heatmap logit: no mode, no mass there


class Encoder(nn.Module):
    """f_enc(image, ee, gripper, prev_label) -> h (B, h_dim) and skip maps [f_S/4, f_S/2, f_S]."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        f = cfg.filters
        self.conv_in = ConvBlock(3, f, cfg)
        self.state = nn.Sequential(nn.Linear(cfg.arm_dim + cfg.gripper_dim, cfg.state_dense), nn.ReLU(inplace=True))
        self.level_full = nn.Sequential(ConvBlock(f + cfg.state_dense, f, cfg), *_extra(cfg))         # S
        self.level_half = nn.Sequential(ConvBlock(f, f, cfg, stride=2), *_extra(cfg))                 # S/2
        self.down = ConvBlock(f, f, cfg, stride=2)                                              # S/4
        self.level_quarter = nn.Sequential(ConvBlock(f + cfg.num_labels, f, cfg), *_extra(cfg))       # S/4
        self.keypoint_conv = nn.Conv2d(f, cfg.keypoints, cfg.kernel_size, padding=cfg.kernel_size // 2)
        self.soft_argmax = SpatialSoftArgmax()

    def forward(self, image: Tensor, robot: Tensor, prev_onehot: Tensor) -> tuple[Tensor, list[Tensor]]:
        x = self.conv_in(image)
        f_full = self.level_full(_tile(x, self.state(robot)))
        f_half = self.level_half(f_full)
        f_quarter = self.level_quarter(_tile(self.down(f_half), prev_onehot))
        h = self.soft_argmax(self.keypoint_conv(f_quarter))
        return h, [f_quarter, f_half, f_full]


class TargetLocator(nn.Module):
    """Where the object of an action is: per-action weights turn the full-resolution features into
    K heatmaps (a bilinear selection, e.g. "the red block" for pick(red)); their spatial
    soft-argmax gives 2K coordinates for the transforms. The first heatmap can be supervised with
    the pixel of the action's reference object (``cfg.w_locate``; see :meth:`log_heatmap`)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.k, self.f = cfg.target_keypoints, cfg.filters
        self.weights = nn.Embedding(cfg.num_labels, self.k * self.f)
        self.bias = nn.Embedding(cfg.num_labels, self.k)
        nn.init.normal_(self.weights.weight, std=1.0 / math.sqrt(self.f))
        nn.init.zeros_(self.bias.weight)
        # a prompted model: the prompt (e.g. the object's colour) adds to the role's weights, a bilinear
        # match between what is asked for and each pixel's features
        self.prompt_weights = nn.Linear(cfg.prompt_dim, self.k * self.f, bias=False) if cfg.prompt_dim else None
        self.prompt_bias = nn.Linear(cfg.prompt_dim, self.k, bias=False) if cfg.prompt_dim else None
        self.soft_argmax = SpatialSoftArgmax()

    def heatmaps(self, f_full: Tensor, action: Tensor, prompt: Tensor | None = None) -> Tensor:
        """(B, K, H, W) for features (B, C, H, W), or (1, C, H, W) shared by B actions (one observation)."""
        w = self.weights(action.long())
        bias = self.bias(action.long())
        if self.prompt_weights is not None:
            if prompt is None:
                raise ValueError("this model is prompted: pass the actions' prompts")
            w, bias = w + self.prompt_weights(prompt), bias + self.prompt_bias(prompt)
        w = w.view(-1, self.k, self.f)
        if f_full.shape[0] == 1:  # one observation: one (B*K, C) x (C, H*W) product, no copies of the features
            _, c, hh, ww = f_full.shape
            heat = (w.reshape(-1, c) @ f_full.reshape(c, hh * ww)).view(-1, self.k, hh, ww)
        else:
            heat = torch.einsum("bchw,bkc->bkhw", f_full, w)
        return heat + bias[:, :, None, None]

    def forward(self, f_full: Tensor, action: Tensor, logp: bool = True,
                prompt: Tensor | None = None) -> tuple[Tensor, Tensor | None]:
        """(2K coordinates, log-probabilities over pixels of the first two heatmaps (B, min(K, 2), H*W); None
        with logp=False, as inference needs only the coordinates)."""
        heat = self.heatmaps(f_full, action, prompt)
        return self.soft_argmax(heat), (self.soft_argmax.logits(heat[:, :2]) if logp else None)

    def modes(self, f_full: Tensor, action: Tensor, m: int, prompt: Tensor | None = None,
              masked: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """The 2K coordinates once per mode of the first (the object's) heatmap, (B, m, 2K): that mode's own
        expectation in place of the first keypoint, the other keypoints as `forward` reads them; and each
        mode's probability mass (B, m). `masked` (B, H, W) bool: pixels the object cannot be at (e.g. the
        block in the hand, for a place's target), left out of its modes. Inference only: training reads the
        whole map (forward)."""
        heat = self.heatmaps(f_full, action, prompt)
        first = heat[:, :1] if masked is None else heat[:, :1] - MASKED_LOGIT * masked[:, None].to(heat.dtype)
        where, mass = self.soft_argmax.modes(first, m)
        rest = self.soft_argmax(heat)[:, None, 2:].expand(-1, m, -1)
        return torch.cat([where, rest], dim=-1), mass


class Transform(nn.Module):
    """T_i(h, z, a) -> h': Dense layers on [h, z, one-hot(a)] (and the action's target keypoints),
    output in h-space (residual by default)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        d_in = cfg.h_dim + cfg.noise_dim + cfg.num_labels + cfg.prompt_dim + cfg.target_dim
        layers: list[nn.Module] = []
        for i in range(cfg.transform_layers):
            layers += [nn.Linear(d_in if i == 0 else cfg.transform_dim, cfg.transform_dim),
                       nn.ReLU(inplace=True), nn.Dropout(cfg.dropout)]
        self.mlp = nn.Sequential(*layers)
        self.out = nn.Linear(cfg.transform_dim, cfg.h_dim)   # back to h-space, so V and the decoder consume it
        self.residual = cfg.residual_transform

    def forward(self, h: Tensor, z: Tensor | None, action_onehot: Tensor, target: Tensor | None = None) -> Tensor:
        parts = [h, action_onehot] if z is None else [h, z, action_onehot]
        if target is not None:
            parts.append(target)
        delta = self.out(self.mlp(torch.cat(parts, dim=-1)))
        return h + delta if self.residual else delta


class ObjectYaw(nn.Module):
    """The yaw of the action's object from a 9 x 9 pixel crop of the full-resolution features centred on
    where the locator found it: (cos, sin) of yaw_symmetry x yaw, which is continuous for a symmetric
    object (a cube's quarter turns are one value)."""

    CROP = 9

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        f = cfg.filters
        self.step = 2.0 / (cfg.image_size - 1)  # one pixel in the soft-argmax's [-1, 1] coordinates
        self.conv = nn.Sequential(nn.Conv2d(f, 16, 3, padding=1), nn.ReLU(inplace=True),
                                  nn.Conv2d(16, 16, 3, stride=2, padding=1), nn.ReLU(inplace=True))
        self.out = mlp_head(16 * 5 * 5, cfg.head_dim, 2)

    def crop(self, f_full: Tensor, where: Tensor) -> Tensor:
        """(B, C, 9, 9): the features around each pixel `where` (B, 2) (x, y in the soft-argmax's [-1, 1],
        pixel centres at -1 + 2 i / (S - 1)), bilinearly sampled; zeros outside the image."""
        return F.grid_sample(f_full.expand(where.shape[0], -1, -1, -1), self._grid(where), align_corners=True)

    def _grid(self, where: Tensor) -> Tensor:
        """(B, 9, 9, 2) sampling points of the crops around pixels where (B, 2)."""
        offs = (torch.arange(self.CROP, device=where.device, dtype=where.dtype) - self.CROP // 2) * self.step
        gy, gx = torch.meshgrid(offs, offs, indexing="ij")
        return torch.stack([gx, gy], dim=-1)[None] + where.detach()[:, None, None, :]

    def forward(self, f_full: Tensor, where: Tensor) -> Tensor:
        """(B, 2) for features (B or 1, C, S, S) and object pixels where (B, 2) (x, y in [-1, 1])."""
        return self.out(self.conv(self.crop(f_full, where)).flatten(1))

    def at_many(self, f_full: Tensor, where: Tensor) -> Tensor:
        """(B, M, outputs): the head at M pixels per image, where (B, M, 2), features (B, C, S, S); one crop of
        each image's features holds all M windows (stacked along the crop's height)."""
        b, m = where.shape[:2]
        grid = self._grid(where.reshape(b * m, 2)).view(b, m * self.CROP, self.CROP, 2)
        crops = F.grid_sample(f_full, grid, align_corners=True)                   # (B, C, M*9, 9)
        crops = crops.unflatten(2, (m, self.CROP)).permute(0, 2, 1, 3, 4)           # (B, M, C, 9, 9)
        return self.out(self.conv(crops.flatten(0, 1)).flatten(1)).view(b, m, -1)


class ObjectHeight(ObjectYaw):
    """The height of the object at a pixel (its centre's world z, m), from the same kind of crop as
    ObjectYaw: one pixel is a ray through the scene, and the height says where on it the object is."""

    def __init__(self, cfg: ModelConfig):
        super().__init__(cfg)
        self.out = mlp_head(16 * 5 * 5, cfg.head_dim, 1)


class _SkipFuse(nn.Module):
    """Conv block over concat([x, skip]) computed as conv_x(x) + conv_s(skip).

    Identical to one conv over the concatenation, but the skip half is evaluated once per sample
    and broadcast over the N hypotheses (x is (B*N,...), skip is (B,...)).
    """

    def __init__(self, cfg: ModelConfig, skip: bool):
        super().__init__()
        f, k = cfg.filters, cfg.kernel_size
        self.conv_x = nn.Conv2d(f, f, k, padding=k // 2, bias=cfg.norm == "none")
        self.conv_s = nn.Conv2d(f, f, k, padding=k // 2, bias=False) if skip else None
        self.post = nn.Sequential(_norm(cfg.norm, f), nn.ReLU(inplace=True), _conv_dropout(cfg))

    def forward(self, x: Tensor, skip: Tensor | None, n: int) -> Tensor:
        y = self.conv_x(x)
        if self.conv_s is not None:
            s = self.conv_s(skip)
            y = (y.unflatten(0, (-1, n)) + s.unsqueeze(1)).flatten(0, 1)
        return self.post(y)


class Decoder(nn.Module):
    """Shared f_dec(h') -> goal image (sigmoid), arm, gripper (sigmoid), next-label logits.

    Image path: Dense -> 4x4xF -> transposed convs up to S/4; fuse the encoder's S/4 skip, upsample,
    fuse the S/2 skip, upsample to S and fuse the S skip (U-Net; every skip is dropped when
    ``cfg.skips`` is False). "Fuse" = conv over concat([x, skip]) + norm + ReLU + dropout. With
    ``cfg.light_output`` the S stage is linear and 3 channels wide (see ``ModelConfig``); otherwise
    it is an F-channel conv block followed by a conv to RGB.
    """

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        f, k = cfg.filters, cfg.kernel_size
        self.filters, self.skips, self.light = f, cfg.skips, cfg.light_output
        self.dense = nn.Sequential(nn.Linear(cfg.h_dim, 16 * f), nn.ReLU(inplace=True), nn.Dropout(cfg.dropout))
        n_pre = int(math.log2(cfg.image_size // 16))  # 4x4 -> S/4
        self.pre = nn.Sequential(*[ConvBlock(f, f, cfg, transpose=True) for _ in range(n_pre)])
        n_fuse = 2 if self.light else 3                # at S/4, S/2 (and S)
        self.fuse = nn.ModuleList([_SkipFuse(cfg, cfg.skips) for _ in range(n_fuse)])
        self.extra = nn.ModuleList([nn.Sequential(*_extra(cfg)) for _ in range(n_fuse)])
        if self.light:
            self.up = nn.ModuleList([ConvBlock(f, f, cfg, transpose=True)])          # S/4 -> S/2
            self.to_rgb = nn.ConvTranspose2d(f, 3, k, stride=2, padding=k // 2, output_padding=1)  # -> S
            self.skip_rgb = nn.Conv2d(f, 3, k, padding=k // 2, bias=False) if cfg.skips else None
        else:
            self.up = nn.ModuleList([ConvBlock(f, f, cfg, transpose=True) for _ in range(2)])  # -> S/2 -> S
            self.to_rgb = nn.Conv2d(f, 3, k, padding=k // 2)
            self.skip_rgb = None
        d_target = cfg.target_dim if cfg.target_to_heads else 0
        self.trunk = nn.Sequential(nn.Linear(cfg.h_dim + d_target, cfg.head_dim), nn.ReLU(inplace=True))
        self.arm = nn.Linear(cfg.head_dim, cfg.arm_dim)
        self.arm_from_target = nn.Linear(d_target, cfg.arm_dim, bias=False) if d_target else None
        self.gripper = nn.Linear(cfg.head_dim, cfg.gripper_dim)
        self.label = nn.Linear(cfg.head_dim, cfg.num_labels)

    def forward(self, h_next: Tensor, skips: list[Tensor], target: Tensor | None = None) -> dict[str, Tensor]:
        return {"image": self.images(h_next, skips), **self.heads(h_next, target)}

    def images(self, h_next: Tensor, skips: list[Tensor]) -> Tensor:
        """The goal images (B,N,3,S,S) of h' (B,N,h_dim): the costly convolutional half of the decoder."""
        b, n, d = h_next.shape
        z = h_next.reshape(b * n, d)
        x = self.pre(self.dense(z).view(b * n, self.filters, 4, 4))
        for level, (fuse, extra) in enumerate(zip(self.fuse, self.extra)):
            x = extra(fuse(x, skips[level] if self.skips else None, n))
            if level < len(self.up):
                x = self.up[level](x)
        rgb = self.to_rgb(x)
        if self.skip_rgb is not None:
            rgb = (rgb.unflatten(0, (b, n)) + self.skip_rgb(skips[2]).unsqueeze(1)).flatten(0, 1)
        image = torch.sigmoid(rgb)
        return image.view(b, n, *image.shape[1:])

    def heads(self, h_next: Tensor, target: Tensor | None = None) -> dict[str, Tensor]:
        """Arm, gripper and next-label logits of h' (B,N,h_dim), without the image (cheap: dense layers)."""
        b, n, d = h_next.shape
        z = h_next.reshape(b * n, d)
        head_in, arm_extra = z, 0.0
        if self.arm_from_target is not None:
            if target is None:
                raise ValueError("this decoder reads the target keypoints: pass target")
            tgt = target[:, None, :].expand(b, n, -1).reshape(b * n, -1)
            head_in, arm_extra = torch.cat([z, tgt], dim=-1), self.arm_from_target(tgt)
        t = self.trunk(head_in)
        return {"arm": (self.arm(t) + arm_extra).view(b, n, -1),
                "gripper": torch.sigmoid(self.gripper(t)).view(b, n, -1),
                "label_logits": self.label(t).view(b, n, -1)}


def mlp_head(d_in: int, d_hidden: int, d_out: int) -> nn.Sequential:
    """A two-layer perceptron (Linear, ReLU, Linear): the network's small heads."""
    return nn.Sequential(nn.Linear(d_in, d_hidden), nn.ReLU(inplace=True), nn.Linear(d_hidden, d_out))
