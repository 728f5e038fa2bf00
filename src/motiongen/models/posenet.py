"""The differentiable critics of the cross-space constraints (Huang, Xu & Ni, IJCAI 2019): a pose
network F that reads the 2D pose off a frame (Eq. 12: the poses F reads off generated frames are
held to the target poses) and an identity classifier C over the training people (Eq. 15). MediaPipe
is not differentiable, so F is a small network trained on the real frames' MediaPipe poses; both
share one convolutional trunk and are trained together on real frames only, then frozen inside
the GAN's losses (`posegan`'s `critic`).

    trunk   conv 3x3 (stride 2) x `depth`, instance norm, ReLU: 64x64 -> 8x8 features
    F       1x1 conv -> one heatmap per joint -> soft-argmax: (B, J, 2) pixels (differentiable)
    C       global average pool -> linear over the training persons
    loss    L1 of F's pose in pixels (frames with a detected pose) + cross-entropy of C

With `augment` (beyond the paper), each training frame is changed at random first: mirrored
(its pose's left and right swapped), shifted up to `augment_shift` pixels, its colours scaled and
offset per channel, noised and sometimes blurred, so that F reads a body rather than the exact
pixels of six people's frames (measured in `docs/video.md`: a critic the generator can satisfy
with patterns that are not a body makes the pose term hurt).

Images (B, 3, H, W) in [-1, 1]; poses in pixels of the frame, as `posegan`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from motiongen.errors import MotionGenError
from motiongen.models.layers import check_frame_size, conv_trunk
from motiongen.models.registry import register_model
from motiongen.skeleton import Skeleton, mirror_pose


@dataclass
class PoseNetConfig:
    name: str = "posenet"
    image_size: int = 64
    filters: int = 32
    depth: int = 3  # stride-2 stages: 64 -> 8 at depth 3
    identity_weight: float = 1.0
    augment: bool = False  # random mirror, shift, colour, noise and blur of training frames
    augment_shift: int = 4  # pixels, at most, each way


@register_model("posenet")
class PoseNet(nn.Module):
    config_class = PoseNetConfig
    modality = "video"
    train_step = "supervised"

    @classmethod
    def from_config(cls, cfg: PoseNetConfig, facts: dict) -> PoseNet:
        check_frame_size("posenet", cfg.image_size, facts)
        mirror = Skeleton.from_dict(facts["skeleton"]).mirror_permutation if "skeleton" in facts else None
        return cls(cfg, facts["num_joints"], len(facts.get("persons", [])), mirror)

    def __init__(self, cfg: PoseNetConfig, num_joints: int, num_persons: int, mirror: list[int] | None = None):
        super().__init__()
        if cfg.depth < 1 or cfg.image_size % 2**cfg.depth:
            raise MotionGenError(f"posenet: image size {cfg.image_size} must divide by 2^depth ({2**cfg.depth})")
        self.config, self.num_joints, self.num_persons = cfg, num_joints, num_persons
        self.mirror = mirror  # joint j of a mirrored frame is joint mirror[j] of the frame
        self.trunk, cin = conv_trunk(cfg.filters, cfg.depth, refine=True)
        self.heatmaps = nn.Conv2d(cin, num_joints, 1)
        self.identity = nn.Linear(cin, max(num_persons, 1))

    def forward_all(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Poses (B, J, 2) in pixels and identity logits (B, persons) of frames (B, 3, H, W)."""
        h = self.trunk(image)
        B, J = len(image), self.num_joints
        hm = self.heatmaps(h)
        n = hm.shape[-1]
        prob = hm.flatten(2).softmax(-1).view(B, J, n, n)
        cell = self.config.image_size / n  # a heatmap cell's size in pixels; coordinates at cell centres
        ax = (torch.arange(n, dtype=image.dtype, device=image.device) + 0.5) * cell
        pose = torch.stack([(prob.sum(2) * ax).sum(-1), (prob.sum(3) * ax).sum(-1)], -1)
        return pose, self.identity(h.mean((2, 3)))

    def pose(self, image: torch.Tensor) -> torch.Tensor:
        return self.forward_all(image)[0]

    def forward(self, batch: dict) -> dict:
        """Loss terms on real frames: batch["target"] (B, 3, H, W), its MediaPipe pose batch["pose"]
        (B, J, 2) and person index batch["person"] (B,)."""
        image, target = batch["target"], batch["pose"]
        if self.config.augment and self.training:
            image, target = self.augment(image, target)
        pose, logits = self.forward_all(image)
        terms = {"pose_l1": (pose - target).abs().mean()}
        if self.num_persons and self.config.identity_weight:
            ce = F.cross_entropy(logits, batch["person"])
            terms["identity"] = self.config.identity_weight * ce
            terms["_identity_acc"] = (logits.argmax(-1) == batch["person"]).float().mean()
        terms["_pose_px"] = (pose - target).norm(dim=-1).mean().detach()
        return terms

    def augment(self, image: torch.Tensor, pose: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Frames (B, 3, H, W) and their poses (B, J, 2), each changed at random: mirrored and
        shifted (`move`), then colour-scaled and offset, noised and sometimes blurred."""
        image, pose = self.move(image, pose)
        B, dev = len(image), image.device
        gain = torch.empty(B, 3, 1, 1, device=dev).uniform_(0.8, 1.2)
        offset = torch.empty(B, 3, 1, 1, device=dev).uniform_(-0.1, 0.1)
        image = image * gain + offset + 0.03 * torch.randn_like(image)
        blur = torch.rand(B, device=dev) < 0.3
        image = torch.where(blur[:, None, None, None], F.avg_pool2d(image, 3, 1, 1, count_include_pad=False), image)
        return image.clamp(-1, 1), pose

    def move(self, image: torch.Tensor, pose: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Each frame mirrored at random (when the skeleton's left/right pairs are known: the pose's
        joints swapped) and shifted by up to `augment_shift` pixels (edges repeated), pose with it."""
        B, _, H, W = image.shape
        dev = image.device
        if self.mirror is not None:
            flip = torch.rand(B, device=dev) < 0.5
            flipped = mirror_pose(pose, self.mirror, W)
            image = torch.where(flip[:, None, None, None], image.flip(-1), image)
            pose = torch.where(flip[:, None, None], flipped, pose)
        s = self.config.augment_shift
        if s > 0:
            padded = F.pad(image, (s, s, s, s), mode="replicate")
            dx, dy = torch.randint(-s, s + 1, (2, B)).to(dev)
            rows = (torch.arange(H, device=dev) + s)[None] - dy[:, None]  # (B, H): the padded rows each frame keeps
            cols = (torch.arange(W, device=dev) + s)[None] - dx[:, None]
            image = padded[torch.arange(B, device=dev)[:, None, None, None], torch.arange(3, device=dev)[:, None, None],
                           rows[:, None, :, None], cols[:, None, None, :]]  # fmt: skip
            pose = pose + torch.stack([dx, dy], -1).to(pose.dtype)[:, None]
        return image, pose
