"""Pose-guided conditional GAN (Huang, Xu & Ni, IJCAI 2019, section 3.3): a frame of the person in a
reference image, in a target 2D pose.

Generator input: the reference image (3 channels) stacked with the target pose drawn as joint
heatmaps (one Gaussian per joint) and limb maps (one soft line per bone), and, beyond the paper
(`ref_pose`), the reference image's own pose drawn the same way, so the network sees what moved.
The generator is the ResNet of Zhu et al. 2017 that the paper adapts (c7s1-f, two stride-2
downsamplings, `blocks` residual blocks, two upsamplings, c7s1-3, tanh), sized for 64x64 by
`filters`; with `generator: warp` (beyond the paper; the idea behind FOMM and the thin-plate-spline
motion model) the same network instead predicts a flow field, an occlusion mask and a residual:
the output is mask * warp(reference, flow) + (1 - mask) * residual; with `plate`, the residual
is itself blended with a background plate, the reference with the person's region filled from
around it (`background_plate`), as pose-transfer models that separate the person from the
background do (Balakrishnan et al., CVPR 2018), so the place the body left shows the wall, not
a ghost of the body; with `learned_plate` the generator paints that plate itself, held in training
to the clip's median frame (the wall wherever the person moves). A PatchGAN discriminator
(70x70 receptive field cut to 64x64: three stride-2 blocks, 8x8 patches) judges a frame
conditioned on the reference image and the target pose maps. Least-squares GAN losses; the
pixel-identity term (Eq. 14) is L1 to the real target frame. Adam 1e-4, batch 10, Xavier init
(the recipe); the trainer's `AdversarialStep` keeps a pool of the last 50 fakes.

Cross-space constraints (with `critic`, a trained `posenet` checkpoint, frozen and not saved
with the GAN): the pose the critic's F reads off each fake frame is held to the target pose
(Eq. 12, `pose_weight`), and its identity classifier C must name the reference image's person
(Eq. 15, `identity_weight`). The GP smoothness term (Eq. 13, `smooth_weight`, with `gpdm`, a 2D
GPDM checkpoint): each step also renders one clip of `sequence_frames` consecutive target poses
from one reference frame, and -ln p(F(G(y0, S))) under the clip's action GPDM (per pose point,
the MAP latent path; `GPDM.log_likelihood`) is added. The GPDM is part of this model then (saved
with it, so resume is exact) and, with `rounds` > 1, refitted `rounds - 1` times during training
on the poses F reads off the generator's frames of every training clip (Algorithm 1's alternation
of GPDM fits and GAN epochs; `refit`, called by the trainer's `RefitHook`). Beyond the paper,
with `critic_refresh` N the critic is part of this model too and is fine-tuned before every N-th
step on the generator's current frames, labelled by MediaPipe (`refresh_critic`; measured, not
adopted: docs/video.md).

Images are (B, 3, H, W) in [-1, 1]; poses (B, J, 2) in pixels of the frame (mediapipe15).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from motiongen.errors import MotionGenError
from motiongen.models.layers import check_frame_size, ssim_index
from motiongen.models.registry import register_model


@dataclass
class PoseGANConfig:
    name: str = "posegan"
    image_size: int = 64
    filters: int = 32  # the generator's first layer width (the paper's ResNet: 64)
    blocks: int = 6  # residual blocks at the lowest resolution (the paper's: 9)
    stem_kernel: int = 7  # the first layer's kernel (the paper's: 7); it reads all the pose maps at full size
    disc_filters: int = 32
    generator: Literal["resnet", "warp"] = "resnet"
    # beyond the paper (warp only): where the warp's mask lets go, a second mask b blends a background
    # plate (the reference with the person's region, from its pose, filled from around it) with the
    # residual: (1 - m) (b plate + (1 - b) residual), so the place the body left is not painted from nothing
    plate: bool = False
    # beyond the paper (warp only), instead of `plate`: > 0 the generator paints the plate itself from
    # its input (3 more channels, and b), held by L1 times this weight to the clip's median frame,
    # the wall wherever the person moves (training only: Weizmann's camera does not move)
    learned_plate: float = 0.0
    # beyond the paper (warp only): each body part of the reference moved by the similarity transform
    # that takes its bone in the reference pose onto the bone in the target pose (the deformable skip
    # connections of Siarohin et al., CVPR 2018), given to the generator as 3 more input channels and
    # as a third source the output can take pixels from (a mask over warp, limbs and residual; with
    # `plate` too, the plate is a fourth source of that mask)
    limb_warp: bool = False
    # with `limb_warp` and `plate`: the plate may be taken only where the reference's person was and
    # the target's is not (both regions read off the two poses, not learned), so the body cannot come
    # from it (run 20)
    plate_vacated: bool = False
    # with `limb_warp`: "head" moves only the part about the bone that ends at `face_joint` (the
    # neck to the head), the face MediaPipe's detector looks for, and leaves the rest to the warp
    # and the residual (run 23); "all": every bone's part
    limb_parts: Literal["all", "head"] = "all"
    limb_warp_width: float = 2.5  # the parts' soft masks: std across each bone, pixels (the torso's: twice)
    # "colours": each part sampled and the colours blended (run 16); "coordinates": the parts' source
    # points blended, one sample per pixel, as linear blend skinning (run 17)
    limb_blend: Literal["colours", "coordinates"] = "colours"
    ref_pose: bool = True  # also feed the reference image's pose maps (beyond the paper)
    sigma: float = 1.5  # joint heatmaps' std, pixels at image_size
    limb_width: float = 1.0  # limb maps' std across the bone, pixels
    gan_weight: float = 1.0
    pixel_weight: float = 10.0  # Eq. 14's L1 to the real target frame
    # beyond the paper: times the L1 to the real target frame inside a disc of `face_radius` pixels
    # about the target pose's `face_joint` (mediapipe15's head), averaged over the disc: MediaPipe's
    # detector finds a person by the face, and a real face alone lifts a blurred person's detection
    # (docs/experiments.md, the video GAN's run 21)
    face_weight: float = 0.0
    face_joint: int = 8
    face_radius: float = 4.0
    ssim_weight: float = 0.0  # beyond the paper: times 1 - SSIM to the real target frame (L1 + SSIM, Zhao et al. 2017)
    # beyond the paper: times the L1 between the discriminator's inner features of the fake and of
    # the real target frame, averaged over its four inner layers (pix2pixHD's feature matching,
    # Wang et al. 2018: the discriminator's own view of detail as a perceptual loss, with no ImageNet net)
    feature_weight: float = 0.0
    # the cross-space constraints' critics (`models/posenet.py`), frozen: a posenet checkpoint
    critic: str | None = None
    pose_weight: float = 0.0  # Eq. 12: L1 between the critic's pose of the fake and the target pose (/ image size)
    identity_weight: float = 0.0  # Eq. 15: cross-entropy of the critic's identity classifier on the fake
    # Eq. 13 and Algorithm 1: the GP smoothness of the critic's poses of a generated clip
    smooth_weight: float = 0.0  # times -ln p per pose point under the action's GPDM
    gpdm: str | None = None  # the 2D GPDM checkpoint fitted on the real poses (gpdm_weizmann): the first fit
    sequence_frames: int = 8  # consecutive frames of the clip rendered for Eq. 13 each step
    rounds: int = 1  # Algorithm 1's outer rounds: the GPDM is refitted on generated clips' poses rounds - 1 times
    # beyond the paper: every this many steps the critic is fine-tuned on the generator's current
    # frames, labelled by MediaPipe, beside real frames, so F keeps reading what MediaPipe reads
    # (a frozen F, trained on real frames only, can be met by patterns only it sees); 0: frozen
    critic_refresh: int = 0
    refresh_frames: int = 200  # generated frames read by MediaPipe per refresh
    refresh_steps: int = 100  # the critic's optimizer steps per refresh (batch 20: half generated, half real;
    # its identity classifier C on the real half only, so that it stays a test of appearance)
    refresh_lr: float = 1e-4


def pose_maps(pose: torch.Tensor, bones: list[tuple[int, int]], size: int, sigma: float, width: float) -> torch.Tensor:
    """(B, J, 2) pixel poses -> (B, J + len(bones), size, size) maps in [0, 1]: a Gaussian per
    joint, a soft line per bone (exp(-d^2 / 2 width^2), d the distance to the segment). The joint
    Gaussians are separable (an outer product of x and y profiles), and x and y are kept apart
    throughout, so no (B, maps, size, size, 2) tensor is made: drawing is a small part of a frame."""
    ax = torch.arange(size, dtype=pose.dtype, device=pose.device) + 0.5
    gx, gy = ax.view(1, 1, 1, size), ax.view(1, 1, size, 1)
    px, py = pose[..., 0, None, None], pose[..., 1, None, None]  # (B, J, 1, 1)
    joints = torch.exp(-((gy - py) ** 2) / (2 * sigma**2)) * torch.exp(-((gx - px) ** 2) / (2 * sigma**2))
    i, j = [a for a, _ in bones], [b for _, b in bones]
    ax_, ay_ = px[:, i], py[:, i]
    abx, aby = px[:, j] - ax_, py[:, j] - ay_
    rx, ry = gx - ax_, gy - ay_  # (B, L, 1, S) and (B, L, S, 1)
    t = ((rx * abx + ry * aby) / (abx**2 + aby**2).clamp(min=1e-6)).clamp(0, 1)
    limbs = torch.exp(-((rx - t * abx) ** 2 + (ry - t * aby) ** 2) / (2 * width**2))
    return torch.cat([joints, limbs], 1)


def disc_mask(centre: torch.Tensor, radius: float, size: int) -> torch.Tensor:
    """(B, 1, size, size) in {0, 1}: the pixels whose centres lie within `radius` of `centre` (B, 2)."""
    ax = torch.arange(size, dtype=centre.dtype, device=centre.device) + 0.5
    dx, dy = (
        ax.view(1, 1, 1, size) - centre[:, 0, None, None, None],
        ax.view(1, 1, size, 1) - centre[:, 1, None, None, None],
    )
    return (dx**2 + dy**2 <= radius**2).to(centre.dtype)


def fill_holes(image: torch.Tensor, hole: torch.Tensor, levels: int = 6) -> torch.Tensor:
    """Images (B, C, H, W) with the pixels where hole (B, 1, H, W) is 1 filled from around them:
    push-pull normalised averaging (a pyramid of 2x2 means of the known pixels and their share,
    then back up, each level's own estimate where enough of it is known, the coarser one's
    elsewhere). Known pixels are kept as they are."""
    known = 1 - hole
    pyramid = [(image * known, known)]
    for _ in range(levels):
        x, w = pyramid[-1]
        pyramid.append((F.avg_pool2d(x, 2, ceil_mode=True), F.avg_pool2d(w, 2, ceil_mode=True)))
    est = pyramid[-1][0] / pyramid[-1][1].clamp(min=1e-6)
    for x, w in reversed(pyramid[:-1]):
        up = F.interpolate(est, size=x.shape[-2:], mode="bilinear", align_corners=False)
        a = (4 * w).clamp(max=1)
        est = a * x / w.clamp(min=1e-6) + (1 - a) * up
    return known * image + hole * est


def person_region(pose: torch.Tensor, bones: list[tuple[int, int]], size: int, dilate: int = 2) -> torch.Tensor:
    """Where the person in pose (B, J, 2) lies, (B, 1, size, size) in {0, 1}: within about 5.4
    pixels of its joints and bones (maps of width 3 above 0.2), dilated by `dilate` pixels."""
    region = (pose_maps(pose.float(), bones, size, 3.0, 3.0).amax(1, keepdim=True) > 0.2).float()
    return F.max_pool2d(region, 2 * dilate + 1, 1, dilate) if dilate else region


def background_plate(image: torch.Tensor, pose: torch.Tensor, bones: list[tuple[int, int]]) -> torch.Tensor:
    """The frames (B, 3, H, W) without the person in them: the region within about 7 pixels of
    the pose's (B, J, 2) joints and bones (`person_region`) filled from the background around it
    (`fill_holes`). At 64x64 a Weizmann person's limbs are 3-6 pixels wide and the torso about 10."""
    return fill_holes(image, person_region(pose, bones, image.shape[-1]).to(image.dtype))


def limb_warp(image: torch.Tensor, ref_pose: torch.Tensor, pose: torch.Tensor, bones: list[tuple[int, int]],
              width: float, blend: str = "colours") -> tuple[torch.Tensor, torch.Tensor]:  # fmt: skip
    """The reference `image` (B, 3, H, W) with each body part moved to the target `pose` (B, J, 2):
    the part around bone (a, b) is sampled through the similarity transform (rotation, scale,
    shift) that maps the target bone onto the reference bone, and the parts are blended by their
    soft masks around the target bones (the torso, the bone from the pelvis to the neck, twice as
    wide). Returns the warped image (B, 3, H, W) and where any part lies (B, 1, H, W) in [0, 1];
    outside every part the image is the reference's own (Siarohin et al. 2018's deformable skips).
    With `blend` "coordinates" the parts' source points are blended instead of their colours, as
    linear blend skinning blends bones' transforms: one sample per pixel, not one per part."""
    B, (H, W) = pose.shape[0], image.shape[-2:]
    image = image.expand(B, -1, -1, -1)  # `image` and `ref_pose` may be one (batch 1) for every pose
    i, j = [a for a, _ in bones], [b for _, b in bones]
    L = len(bones)
    ta, tb, ra, rb = pose[:, i], pose[:, j], ref_pose[:, i], ref_pose[:, j]  # (B, L, 2) pixels
    dt, dr = tb - ta, rb - ra
    n = (dt**2).sum(-1, keepdim=True).clamp(min=1.0)  # a bone shorter than a pixel is moved, not turned
    # the complex ratio dr / dt: scale and rotation taking the target bone's direction to the reference's
    c = ((dr * dt).sum(-1, keepdim=True) / n, (dr[..., 1:] * dt[..., :1] - dr[..., :1] * dt[..., 1:]) / n)
    ax = torch.arange(W, dtype=image.dtype, device=image.device) + 0.5
    ay = torch.arange(H, dtype=image.dtype, device=image.device) + 0.5
    qx, qy = ax.view(1, 1, 1, W) - ta[..., 0, None, None], ay.view(1, 1, H, 1) - ta[..., 1, None, None]
    cr, ci = c[0][..., None], c[1][..., None]  # (B, L, 1, 1)
    sx = ra[..., 0, None, None] + cr * qx - ci * qy  # where each target pixel reads the reference (B, L, H, W)
    sy = ra[..., 1, None, None] + ci * qx + cr * qy
    widths = torch.full((L,), width, dtype=image.dtype, device=image.device)
    torso = [k for k, (a, b) in enumerate(bones) if {a, b} == {0, 7}]
    widths[torso] = 2 * width
    t = ((qx * dt[..., 0, None, None] + qy * dt[..., 1, None, None]) / n[..., None]).clamp(0, 1)
    d2 = (qx - t * dt[..., 0, None, None]) ** 2 + (qy - t * dt[..., 1, None, None]) ** 2
    m = torch.exp(-d2 / (2 * widths.view(1, L, 1, 1) ** 2))  # (B, L, H, W)
    cover, total = m.amax(1, keepdim=True), m.sum(1).clamp(min=1e-6)
    if blend == "coordinates":  # each pixel reads one point: its parts' source points blended, else itself
        fx = cover[:, 0] * (m * sx).sum(1) / total + (1 - cover[:, 0]) * ax.view(1, 1, W)
        fy = cover[:, 0] * (m * sy).sum(1) / total + (1 - cover[:, 0]) * ay.view(1, H, 1)
        grid = torch.stack([fx / W * 2 - 1, fy / H * 2 - 1], -1)
        return F.grid_sample(image, grid, padding_mode="border", align_corners=False), cover
    grid = torch.stack([sx / W * 2 - 1, sy / H * 2 - 1], -1).reshape(B * L, H, W, 2)
    parts = F.grid_sample(image.repeat_interleave(L, 0), grid, padding_mode="border", align_corners=False)
    warped = (parts.view(B, L, 3, H, W) * m[:, :, None]).sum(1) / total[:, None]
    return cover * warped + (1 - cover) * image, cover


class ResBlock(nn.Module):
    def __init__(self, ch: int):
        super().__init__()
        self.body = nn.Sequential(
            nn.ReflectionPad2d(1), nn.Conv2d(ch, ch, 3), nn.InstanceNorm2d(ch), nn.ReLU(True),
            nn.ReflectionPad2d(1), nn.Conv2d(ch, ch, 3), nn.InstanceNorm2d(ch),
        )  # fmt: skip

    def forward(self, x):
        return x + self.body(x)


def resnet_generator(cin: int, cout: int, f: int, blocks: int, stem: int = 7) -> nn.Sequential:
    """Zhu et al.'s ResNet generator: c7s1-f, d2f, d4f, R4f x blocks, u2f, uf, c7s1-cout (`stem`
    sets the first layer's kernel: 7 as the paper, 3 for speed)."""
    layers = [nn.ReflectionPad2d(stem // 2), nn.Conv2d(cin, f, stem), nn.InstanceNorm2d(f), nn.ReLU(True)]
    for m in (1, 2):
        layers += [nn.Conv2d(f * m, f * m * 2, 3, 2, 1), nn.InstanceNorm2d(f * m * 2), nn.ReLU(True)]
    layers += [ResBlock(f * 4) for _ in range(blocks)]
    for m in (4, 2):
        layers += [nn.ConvTranspose2d(f * m, f * m // 2, 3, 2, 1, output_padding=1), nn.InstanceNorm2d(f * m // 2),
                   nn.ReLU(True)]  # fmt: skip
    layers += [nn.ReflectionPad2d(3), nn.Conv2d(f, cout, 7)]
    return nn.Sequential(*layers)


def patch_discriminator(cin: int, f: int) -> nn.Sequential:
    """PatchGAN: C f - C 2f - C 4f (stride 2, LeakyReLU 0.2) - C 8f (stride 1) - 1: 64x64 -> 7x7 patches."""
    return nn.Sequential(
        nn.Conv2d(cin, f, 4, 2, 1), nn.LeakyReLU(0.2, True),
        nn.Conv2d(f, 2 * f, 4, 2, 1), nn.InstanceNorm2d(2 * f), nn.LeakyReLU(0.2, True),
        nn.Conv2d(2 * f, 4 * f, 4, 2, 1), nn.InstanceNorm2d(4 * f), nn.LeakyReLU(0.2, True),
        nn.Conv2d(4 * f, 8 * f, 4, 1, 1), nn.InstanceNorm2d(8 * f), nn.LeakyReLU(0.2, True),
        nn.Conv2d(8 * f, 1, 4, 1, 1),
    )  # fmt: skip


def xavier_init(m: nn.Module) -> None:
    if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
        nn.init.xavier_normal_(m.weight)
        nn.init.zeros_(m.bias)


@register_model("posegan")
class PoseGAN(nn.Module):
    """Generator + discriminator behind `AdversarialStep` (generate, generator_losses, ...)."""

    config_class = PoseGANConfig
    modality = "video"
    train_step = "adversarial"

    @classmethod
    def from_config(cls, cfg: PoseGANConfig, facts: dict) -> PoseGAN:
        from motiongen.skeleton import Skeleton

        check_frame_size("posegan", cfg.image_size, facts)
        sk = Skeleton.from_dict(facts["skeleton"])
        return cls(cfg, sk.bones, len(facts.get("persons", [])), sk.mirror_permutation)

    def __init__(self, cfg: PoseGANConfig, bones: list[tuple[int, int]], num_persons: int = 0,
                 mirror: list[int] | None = None):  # fmt: skip
        super().__init__()
        if cfg.filters < 1 or cfg.blocks < 0 or cfg.image_size % 4 or cfg.stem_kernel < 1 or cfg.stem_kernel % 2 == 0:
            raise MotionGenError("posegan: filters >= 1, blocks >= 0, an odd stem_kernel and an image size "
                                 "divisible by 4")  # fmt: skip
        if cfg.plate and (cfg.generator != "warp" or not cfg.ref_pose):
            raise MotionGenError("posegan: plate needs generator: warp and ref_pose (the person's region is "
                                 "read off its pose)")  # fmt: skip
        if cfg.learned_plate < 0 or (cfg.learned_plate > 0 and (cfg.generator != "warp" or cfg.plate)):
            raise MotionGenError("posegan: learned_plate needs generator: warp, plate: false and a weight >= 0")
        if cfg.limb_warp and (cfg.generator != "warp" or not cfg.ref_pose or cfg.learned_plate):
            raise MotionGenError("posegan: limb_warp needs generator: warp and ref_pose, and no learned_plate")
        self.config, self.bones, self.num_persons = cfg, list(bones), num_persons
        self.num_joints = max(max(b) for b in self.bones) + 1
        # the bones whose parts `limb_warp` moves
        self.limb_bones = self.bones if cfg.limb_parts == "all" else [b for b in self.bones if b[1] == cfg.face_joint]
        if cfg.face_weight < 0 or not 0 <= cfg.face_joint < self.num_joints:
            raise MotionGenError("posegan: face_weight >= 0 and face_joint one of the skeleton's joints")
        if cfg.limb_parts not in ("all", "head") or not self.limb_bones:
            raise MotionGenError("posegan: limb_parts is all or head (head: a bone must end at face_joint)")
        if cfg.plate_vacated and not (cfg.limb_warp and cfg.plate):
            raise MotionGenError("posegan: plate_vacated needs limb_warp and plate")
        if cfg.limb_blend not in ("colours", "coordinates"):
            raise MotionGenError(f"posegan: limb_blend must be 'colours' or 'coordinates', not {cfg.limb_blend!r}")
        self.mirror = mirror  # joint j of a mirrored frame is joint mirror[j] of the frame (None: unknown)
        maps = self.num_joints + len(self.bones)
        cin = 3 + maps * (2 if cfg.ref_pose else 1) + 3 * int(cfg.limb_warp)
        # warp: flow (2), mask (1); plate: b (1); learned_plate: the plate's colours (3) and b (1);
        # limb_warp: the mask is 3 logits (warp, limbs, residual), and with plate a 4th (the plate's, channel 8)
        cout = (3 + (3 if cfg.generator == "warp" else 0) + int(cfg.plate) + 4 * int(cfg.learned_plate > 0)
                + 2 * int(cfg.limb_warp))  # fmt: skip
        self.generator = resnet_generator(cin, cout, cfg.filters, cfg.blocks, cfg.stem_kernel)
        self.discriminator = patch_discriminator(3 + 3 + maps, cfg.disc_filters)
        self.apply(xavier_init)
        if cfg.generator == "warp":  # start as the copied reference: no flow, mask ~1 (sigmoid(4) = 0.98)
            last = self.generator[-1]
            nn.init.zeros_(last.weight)
            with torch.no_grad():
                last.bias[2] = 4.0  # with limb_warp: softmax(4, 0, 0) = 0.96 on the warp
        if cfg.smooth_weight > 0:
            self._setup_gpdm()
        if cfg.critic_refresh > 0:  # the critic changes during training: a submodule, saved with the GAN
            if cfg.refresh_frames < 1 or cfg.refresh_steps < 1:
                raise MotionGenError("posegan: critic_refresh needs refresh_frames >= 1 and refresh_steps >= 1")
            self.critic_net = self._load_critic()

    def _setup_gpdm(self) -> None:
        """Eq. 13's GPDM as a submodule (its fit is saved with the GAN), first as the checkpoint fitted on real poses."""
        from motiongen.models.registry import load_frozen

        c = self.config
        if not c.gpdm or c.sequence_frames < 2 or c.rounds < 1:
            raise MotionGenError("posegan: smooth_weight needs model.gpdm (a 2D GPDM checkpoint), "
                                 "sequence_frames >= 2 and rounds >= 1")  # fmt: skip
        gpdm, meta = load_frozen(c.gpdm, "GPDM", "posegan: model.gpdm")
        if meta["data"]["skeleton"]["name"] != "mediapipe15":
            raise MotionGenError(f"posegan: model.gpdm {c.gpdm} is not a GPDM over the 2D joints (mediapipe15)")
        self.gpdm = gpdm  # its units: pixels times gpdm.scale

    @property
    def sequence(self) -> int:
        """Frames of the clip the batcher adds to each batch for Eq. 13 (0: none)."""
        return self.config.sequence_frames if self.config.smooth_weight > 0 else 0

    def refit_steps(self, total: int) -> list[int]:
        """Algorithm 1: the steps before which the GPDM is refitted (rounds of equal length)."""
        r = self.config.rounds if self.config.smooth_weight > 0 else 1
        return [total * k // r for k in range(1, r)]

    def critic_steps(self, total: int) -> list[int]:
        """The steps before which the critic is fine-tuned on generated frames (`critic_refresh`)."""
        every = self.config.critic_refresh
        return list(range(every, total, every)) if every > 0 else []

    def refresh_critic(self, ds, step: int) -> dict:
        """Fine-tune the critic on `refresh_frames` frames the generator makes now of training pairs
        of `ds`, each labelled by MediaPipe's pose of it (frames where it finds no plausible person
        are left out), batches half generated, half real. Drawn from an rng seeded by the step, so
        resume is exact. Returns what happened (frames found, the critic's error before and after)."""
        from motiongen.data.poses2d import estimate_poses
        from motiongen.data.video import tensor_to_frames

        c, net = self.config, self.critic()
        draw = ds.batcher(0, 1.0, False, 1_000_003 + step)
        b = draw(0, c.refresh_frames)
        with torch.inference_mode():
            fake = torch.cat([self.render(b["ref"][i : i + 50], b["pose"][i : i + 50], b["ref_pose"][i : i + 50])
                              for i in range(0, c.refresh_frames, 50)])  # fmt: skip
        frames = tensor_to_frames(fake)
        poses, found = estimate_poses(frames, video_mode=False)
        out = {"step": step, "found": float(found.mean())}
        if found.sum() < 2:
            return out
        gen_img, gen_pose = fake[found].clone(), torch.tensor(poses[found, :, :2])
        err = lambda: float((net.pose(gen_img) - gen_pose).norm(dim=-1).mean())  # noqa: E731
        out["critic_error_px_before"] = round(err(), 3)
        net.requires_grad_(True)
        opt = torch.optim.Adam(net.parameters(), lr=c.refresh_lr, betas=(0.5, 0.999))
        g = torch.Generator().manual_seed(step)
        for k in range(c.refresh_steps):
            i = torch.randint(len(gen_img), (10,), generator=g)
            real = draw(k + 1, 10)
            pose, logits = net.forward_all(torch.cat([gen_img[i], real["target"]]))
            loss = (pose - torch.cat([gen_pose[i], real["pose"]])).abs().mean()
            if net.num_persons and net.config.identity_weight:  # C on real frames only: it stays a test of appearance
                loss = loss + net.config.identity_weight * F.cross_entropy(logits[10:], real["person"])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        net.requires_grad_(False)
        out["critic_error_px_after"] = round(err(), 3)
        return out

    def refit(self, ds) -> None:
        """Refit the GPDM on the poses the critic reads off the generator's frames of each clip of
        `ds` (a VideoDataset with poses), each driven by its real poses from its first detected frame."""
        from motiongen.data.dataset import MotionDataset
        from motiongen.data.video import frames_to_tensor

        was_training = self.training
        self.eval()
        seqs = []
        with torch.inference_mode():
            for clip, poses, found in zip(ds.clips, ds.poses, ds.detected):
                a = int(np.flatnonzero(found)[0])
                ref = frames_to_tensor(clip[a : a + 1])
                rp = torch.tensor(poses[a : a + 1, :, :2])
                out = []
                for i in range(0, len(clip), 64):
                    p = torch.tensor(poses[i : i + 64, :, :2])
                    frames = self.render(ref, p, rp)
                    out.append(self.critic().forward_all(frames)[0])
                seqs.append(F.pad(torch.cat(out), (0, 1)).numpy())  # (x, y, 0) pixels, as the real poses
        pose_ds = MotionDataset(seqs, ds.actions, ds.action_names, ds.skeleton, ds.fps, list(ds.names), ds.source)
        self.gpdm.fit(pose_ds)
        self.train(was_training)

    # ---- generation ----------------------------------------------------------------------------
    def maps(self, pose: torch.Tensor) -> torch.Tensor:
        c = self.config
        return pose_maps(pose.float(), self.bones, c.image_size, c.sigma, c.limb_width)

    @property
    def wants_background(self) -> bool:
        """Whether training batches must hold each pair's clip median ("background"), the learned plate's target."""
        return self.config.learned_plate > 0

    def render(self, ref: torch.Tensor, pose: torch.Tensor, ref_pose: torch.Tensor | None = None) -> torch.Tensor:
        """Frames (B, 3, H, W) in [-1, 1] of the person in `ref` (B, 3, H, W) in poses (B, J, 2).
        `ref` and `ref_pose` may instead hold one reference (batch 1) for every frame, as a video
        has: its maps are then drawn once, not once per frame (the same frames)."""
        return self._render(ref, pose, ref_pose)[0]

    def _render(self, ref: torch.Tensor, pose: torch.Tensor, ref_pose: torch.Tensor | None = None):
        """The frames and, with `learned_plate`, the plate the generator painted (else None)."""
        c = self.config
        B = pose.shape[0]
        full_ref = ref.expand(B, -1, -1, -1)  # a view: one reference (batch 1) serves every pose
        x = [full_ref, self.maps(pose)]
        if c.ref_pose:
            if ref_pose is None:
                raise MotionGenError("posegan: this model also needs the reference image's pose")
            x.append(self.maps(ref_pose).expand(B, -1, -1, -1))
        if c.limb_warp:
            limbs = limb_warp(ref, ref_pose.float(), pose.float(), self.limb_bones, c.limb_warp_width, c.limb_blend)[0]
            x.append(limbs)
        out = self.generator(torch.cat(x, 1))
        if c.generator == "resnet":
            return torch.tanh(out), None
        if c.limb_warp:  # three sources: the flow's warp, the moved parts, the residual (and the plate)
            flow, residual = out[:, :2], torch.tanh(out[:, 5:8])
            logits = out[:, 2:5]
            if c.plate:  # a fourth logit: the reference's person (`hole`) filled from around it
                hole = person_region(ref_pose, self.bones, ref.shape[-1])
                plate_logit = out[:, 8:9]
                if c.plate_vacated:  # held down outside the place the body left
                    plate_logit = plate_logit - 1e4 * (
                        1 - hole * (1 - person_region(pose, self.bones, ref.shape[-1], 0))
                    )
                logits = torch.cat([logits, plate_logit], 1)
            masks = torch.softmax(logits, 1)
            frame = masks[:, :1] * self._flow_warp(full_ref, flow) + masks[:, 1:2] * limbs + masks[:, 2:3] * residual
            return (frame + masks[:, 3:4] * self._plate(ref, hole) if c.plate else frame), None
        flow, mask, residual = out[:, :2], torch.sigmoid(out[:, 2:3]), torch.tanh(out[:, 3:6])
        warped = self._flow_warp(full_ref, flow)
        if c.plate:
            b = torch.sigmoid(out[:, 6:7])
            residual = b * self._plate(ref, person_region(ref_pose, self.bones, ref.shape[-1])) + (1 - b) * residual
        plate = None
        if self.config.learned_plate > 0:
            plate, b = torch.tanh(out[:, 6:9]), torch.sigmoid(out[:, 9:10])
            residual = b * plate + (1 - b) * residual
        return mask * warped + (1 - mask) * residual, plate

    @torch.no_grad()
    def _plate(self, ref: torch.Tensor, hole: torch.Tensor) -> torch.Tensor:
        """`plate`: the reference with its person's region (`hole`, from `person_region`) filled from
        around it, as `background_plate` makes it."""
        return fill_holes(ref, hole.to(ref.dtype))

    @staticmethod
    def _flow_warp(ref: torch.Tensor, flow: torch.Tensor) -> torch.Tensor:
        """`ref` (B, 3, H, W) sampled at each pixel plus `flow` (B, 2, H, W), 4 pixels per unit."""
        B, _, H, W = ref.shape
        ys, xs = torch.meshgrid(torch.linspace(-1, 1, H, device=ref.device), torch.linspace(-1, 1, W, device=ref.device),
                                indexing="ij")  # fmt: skip
        grid = torch.stack([xs, ys], -1).unsqueeze(0) + flow.permute(0, 2, 3, 1) * (2.0 / W) * 4
        return F.grid_sample(ref, grid, padding_mode="border", align_corners=True)

    @torch.inference_mode()
    def render_frames(self, ref: np.ndarray, ref_pose: np.ndarray, poses: np.ndarray, batch: int = 64,
                      mirror_average: bool = False) -> np.ndarray:  # fmt: skip
        """A video: frames (n, H, W, 3) uint8 of the person in one image `ref` (H, W, 3) uint8,
        whose pose is `ref_pose` (J, 2), in each of `poses` (n, J, 2), in batches of `batch`.

        With `mirror_average` (test-time augmentation, beyond the paper), each frame is also made
        from the mirrored image and poses, mirrored back, and the two are averaged: twice the work,
        and the result is exactly mirror-symmetric in its inputs (docs/video.md, run 14)."""
        from motiongen.data.video import tensor_to_frames

        if mirror_average:
            if self.mirror is None:
                raise MotionGenError("posegan: mirror_average needs the skeleton's left and right joints")
            from motiongen.skeleton import mirror_pose

            W = ref.shape[1]
            plain = self._frames(ref, ref_pose, poses, batch)
            flipped = self._frames(ref[:, ::-1], mirror_pose(np.asarray(ref_pose)[:, :2], self.mirror, W),
                                   mirror_pose(np.asarray(poses)[:, :, :2], self.mirror, W), batch)  # fmt: skip
            return tensor_to_frames((plain + flipped.flip(-1)) / 2)
        return tensor_to_frames(self._frames(ref, ref_pose, poses, batch))

    def _frames(self, ref: np.ndarray, ref_pose: np.ndarray, poses: np.ndarray, batch: int) -> torch.Tensor:
        """`render_frames`' frames as one tensor (n, 3, H, W) in [-1, 1]."""
        from motiongen.data.video import frames_to_tensor

        r = frames_to_tensor(np.ascontiguousarray(ref)[None])
        rp = torch.tensor(np.asarray(ref_pose)[None, :, :2], dtype=torch.float32)
        out = []
        for i in range(0, len(poses), batch):
            p = torch.tensor(poses[i : i + batch, :, :2], dtype=torch.float32)
            out.append(self.render(r, p, rp))
        return torch.cat(out)

    def generate(self, batch: dict) -> torch.Tensor:
        frame, plate = self._render(batch["ref"], batch["pose"], batch.get("ref_pose"))
        if plate is not None:  # for the learned plate's loss on this batch's fake (kept with the batch, not the model)
            batch["_plate"] = plate
        return frame

    # ---- losses --------------------------------------------------------------------------------
    def _judge(self, batch: dict, frame: torch.Tensor) -> torch.Tensor:
        return self._judge_features(batch, frame)[0]

    def _judge_features(self, batch: dict, frame: torch.Tensor) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """The discriminator's patch scores of `frame` (conditioned on the reference and the target
        pose) and its inner features (after each LeakyReLU)."""
        h, feats = torch.cat([batch["ref"], frame, self.maps(batch["pose"])], 1), []
        for layer in self.discriminator:
            h = layer(h)
            if isinstance(layer, nn.LeakyReLU):
                feats.append(h)
        return h, feats

    def discriminator_losses(self, batch: dict, fake: torch.Tensor) -> dict:
        real = self._judge(batch, batch["target"])
        fake = self._judge(batch, fake.detach())
        return {"lsgan": 0.5 * ((real - 1) ** 2).mean() + 0.5 * (fake**2).mean()}

    def critic(self) -> nn.Module:
        """The posenet of the cross-space terms: frozen and loaded once (not part of this model's
        weights), or, with `critic_refresh`, the submodule that training fine-tunes."""
        if "critic_net" in self._modules:
            return self.critic_net
        if self.__dict__.get("_critic") is None:
            self.__dict__["_critic"] = self._load_critic()
        return self.__dict__["_critic"]

    def _load_critic(self) -> nn.Module:
        from motiongen.models.registry import load_frozen

        if not self.config.critic:
            raise MotionGenError("posegan: pose_weight / identity_weight / critic_refresh need model.critic "
                                 "(a posenet checkpoint)")  # fmt: skip
        return load_frozen(self.config.critic, "PoseNet", "posegan: model.critic")[0]

    def generator_losses(self, batch: dict, fake: torch.Tensor) -> dict:
        c = self.config
        losses = {"pixel": c.pixel_weight * (fake - batch["target"]).abs().mean()}
        if c.learned_plate > 0:
            if "_plate" not in batch:
                raise MotionGenError("posegan: learned_plate's loss needs the batch that generate() made its fake of")
            plate = batch["_plate"]
            losses["plate"] = c.learned_plate * (plate - batch["background"]).abs().mean()
        if c.face_weight > 0:
            face = disc_mask(batch["pose"][:, c.face_joint], c.face_radius, fake.shape[-1])
            err = ((fake - batch["target"]).abs() * face).sum((1, 2, 3)) / (3 * face.sum((1, 2, 3))).clamp(min=1)
            losses["face"] = c.face_weight * err.mean()
        if c.ssim_weight > 0:  # on [0, 1] frames, as the metric reads uint8 ones (SSIM is not shift-invariant)
            losses["ssim"] = c.ssim_weight * (1 - ssim_index((fake + 1) / 2, (batch["target"] + 1) / 2, 1.0)).mean()
        if c.gan_weight > 0 or c.feature_weight > 0:  # one discriminator pass of the fake serves both terms
            score, feats = self._judge_features(batch, fake)
        if c.feature_weight > 0:
            with torch.no_grad():
                _, real = self._judge_features(batch, batch["target"])
            fm = sum((a - b).abs().mean() for a, b in zip(feats, real)) / len(feats)
            losses["features"] = c.feature_weight * fm
        if c.gan_weight > 0:
            losses["lsgan"] = c.gan_weight * ((score - 1) ** 2).mean()
        if c.pose_weight > 0 or c.identity_weight > 0:
            frame, target = fake, batch["pose"]
            if "mirrored" in batch:  # the critic was trained on frames as recorded: it reads these flipped back
                frame = torch.where(batch["mirrored"][:, None, None, None], fake.flip(-1), fake)
                target = batch["recorded_pose"]
            pose, logits = self.critic().forward_all(frame)
            if c.pose_weight > 0:  # Eq. 12, in units of the frame's size
                losses["pose"] = c.pose_weight * (pose - target).abs().mean() / c.image_size
            if c.identity_weight > 0:  # Eq. 15
                losses["identity"] = c.identity_weight * F.cross_entropy(logits, batch["person"])
        if c.smooth_weight > 0:  # Eq. 13: -ln p(F(G(y0, S))) per pose point, under the action's GPDM
            S = batch["seq_pose"]
            n = len(S)
            clip = self.render(batch["seq_ref"].expand(n, -1, -1, -1), S, batch["seq_ref_pose"].expand(n, -1, -1))
            pose, _ = self.critic().forward_all(clip)
            ll = self.gpdm.log_likelihood(F.pad(pose, (0, 1))[None] * self.gpdm.scale, batch["seq_action"])
            losses["smooth"] = -c.smooth_weight * ll.mean().to(fake.dtype)
        return losses

    def generator_parameters(self):
        return self.generator.parameters()

    def discriminator_parameters(self):
        return self.discriminator.parameters()
