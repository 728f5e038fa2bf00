"""MotionFlow: motiongen's own action-to-motion generator, a few-step flow-matching transformer.

A motion of T frames of J joints (root-offset positions, normalised per coordinate) is cut into
tokens of `patch` frames (the time-downsampled representation: 60 frames -> 15 tokens), and a
small transformer with adaptive layer norm (DiT, Peebles & Xie 2023) maps a noisy motion to the
clean one:

    x_t = t * x + (1 - t) * eps,   eps ~ N(0, I),   t ~ U(0, 1)        (rectified flow / flow matching)
    x^  = f(x_t, t, action, known frames)                              (predicts the clean sample, as MDM)
    loss = |x^ - x|^2 + velocity_weight * |diff(x^) - diff(x)|^2     (on the clip's own frames only)
           + accel_weight * |diff2(x^) - diff2(x)|^2

Sampling integrates the flow from noise (t = 0) to data (t = 1) in `steps` Euler steps, the
velocity read off the predicted clean sample, v = (x^ - x_t) / (1 - t); the last step returns x^.
Everything is batched: a call is `steps` transformer passes per window, never a loop over frames.

- **No seams between tokens (`overlap: true`).** With tokens that each read and write only their
  own `patch` frames, motion is smooth inside a token and jumps between two (docs/experiments.md,
  MotionFlow item 3). With `overlap`, each token reads 2 * `patch` frames (a strided convolution
  in) and writes 2 * `patch` (a transposed convolution out), half shared with each neighbour, so
  every frame is the sum of two tokens' outputs; `accel_weight` adds the loss on the second
  difference beside the velocity one.
- **Padding is masked, not learned.** A clip shorter than the window is one window of its own
  length: the tokens past it are left out of attention and its padded frames out of the loss, so
  the model never sees a motion stop because its clip ended (`data.pad_mask: true`).
- **Known frames (inpainting).** Each frame's input carries, beside x_t, the frame's clean value
  where it is known and a flag; in training a share `prefix_prob` of windows know their first
  1..`max_prefix` frames. Sampling uses it for `initial_pose` and for long motion.
- **Any length.** Up to the window, one call; beyond it, window after window, each knowing the
  last `context` frames of the motion so far (root-offset to their first frame, as a training
  window is), so frame 1,200 is made the way frame 60 is. With `blend` N, each window's new
  frames are eased onto the known ones over N frames (`ease_onto`): the network alone leaves a
  step at the first new frame. With `floor` "motion", the known frames are offset horizontally
  only: a training window starts standing at its clip's start, so the model puts the floor at a
  standing person's feet, and a seated tail offset to its own root height is lowered onto it in
  every window (a motion that sinks through the ground; docs/experiments.md, MotionFlow item 13).
- **Few steps that work (`shortcut: true`).** Plain flow matching needs many steps: at 2 Euler
  steps its sample is near the class's mean motion. A shortcut model (Frans et al., ICLR 2025)
  is also told its step size d = 1/2^k and trained so that one step of size d lands where two
  steps of d/2 of its own would (a target computed without gradients, for a share
  `shortcut_share` of each batch); the finest step (k = `shortcut_levels`) is trained by plain
  flow matching. Sampling with `steps` S uses step size 1/S: 1 or 2 steps are one network's
  calls, with no teacher needed.
- **One guidance-free step, distilled (`teacher`).** A student started from a trained model's
  weights (`train.init_from`) learns to land in ONE step, without guidance, where the frozen
  teacher's `teacher_steps` guided steps land from the same noise and the same known frames
  (guidance distillation, Meng et al., CVPR 2023; in one step, as MotionLCM's consistency
  distillation of MLD). A sample is then one network pass instead of 2 * `steps`. With
  `own_tails`, some windows' known frames are the student's own output, as a long motion's
  later windows are (with `own_tails_depth` D, the tail of up to D windows chained as sampling
  chains them, so that the drift of a long motion's later windows is seen in training too).
- **Adversarial distillation (`adv_weight`).** A student that only regresses onto its teacher
  lands at best where the teacher does. With `adv_weight`, a small action-conditioned
  discriminator (`MotionCritic`: 1-D convolutions over time with spectral norm, a projection of
  the action, Miyato & Koyama 2018) learns to tell real training windows from the student's, and
  the student is also trained to fool it (hinge loss), as ADD (Sauer et al. 2023) and DMD2 (Yin
  et al. 2024) do for images: the distillation keeps the student near the teacher's map, the
  discriminator pulls it toward the data. The model is then trained by `AdversarialStep`.
- **Sub-actions (`subactions`).** Where the data labels finer classes inside its actions
  (HumanAct12's 34 sub-classes), the model can be conditioned on those: sampling an action draws
  one of its sub-actions in proportion to its training clips (`sub_prior`), so guidance points at
  one movement, not at the mean of an action's several (docs/experiments.md, MotionFlow item 27).
- **Mirroring that does not leak (`mirror_flag`).** With `data.mirror`, half the training windows
  are mirrored left-right, twice the data for a small set, but a mirrored throw is thrown with the
  other hand. With `mirror_flag` the network is told which windows were mirrored (an embedding
  added to the condition, zero at first), and every sample is made as not mirrored: the
  augmentation conditioning of Karras et al. (EDM, 2022), so the augmentation teaches the motion
  without moving the samples' distribution (docs/experiments.md, MotionFlow item 29).
- **Classifier-free guidance** (Ho & Salimans 2022; MDM): the action is dropped from a share
  `cond_drop` of training windows; `guidance` w > 1 samples x^_u + w (x^_c - x^_u) (twice the work).
- **Where clips end** (`ends`): "full" moves for every frame asked for; "data" draws each motion's
  own length from its action's training clips (counted in `length_counts` as training runs),
  generates that many frames and holds the last pose for the rest, as PROTOCOL §2 pads a real
  clip shorter than the window. Only for motions no longer than the window (and actions the
  model was trained on).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import torch
import torch.nn.functional as F
from torch import nn

from motiongen.errors import MotionGenError
from motiongen.models.base import MotionGenerator, SampleOption
from motiongen.models.flow_net import Block, MotionCritic, overlap_add, overlap_embed, timestep_features
from motiongen.models.layers import check_nonnegative
from motiongen.models.registry import register_model
from motiongen.skeleton import Skeleton


@dataclass
class FlowConfig:
    name: str = "flow"
    patch: int = 4  # frames per token
    width: int = 256
    layers: int = 4
    heads: int = 4
    ffn: int = 2  # the feed-forward layer's width, times `width`
    window: int | None = None  # frames per call; None: the training data's length
    velocity_weight: float = 1.0
    accel_weight: float = 0.0  # the same on the second difference (acceleration), which a seam shows in
    overlap: bool = False  # tokens read and write 2*patch frames, half shared with each neighbour: no seams
    cond_drop: float = 0.1  # share of windows trained without their action (for guidance)
    subactions: bool = False  # condition on the data's sub-actions (HumanAct12's 34), drawn by their clips at sampling
    mirror_flag: bool = False  # told whether a training window was mirrored (data.mirror); samples are not
    prefix_prob: float = 0.5  # share of windows trained knowing their first frames
    max_prefix: int = 30
    shortcut: bool = False  # train step sizes 1/2^k too (shortcut models), so 1-2 steps sample well
    shortcut_share: float = 0.25  # share of each batch given self-consistency targets
    shortcut_levels: int = 7  # the finest step is 1/2^levels: plain flow matching
    # distillation: train one guidance-free step to land where this flow checkpoint's guided steps do
    teacher: str | None = None  # a flow checkpoint (shipped name or folder); start the student from it (init_from)
    teacher_steps: int = 4
    teacher_guidance: float = 2.0
    teacher_root_guidance: float | None = None  # the teacher's guidance of the root's path; None: teacher_guidance
    teacher_guide: str = ""  # the teacher's `guide` (a weaker flow model; "": its unconditional prediction)
    teacher_guide_condition: Literal["action", "none"] = "action"  # the teacher's `guide_condition`
    own_tails: float = 0.0  # share of the known-prefix windows whose known frames are the student's own output
    own_tails_depth: int = 1  # the own tail is that of the d-th of d chained windows, d drawn from 1..this per batch
    # adversarial distillation (ADD, Sauer et al. 2023): the student's one step is also judged by a
    # discriminator of real windows, so it can move past its teacher toward the data
    adv_weight: float = 0.0  # times the student's hinge loss against the discriminator (0: off)
    disc_width: int = 128  # the discriminator's channels
    adv_warmup: int = 0  # the first this many steps train the critic only: the student's term waits for it
    # sampling defaults (sample, evaluate, the API); training ignores them
    steps: int = 4
    guidance: float = 1.0
    root_guidance: float | None = None  # guidance of the root's path (all joints moved with it); None: guidance's
    guidance_from: float = 0.0  # steps at flow times below this are unguided (guidance in an interval)
    guidance_rescale: float = 0.0  # the guided prediction's spread moved this far back to the conditional one's
    guide: str = ""  # a weaker flow model (shipped name or folder) that guidance moves away from; "": unconditional
    guide_condition: Literal["action", "none"] = "action"  # what the guide is told: the action (autoguidance) or none
    context: int = 20  # frames of the motion so far that each later window knows
    blend: int = 0  # frames over which a window's first new frame is eased onto the known ones (0: off)
    floor: Literal["window", "motion"] = "window"  # later windows' known frames offset to their own root's
    # height ("window"), or horizontally only so that every window keeps the motion's first floor ("motion")
    ends: Literal["full", "data"] = "full"
    temperature: float = 1.0  # the starting noise's scale: below 1 trades spread for typical motion


# Sampling runs the network over at most this many motions at a time: a call's activations then stay
# in the CPU's caches, and the element-wise work (GELU, norms, copies) runs faster than over a batch
# of 1024 at once. The motions are the same, bit for bit (each is computed on its own rows);
# `bench/flow_speed.py` measures it (docs/results.md, MotionFlow's speed).
SAMPLE_CHUNK = 128


def _check_steps(v: int, name: str) -> None:
    if not 1 <= v <= 1000:
        raise MotionGenError(f"{name} must be in 1..1000, not {v}")


def _check_guidance(v: float, name: str) -> None:
    if not (math.isfinite(v) and 0 <= v <= 20):
        raise MotionGenError(f"{name} must be a number in 0..20, not {v}")


def _guided(guidance: float, root_guidance: float | None) -> bool:
    """Whether sampling needs the unconditional prediction too: a guidance scale other than 1."""
    return guidance != 1 or root_guidance not in (None, 1)


def _check_unit(v: float, name: str) -> None:
    if not (math.isfinite(v) and 0 <= v <= 1):
        raise MotionGenError(f"{name} must be a number in 0..1, not {v}")


def _check_guide_condition(v: str, name: str) -> None:
    if v not in ("action", "none"):
        raise MotionGenError(f"{name} must be 'action' or 'none', not {v!r}")


def _check_blend(v: int, name: str) -> None:
    if not 0 <= v <= 1000:
        raise MotionGenError(f"{name} must be in 0..1000, not {v}")


def _check_floor(v: str, name: str) -> None:
    if v not in ("window", "motion"):
        raise MotionGenError(f"{name} must be 'window' or 'motion', not {v!r}")


def _check_ends(v: str, name: str) -> None:
    if v not in ("full", "data"):
        raise MotionGenError(f"{name} must be 'full' or 'data', not {v!r}")


def draw_index(counts: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """Per row of counts (B, K), the index that u (B,) uniform in [0, 1) draws in proportion to them (the
    inverse of their cumulative share)."""
    cdf = counts.cumsum(1) / counts.sum(1, keepdim=True).clamp(min=1)
    return (cdf < u[:, None]).sum(1).clamp(max=counts.shape[1] - 1)


def ease_onto(known: torch.Tensor, new: torch.Tensor, frames: int) -> torch.Tensor:
    """New frames (B, T, J, 3) moved so that they continue the known ones (B, n, J, 3): an offset
    that starts at what puts the first new frame at the last known one plus its velocity, with
    the slope that keeps that velocity for a frame, and fades out over `frames` frames (a cubic
    Hermite curve, zero value and slope at its end), so position and velocity both continue
    (the idea of inertialization, Bollo 2016). The network alone leaves a step of about 6 cm per
    joint at the first new frame (`docs/experiments.md`, MotionFlow item 10)."""
    if new.shape[1] < 2 or known.shape[1] < 1:
        return new
    last, step = known[:, -1], new[:, 1] - new[:, 0]
    velocity = last - known[:, -2] if known.shape[1] > 1 else step
    offset, slope = last + velocity - new[:, 0], velocity - step
    u = torch.arange(new.shape[1], device=new.device, dtype=new.dtype).clamp(max=frames) / frames
    h0, h1 = (2 * u - 3) * u * u + 1, ((u - 2) * u + 1) * u * frames  # value and slope bases
    return new + offset[:, None] * h0[None, :, None, None] + slope[:, None] * h1[None, :, None, None]


@register_model("flow")
class MotionFlow(MotionGenerator):
    config_class = FlowConfig
    train_step = "supervised"
    supports_action_weights = True
    sample_options = (
        SampleOption("steps", int, "flow: Euler steps per window (default: the model's own)", _check_steps),
        SampleOption("guidance", float, "flow: classifier-free guidance scale, 1 = none", _check_guidance),
        SampleOption(
            "root_guidance",
            float,
            "flow: guidance scale of the root's path alone (default: --guidance's)",
            _check_guidance,
        ),  # fmt: skip
        SampleOption(
            "guidance_from",
            float,
            "flow: flow time (0..1) from which steps are guided; earlier ones are not",
            _check_unit,
        ),  # fmt: skip
        SampleOption(
            "guidance_rescale",
            float,
            "flow: 0..1, how far the guided prediction's spread is moved back to the conditional one's (CFG rescale)",
            _check_unit,
        ),  # fmt: skip
        SampleOption(
            "guide",
            str,
            "flow: a weaker flow model (shipped name or folder) whose prediction guidance moves away from, in place "
            "of the unconditional one (autoguidance)",
        ),  # fmt: skip
        SampleOption(
            "guide_condition",
            str,
            "flow: what --guide is told: 'action' (autoguidance) or 'none' (its unconditional prediction)",
            _check_guide_condition,
        ),  # fmt: skip
        SampleOption(
            "context", int, "flow: frames each later window of a long motion knows", lambda v, n: _check_steps(v, n)
        ),  # fmt: skip
        SampleOption(
            "blend", int, "flow: frames over which new frames are eased onto known ones (0: off)", _check_blend
        ),  # fmt: skip
        SampleOption(
            "floor",
            str,
            "flow: 'window' (each later window's known frames offset to their first root, height too) or "
            "'motion' (horizontally only: every window keeps the motion's first floor)",
            _check_floor,
        ),  # fmt: skip
        SampleOption(
            "ends",
            str,
            "flow: 'full' (moves to the last frame) or 'data' (own lengths as the "
            "training clips', the rest held as the protocol pads)",
            _check_ends,
        ),  # fmt: skip
        SampleOption(
            "temperature", float, "flow: scale of the starting noise (below 1: less spread)", check_nonnegative
        ),  # fmt: skip
    )

    @classmethod
    def from_config(cls, cfg: FlowConfig, facts: dict) -> MotionFlow:
        return cls(cfg, facts["num_joints"], facts["num_classes"], Skeleton.from_dict(facts["skeleton"]),
                   int(cfg.window or facts["length"]), facts.get("subactions") if cfg.subactions else None)  # fmt: skip

    def __init__(self, cfg: FlowConfig, num_joints: int, num_classes: int, skeleton: Skeleton, window: int,
                 subactions: list[dict] | None = None):  # fmt: skip
        super().__init__()
        if cfg.width % cfg.heads or cfg.patch < 1 or window < cfg.patch:
            raise MotionGenError(f"model: width {cfg.width} must divide by heads {cfg.heads}, and the window "
                                 f"({window} frames) hold a patch ({cfg.patch})")  # fmt: skip
        if not 0 <= cfg.max_prefix < window:
            raise MotionGenError(f"model.max_prefix must be in 0..{window - 1}, not {cfg.max_prefix}")
        if not 1 <= cfg.own_tails_depth <= 16:
            raise MotionGenError(f"model.own_tails_depth must be in 1..16, not {cfg.own_tails_depth}")
        if cfg.adv_weight and not cfg.teacher:
            raise MotionGenError("model.adv_weight is a term of distillation: it needs model.teacher")
        if cfg.subactions and not subactions:
            raise MotionGenError("model.subactions: this data has no sub-action labels (HumanAct12's have)")
        _check_guide_condition(cfg.teacher_guide_condition, "model.teacher_guide_condition")
        if cfg.subactions and cfg.adv_weight:
            raise MotionGenError("model.adv_weight: the discriminator knows actions, not model.subactions")
        self.config, self.num_joints, self.num_classes = cfg, num_joints, num_classes
        self.window, self.root = window, skeleton.root
        self.register_buffer("up", torch.tensor(skeleton.up, dtype=torch.float32), persistent=False)
        D, P, W = num_joints * 3, cfg.patch, cfg.width
        self.pose_dim, self.tokens = D, -(-window // P)
        self.register_buffer("mean", torch.zeros(D))  # per coordinate, set from the first training batch
        self.register_buffer("std", torch.ones(D))
        self.register_buffer("stats_ready", torch.tensor(False))
        self.register_buffer("length_counts", torch.zeros(num_classes, window))  # clips' own lengths (ends="data")
        if cfg.overlap:  # a frame is read by, and written as the sum of, the two tokens that cover it
            self.embed = nn.Conv1d(2 * D + 1, W, 2 * P, stride=P)
            self.out_conv = nn.ConvTranspose1d(W, D, 2 * P, stride=P)
        else:
            self.embed = nn.Linear(P * (2 * D + 1), W)
        self.pos = nn.Parameter(0.02 * torch.randn(self.tokens, W))
        # what a motion is conditioned on: its action, or with `subactions` its sub-action, which sampling
        # draws for the action asked for in proportion to the sub-actions' training clips (`sub_prior`)
        self.num_labels = len(subactions) if cfg.subactions else num_classes
        if cfg.subactions:  # each action's clips per sub-action; from the data's facts, so not saved twice
            prior = torch.zeros(num_classes, self.num_labels)
            for i, sub in enumerate(subactions):
                prior[int(sub["action"]), i] = float(sub["clips"])
            self.register_buffer("sub_prior", prior, persistent=False)
        self.action = nn.Embedding(self.num_labels + 1, W)  # the last row: no action (guidance)
        self.time = nn.Sequential(nn.Linear(W, W), nn.SiLU(), nn.Linear(W, W))
        if cfg.shortcut:  # the step size's level k (d = 1/2^k); zero at first, so level K is plain flow
            self.step_size = nn.Embedding(cfg.shortcut_levels + 1, W)
            nn.init.zeros_(self.step_size.weight)
        if cfg.mirror_flag:  # whether the window was mirrored (0: not, as every sample); zero at first
            self.mirrored = nn.Embedding(2, W)
            nn.init.zeros_(self.mirrored.weight)
        self.blocks = nn.ModuleList(Block(W, cfg.heads, cfg.ffn) for _ in range(cfg.layers))
        self.out_norm = nn.LayerNorm(W, elementwise_affine=False)
        self.out_ada = nn.Linear(W, 2 * W)
        if not cfg.overlap:
            self.out = nn.Linear(W, P * D)
        for m in (self.out_ada, self.out_conv if cfg.overlap else self.out):  # the output starts at zero
            nn.init.zeros_(m.weight)
            nn.init.zeros_(m.bias)
        if cfg.adv_weight:  # trained by AdversarialStep: the student is the generator
            self.critic = MotionCritic(D, num_classes, cfg.disc_width)
            self.train_step = "adversarial"

    # ---- the network -----------------------------------------------------------------------------
    def denoise(self, xt, t, cond, known, known_mask, frames=None, level=None, mirrored=None):
        """Clean motion (B, T, D) from noisy xt (B, T, D) at times t (B,), conditions (B, W) (action
        embeddings), known frames (B, T, D) where known_mask (B, T) is True; `frames` (B,) own lengths;
        `level` (B,) the step size's k (shortcut models; None: the finest); `mirrored` (B,) 0/1 with
        `mirror_flag` (None: not mirrored, as every sample)."""
        B, T, D = xt.shape
        P = self.config.patch
        N = -(-T // P)
        m = known_mask[..., None].to(xt.dtype)
        inp = torch.cat([torch.where(known_mask[..., None], known, xt), known * m, m], -1)
        if frames is not None:  # frames past a motion's own length carry nothing (a token may overlap them)
            inp = inp * (torch.arange(T, device=xt.device)[None] < frames[:, None])[..., None].to(inp.dtype)
        if self.config.overlap:  # half a patch of zeros at each end, so N windows of 2P frames at stride P
            inp = F.pad(inp, (0, 0, P // 2, N * P - T + P - P // 2))
            h = overlap_embed(inp, self.embed, P) + self.pos[:N]
        else:
            if N * P != T:
                inp = F.pad(inp, (0, 0, 0, N * P - T))
            h = self.embed(inp.reshape(B, N, -1)) + self.pos[:N]
        c = cond + self.time(timestep_features(t, h.shape[-1]))
        if self.config.shortcut:
            if level is None:
                level = torch.full((B,), self.config.shortcut_levels, dtype=torch.long, device=xt.device)
            c = c + self.step_size(level)
        if self.config.mirror_flag:
            c = c + (self.mirrored.weight[0] if mirrored is None else self.mirrored(mirrored))
        mask = None
        if frames is not None and bool((frames < T).any()):
            tokens = -(-frames // P)
            mask = (torch.arange(N, device=xt.device)[None] < tokens[:, None])[:, None, None]  # (B, 1, 1, N)
        for block in self.blocks:
            h = block(h, c, mask)
        shift, scale = self.out_ada(c)[:, None].chunk(2, -1)
        h = torch.addcmul(shift, self.out_norm(h), 1 + scale)
        if self.config.overlap:  # (N + 1) P frames, the half patch at each end cut off
            y = overlap_add(h, self.out_conv, P)[:, P // 2 : P // 2 + T]
        else:
            y = self.out(h).reshape(B, N * P, D)[:, :T]
        return torch.where(known_mask[..., None], known, y)

    def _cond(self, action: torch.Tensor, weights: torch.Tensor | None = None, u: torch.Tensor | None = None):
        """Conditions (B, W) for actions (B,), or for a blend of actions (weights (B, C)); with
        `subactions`, a sub-action drawn by u (B,) uniform for each action (a blend: their prior's mean)."""
        table = self.action.weight[: self.num_labels]
        if self.config.subactions:
            if weights is None:
                if u is None:
                    raise MotionGenError("flow: a model of sub-actions needs noise['sub'] (make_noise draws it)")
                return self.action(draw_index(self.sub_prior[action], u))
            share = self.sub_prior / self.sub_prior.sum(1, keepdim=True).clamp(min=1)
            return weights.to(table.dtype) @ (share.to(table.dtype) @ table)
        if weights is not None:
            return weights.to(table.dtype) @ table
        return self.action(action)

    def normalize(self, motion: torch.Tensor) -> torch.Tensor:
        return (motion.flatten(-2) - self.mean) / self.std

    def denormalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x * self.std + self.mean).unflatten(-1, (self.num_joints, 3))

    # ---- training --------------------------------------------------------------------------------
    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Loss terms for motion (B, T, J, 3) root-offset, action (B,), optional mask (B, T) of real frames."""
        x, action, own, frames, t, xt, known_mask = self._training_window(batch)
        if self.config.teacher:
            return self._distill_loss(x, action, known_mask, frames, own)
        mirrored = None
        if self.config.mirror_flag:
            if "mirrored" not in batch:
                raise MotionGenError("model.mirror_flag: the training batches are not mirrored (set data.mirror: true)")
            mirrored = batch["mirrored"]
        return self._flow_loss(x, action, own, frames, t, xt, known_mask, mirrored)

    def _training_window(self, batch):
        """The batch normalised, with its draws (flow time, noisy window, known prefix), in the recipes' order."""
        cfg = self.config
        motion, action = batch["motion"], batch["action"]
        B, T = motion.shape[:2]
        if T > self.window:
            raise MotionGenError(f"training windows of {T} frames exceed the model's window ({self.window})")
        own = batch.get("mask", torch.ones(B, T, dtype=torch.bool, device=motion.device))
        frames = own.sum(1).clamp(min=1)
        if not bool(self.stats_ready):  # data-dependent initialisation (as ActNorm): the first batch's own frames
            flat = motion.flatten(-2)[own]
            self.mean.copy_(flat.mean(0))
            self.std.copy_(flat.std(0).clamp(min=1e-3))
            self.stats_ready.fill_(True)
        with torch.no_grad():
            self.length_counts.index_put_((action, frames - 1), torch.ones(B, device=motion.device), accumulate=True)
        if cfg.subactions:  # the label trained on (and distilled) is the sub-action
            if "subaction" not in batch:
                raise MotionGenError("model.subactions: the training batches carry no sub-action labels")
            action = batch["subaction"]
        x = self.normalize(motion)
        # drawn first, distillation or not, so the recipes' random streams stay as they were trained
        t = torch.rand(B, device=x.device)
        xt = t[:, None, None] * x + (1 - t[:, None, None]) * torch.randn_like(x)
        k = (
            torch.randint(1, cfg.max_prefix + 1, (B,), device=x.device)
            if cfg.max_prefix
            else torch.zeros(B, dtype=torch.long, device=x.device)
        )
        k = torch.where(torch.rand(B, device=x.device) < cfg.prefix_prob, torch.minimum(k, frames - 1), 0)
        known_mask = torch.arange(T, device=x.device)[None] < k[:, None]
        return x, action, own, frames, t, xt, known_mask

    def _flow_loss(self, x, action, own, frames, t, xt, known_mask, mirrored=None):
        cfg, B = self.config, len(x)
        drop = torch.rand(B, device=x.device) < cfg.cond_drop
        cond = self.action(torch.where(drop, self.num_labels, action))
        pred = self.denoise(xt, t, cond, x, known_mask, frames, mirrored=mirrored)
        w = (own & ~known_mask).to(x.dtype)
        n_sc = int(round(cfg.shortcut_share * B)) if cfg.shortcut else 0
        fm = torch.arange(B, device=x.device) >= n_sc  # plain flow matching; the first n_sc: shortcut targets
        wf = w * fm[:, None]
        terms = self._motion_loss(pred, x, wf, own)
        if n_sc:
            terms["shortcut"] = self._shortcut_loss(x[:n_sc], cond[:n_sc], known_mask[:n_sc], frames[:n_sc], w[:n_sc],
                                                    None if mirrored is None else mirrored[:n_sc])  # fmt: skip
        return terms

    def _motion_loss(self, pred, target, w, own, prefix=""):
        """Position, velocity and acceleration errors where w (B, T) is set (a difference needs both frames own)."""
        cfg = self.config
        terms = {prefix + "recon": ((pred - target) ** 2).mean(-1).mul(w).sum() / w.sum().clamp(min=1)}
        for n, weight, name in ((1, cfg.velocity_weight, "velocity"), (2, cfg.accel_weight, "accel")):
            if weight:
                wn = w[:, n:] * own[:, :-n]
                err = ((pred.diff(n=n, dim=1) - target.diff(n=n, dim=1)) ** 2).mean(-1)
                terms[prefix + name] = weight * err.mul(wn).sum() / wn.sum().clamp(min=1)
        return terms

    def _distill_loss(self, x, action, known_mask, frames, own):
        """One step (the coarsest level, no guidance) from noise eps against the teacher's guided
        `teacher_steps` from the same eps and known frames (x where known_mask)."""
        pred, target, _ = self._distill(x, action, known_mask, frames)
        return self._motion_loss(pred, target, (own & ~known_mask).to(x.dtype), own, "distill_")

    def _distill(self, x, action, known_mask, frames):
        """The student's one step, the teacher's target from the same noise, and which windows know
        the data's frames (not the student's own tails)."""
        cfg, teacher = self.config, self.teacher()
        B = len(x)
        data_known = torch.ones(B, dtype=torch.bool, device=x.device)
        if cfg.own_tails:
            x, data_known = self._own_tails(x, action, known_mask)
        eps = torch.randn_like(x)
        with torch.no_grad():
            g, gr = cfg.teacher_guidance, cfg.teacher_root_guidance
            uncond, guide = teacher._guiding(action, None, None, _guided(g, gr), cfg.teacher_guide,
                                             cfg.teacher_guide_condition)  # fmt: skip
            target = teacher._flow(eps, teacher.action(action), uncond, x, known_mask, frames,
                                   cfg.teacher_steps, g, gr, guide=guide)  # fmt: skip
        pred = self._flow(eps, self.action(action), None, x, known_mask, frames, 1, 1.0)  # the student's one step
        return pred, target, data_known

    # ---- adversarial distillation (AdversarialStep's interface) ---------------------------------
    def generate(self, batch: dict) -> torch.Tensor:
        """The student's one step for this batch; what the two losses need is kept in batch["_adv"]."""
        x, action, own, frames, _, _, known_mask = self._training_window(batch)
        pred, target, data_known = self._distill(x, action, known_mask, frames)
        batch["_adv"] = {"x": x, "action": action, "own": own, "known_mask": known_mask, "target": target,
                         "judged": data_known}  # fmt: skip
        return pred

    def discriminator_losses(self, batch: dict, fake: torch.Tensor) -> dict:
        """Hinge loss of the critic on real windows against the student's (windows that know the
        student's own tails are left out: their known frames are not the data's)."""
        a = batch["_adv"]
        j = a["judged"]
        real = self.critic(a["x"][j], a["own"][j], a["action"][j])
        made = self.critic(fake.detach()[j], a["own"][j], a["action"][j])
        return {"real": F.relu(1 - real).mean(), "fake": F.relu(1 + made).mean(),
                "_gap": (real.mean() - made.mean()).detach()}  # fmt: skip

    def generator_losses(self, batch: dict, fake: torch.Tensor) -> dict:
        a = batch["_adv"]
        w = (a["own"] & ~a["known_mask"]).to(fake.dtype)
        terms = self._motion_loss(fake, a["target"], w, a["own"], "distill_")
        j = a["judged"]
        if int(self.critic.steps) >= self.config.adv_warmup:
            terms["adv"] = -self.config.adv_weight * self.critic(fake[j], a["own"][j], a["action"][j]).mean()
        else:  # the critic learns first (a term of zero keeps the logs' keys)
            terms["adv"] = fake.new_zeros(())
        self.critic.steps += 1
        return terms

    def generator_parameters(self):
        return (p for n, p in self.named_parameters() if not n.startswith("critic."))

    def discriminator_parameters(self):
        return self.critic.parameters()

    def _own_tails(self, x, action, known_mask):
        """x with the known frames of a share `own_tails` of its prefix windows replaced by the
        last frames of a window the student makes itself for the same action, root-offset to the
        first of them: what a long motion's later windows know at sampling time; and which windows
        still know the data's frames (B,)."""
        B, T, _ = x.shape
        k = known_mask.sum(1)
        pick = (k > 0) & (torch.rand(B, device=x.device) < self.config.own_tails)
        if not bool(pick.any()):
            return x, ~pick
        D = self.config.own_tails_depth
        depth = 1 if D == 1 else int(torch.randint(1, D + 1, ()))
        idx = pick.nonzero().squeeze(1)  # only the picked windows are made: the rest keep the data's
        n, kk, km = len(idx), k[idx], known_mask[idx]
        at = ((T - kk)[:, None] + torch.arange(T, device=x.device)[None]).clamp(max=T - 1)
        rows = torch.arange(n, device=x.device)[:, None]
        with torch.no_grad():
            cond, known, mask = self.action(action[idx]), torch.zeros_like(x[idx]), torch.zeros_like(km)
            for _ in range(depth):  # window after window, each knowing the last one's tail
                made = self.denormalize(self._flow(torch.randn_like(known), cond, None, known, mask, None, 1, 1.0))
                known, mask = self._as_known(made[rows, at])[0], km
        out = x.clone()
        out[idx] = torch.where(km[..., None], known, x[idx])
        return out, ~pick

    def _as_known(self, frames: torch.Tensor, keep: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Frames (B, c, J, 3) of a motion as a window's known frames: root-offset to the first of
        them, as a training window is, and normalised; and the offset, to add back to new frames.
        With `keep` (B, 1, 1, 3), the offset is horizontal only and its height that of `keep`."""
        origin = frames[:, :1, self.root : self.root + 1]
        if keep is not None:
            origin = origin - ((origin - keep) @ self.up)[..., None] * self.up
        return self.normalize(frames - origin), origin

    def teacher(self) -> MotionFlow:
        """The frozen flow model a student is distilled from: loaded once, not part of these weights."""
        if self.__dict__.get("_teacher") is None:
            hint = "start the student from it (train.init_from)"
            self.__dict__["_teacher"] = self._frozen_flow(self.config.teacher, "model.teacher", hint)
        return self.__dict__["_teacher"]

    def guide_model(self, path: str) -> MotionFlow:
        """The weaker flow model that `guide` names (autoguidance): loaded once per path, frozen."""
        held = self.__dict__.get("_guide")
        if held is None or held[0] != path:
            hint = "train it on the same data with the same train.seed and batch size"
            net = self._frozen_flow(path, "guide", hint)
            if net.config.shortcut != self.config.shortcut or net.config.shortcut_levels != self.config.shortcut_levels:
                raise MotionGenError(f"flow: guide {path} is not told step sizes as this model is (model.shortcut)")
            self.__dict__["_guide"] = held = (path, net.eval())
        return held[1]

    def _frozen_flow(self, path: str, where: str, hint: str) -> MotionFlow:
        """Another flow checkpoint that this one's training or sampling reads, of the same data and normalisation."""
        from motiongen.models.registry import load_frozen

        net, _ = load_frozen(path, "MotionFlow", f"flow: {where}")
        sizes = (self.num_joints, self.num_classes, self.num_labels)
        if (net.num_joints, net.num_classes, net.num_labels) != sizes:
            raise MotionGenError(f"flow: {where} {path} is not a flow model of this "
                                 f"data's {self.num_joints} joints and {self.num_labels} conditions")  # fmt: skip
        if not (torch.equal(net.mean, self.mean) and torch.equal(net.std, self.std)):
            raise MotionGenError(f"flow: {where} {path} normalises motion otherwise than this model: {hint}")
        return net.to(self.mean.device)

    def _shortcut_loss(self, x, cond, known_mask, frames, w, mirrored=None):
        """One step of size d = 1/2^k from x_t should land where two of the model's own d/2 steps do."""
        B, K = len(x), self.config.shortcut_levels
        k = torch.randint(0, K, (B,), device=x.device)
        d = 0.5 ** k.to(x.dtype)
        t = torch.floor(torch.rand(B, device=x.device) / d) * d  # on the grid of size d: t <= 1 - d
        xt = t[:, None, None] * x + (1 - t[:, None, None]) * torch.randn_like(x)
        with torch.no_grad():
            p1 = self.denoise(xt, t, cond, x, known_mask, frames, k + 1, mirrored)
            v1 = (p1 - xt) / (1 - t)[:, None, None]
            mid = xt + (d / 2)[:, None, None] * v1
            p2 = self.denoise(mid, t + d / 2, cond, x, known_mask, frames, k + 1, mirrored)
            v2 = (p2 - mid) / (1 - t - d / 2)[:, None, None]
            target = xt + (1 - t)[:, None, None] * (v1 + v2) / 2
        pred = self.denoise(xt, t, cond, x, known_mask, frames, k, mirrored)
        return ((pred - target) ** 2).mean(-1).mul(w).sum() / w.sum().clamp(min=1)

    # ---- generation ------------------------------------------------------------------------------
    def make_noise(self, batch: int, length: int, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """All the randomness of `sample`: each frame's starting noise, and each motion's draw of its own length."""
        noise = {"eps": torch.randn(batch, length, self.pose_dim, generator=generator),
                 "u": torch.rand(batch, generator=generator)}  # fmt: skip
        if self.config.subactions:  # drawn last and only here: other models' streams stay as they were
            noise["sub"] = torch.rand(batch, generator=generator)
        return noise

    def _flow(self, eps, cond, uncond, known, known_mask, frames, steps, guidance, root_guidance=None,
              guidance_from=0.0, guidance_rescale=0.0, guide=None):  # fmt: skip
        """Integrate noise eps (B, T, D) to a clean motion in `steps` Euler steps (a shortcut model
        is told the step size: the level nearest log2(steps)). With `uncond`, guidance w; with
        `root_guidance` w_r, the root's path is guided by w_r instead and the pose about it by w.
        Steps at flow times below `guidance_from` are not guided (guidance in an interval of noise
        levels, Kynkaanniemi et al. 2024); `guidance_rescale` phi moves the guided prediction by phi
        toward itself rescaled to the conditional one's spread per motion (Lin et al. 2024). With
        `guide` (a weaker flow model), the prediction moved away from is the guide's, given `uncond`
        as its condition (autoguidance, Karras et al. 2024), not this model's unconditional one."""
        B = len(eps)
        x = eps
        level = None
        if self.config.shortcut:
            k = min(self.config.shortcut_levels, max(0, round(math.log2(steps))))
            level = torch.full((B,), k, dtype=torch.long, device=eps.device)
        for i in range(steps):
            t = torch.full((B,), i / steps, device=eps.device)
            if uncond is None or i / steps < guidance_from:
                pred = self.denoise(x, t, cond, known, known_mask, frames, level)
            else:
                if guide is not None:  # autoguidance: the weaker model's prediction is the one moved away from
                    pc = self.denoise(x, t, cond, known, known_mask, frames, level)
                    pu = guide.denoise(x, t, uncond, known, known_mask, frames, level)
                else:  # classifier-free guidance: both conditions in one batch
                    both = self.denoise(torch.cat([x, x]), torch.cat([t, t]), torch.cat([cond, uncond]),
                                        torch.cat([known, known]), torch.cat([known_mask, known_mask]),
                                        None if frames is None else torch.cat([frames, frames]),
                                        None if level is None else torch.cat([level, level]))  # fmt: skip
                    pc, pu = both.chunk(2)
                pred = pu + guidance * (pc - pu)
                if root_guidance is not None and root_guidance != guidance:
                    pred = pred + (root_guidance - guidance) * self._root_path_shift(pc, pu)
                if guidance_rescale:
                    ratio = pc.std(dim=(1, 2), keepdim=True) / pred.std(dim=(1, 2), keepdim=True).clamp(min=1e-6)
                    pred = torch.where(known_mask[..., None], known, pred * (1 + guidance_rescale * (ratio - 1)))
            if i == steps - 1:
                return pred
            x = x + (pred - x) / (steps - i)  # dt / (1 - t) with dt = 1 / steps, t = i / steps
        return x

    def _guiding(self, action, weights, sub, guided, guide, guide_condition):
        """What guidance moves away from: (conditions (B, W), the network that reads them). None, None
        unguided; this model's no-action row and None (classifier-free); or with `guide`, the weaker
        model and its condition: the action (autoguidance) or none."""
        if not guided:
            return None, None
        if not guide:
            return self.action.weight[-1].expand(len(action), -1), None
        net = self.guide_model(guide)
        if guide_condition == "action":
            return net._cond(action, weights, sub), net
        return net.action.weight[-1].expand(len(action), -1), net

    def _root_path_shift(self, pc: torch.Tensor, pu: torch.Tensor) -> torch.Tensor:
        """(B, T, D) normalised: every joint moved by the root's difference between the two
        predictions, so that adding w times it guides the path by w more and leaves the pose about
        the root as it was. Classifier-free guidance extrapolates the whole body's displacement: a
        walker guided by 2 covers twice a real walker's ground (docs/experiments.md, MotionFlow item 19)."""
        r, J = self.root, self.num_joints
        d = ((pc - pu) * self.std).unflatten(-1, (J, 3))[:, :, r : r + 1].expand(-1, -1, J, -1)
        return d.flatten(-2) / self.std

    def _own_lengths(self, action: torch.Tensor, u: torch.Tensor, length: int) -> torch.Tensor:
        """Each motion's own length (B,), drawn by u from its action's training clip lengths, at most `length`."""
        counts = self.length_counts[action]
        drawn = draw_index(counts, u) + 1
        seen = counts.sum(1) > 0  # an action without training clips moves to the last frame
        return torch.where(seen, drawn.clamp(max=length), length)

    def _sample(self, action, length, noise, generator, initial_pose, action_weights, steps, guidance, root_guidance,
                guidance_from, guidance_rescale, guide, guide_condition, context, ends, blend, floor,
                temperature):  # fmt: skip
        B, D, L = len(action), self.pose_dim, length
        dev = self.mean.device
        noise = noise or self.make_noise(B, L, generator)
        if tuple(noise["eps"].shape[:2]) != (B, L):
            raise MotionGenError(f"noise is for {tuple(noise['eps'].shape[:2])} (batch, frames), not {(B, L)}")
        eps = noise["eps"].to(dev) * temperature
        sub = noise.get("sub")
        cond = self._cond(action.to(dev), action_weights, None if sub is None else sub.to(dev))
        uncond, guide = self._guiding(action.to(dev), action_weights, None if sub is None else sub.to(dev),
                                      _guided(guidance, root_guidance), guide, guide_condition)  # fmt: skip
        frames = None
        if ends == "data" and L <= self.window:
            frames = self._own_lengths(action.to(dev), noise["u"].to(dev), L)
        out = torch.zeros(B, L, self.num_joints, 3, device=dev)
        n = 0
        if initial_pose is not None:
            n = initial_pose.shape[1]
            out[:, :n] = initial_pose.to(dev)
        first, base = True, None
        while n < L:
            c = min(n, self.config.max_prefix if first else context, self.window - self.config.patch)
            w = min(self.window, c + L - n)
            origin, known = out.new_zeros(B, 1, 1, 3), out.new_zeros(B, w, D)
            if c:  # floor "motion": later windows keep the first window's height, so its floor
                known[:, :c], origin = self._as_known(out[:, n - c : n], base if floor == "motion" else None)
            base = origin if first else base
            known_mask = (torch.arange(w, device=dev) < c)[None].expand(B, -1)
            rows = (eps[:, n - c : n - c + w], cond, uncond, known, known_mask, frames)
            x = torch.cat([self._flow(*(None if r is None else r[i : i + SAMPLE_CHUNK] for r in rows), steps, guidance,
                                      root_guidance, guidance_from, guidance_rescale, guide)
                           for i in range(0, B, SAMPLE_CHUNK)])  # fmt: skip
            new = self.denormalize(x[:, c:]) + origin
            out[:, n : n + w - c] = ease_onto(out[:, :n], new, blend) if c and blend else new
            n += w - c
            first = False
        if frames is not None:  # hold each motion's last own frame, as the protocol pads a short clip
            last = out[torch.arange(B, device=dev), frames - 1]
            held = torch.arange(L, device=dev)[None] >= frames[:, None]
            out = torch.where(held[..., None, None], last[:, None], out)
        return out
