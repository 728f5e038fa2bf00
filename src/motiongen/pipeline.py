"""A video of the person in ONE image acting an action (Huang, Xu & Ni 2019): the pose read off the
image starts a 2D pose sequence (the action's GPDM, or given 2D poses, or any 3D motion projected
onto the 2D joints), and the pose-guided GAN renders the person in each pose.

    from motiongen.pipeline import make_video
    v = make_video("person.png", "wave1", length=60)     # v.frames (T, 64, 64, 3), v.poses (T, 15, 3)

The image may be of any size and background: MediaPipe finds the person, and a square around them
(their height over `PERSON_SHARE` of its side, as a Weizmann frame shows a person, centred on
their joints' box) is cut out, padded by repeating its edge where it leaves the image, and scaled
to the model's 64x64 (`Crop` says what was done).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from motiongen import DEFAULT_VIDEO_MODEL
from motiongen.errors import MotionGenError
from motiongen.skeleton import builtin_skeleton

PERSON_SHARE = 0.66  # of a Weizmann frame's height, its person's (head to ankles, about 42 of 64 px)


@dataclass
class Crop:
    """The square cut out of the image: top-left corner and side in image pixels, and the model's size."""

    x0: float
    y0: float
    side: float
    size: int
    image_size: tuple[int, int]  # (height, width)

    def describe(self) -> str:
        h, w = self.image_size
        return (f"found a person in the {w}x{h} image; cut a {self.side:.0f}x{self.side:.0f} square at "
                f"({self.x0:.0f}, {self.y0:.0f}) and scaled it to {self.size}x{self.size}")  # fmt: skip


@dataclass
class Video:
    frames: np.ndarray  # (T, H, W, 3) uint8, generated
    poses: np.ndarray  # (T, 15, 3) the driving poses, pixels of the model's frame
    reference: np.ndarray  # (H, W, 3) uint8, the cropped input
    crop: Crop
    source: str  # where the poses came from


def crop_person(image: np.ndarray, size: int = 64, where: str = "image") -> tuple[np.ndarray, np.ndarray, Crop]:
    """The person in `image` (H, W, 3): the square crop scaled to size x size, its pose (15, 3) in
    the crop's pixels, and the crop."""
    import cv2

    from motiongen.data.poses2d import find_person

    p = find_person(image, where)
    lo, hi = p[:, :2].min(0), p[:, :2].max(0)
    height = max(hi[1] - lo[1], 1.0)
    side = height / PERSON_SHARE
    cx, cy = (lo + hi) / 2
    x0, y0 = cx - side / 2, cy - side / 2
    k = size / side
    M = np.array([[k, 0, -x0 * k], [0, k, -y0 * k]], np.float32)
    out = cv2.warpAffine(image, M, (size, size), flags=cv2.INTER_AREA if k < 1 else cv2.INTER_CUBIC,
                         borderMode=cv2.BORDER_REPLICATE)  # fmt: skip
    q = p.copy()
    q[:, :2] = (p[:, :2] - [x0, y0]) * k
    return out, q, Crop(float(x0), float(y0), float(side), size, tuple(image.shape[:2]))


def fit_to(poses: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Poses (T, 15, 3) moved and scaled so their first frame stands where `start` (15, 3) stands:
    the same pelvis, the same height (head to lowest ankle)."""

    def height(p):
        return max(float(p[5:7, 1].max() - p[8, 1]), 1e-6)

    k = height(start) / height(poses[0])
    out = (poses - poses[:1, :1]) * k + start[None, :1]
    out[..., 2] = 0
    return out.astype(np.float32)


def make_video(
    image: str | Path | np.ndarray,
    action: str | None = None,
    length: int | None = None,
    seed: int = 0,
    poses: str | Path | None = None,
    motion: str | Path | None = None,
    video_checkpoint: str = DEFAULT_VIDEO_MODEL,
    motion_checkpoint: str = "gpdm_weizmann",
    mirror_average: bool = False,
) -> Video:
    """The person in `image` acting `action` for `length` frames (default 60; poses from the motion
    checkpoint's GPDM, started at their pose), or following a poses file or a 3D motion file
    instead (its first `length` frames; default: all). `mirror_average`: each frame also made
    mirrored and the two averaged (`PoseGAN.render_frames`; twice the work)."""
    from motiongen.data import load_motions
    from motiongen.models.registry import load_checkpoint

    where = str(image) if not isinstance(image, np.ndarray) else "image"
    from motiongen.data.video import read_image

    img = read_image(Path(image)) if not isinstance(image, np.ndarray) else image
    if img.ndim != 3 or img.shape[-1] != 3:
        raise MotionGenError(f"{where}: expected an RGB image, got shape {img.shape}")
    gan, meta = load_checkpoint(video_checkpoint)
    if meta["data"].get("modality") != "video":
        raise MotionGenError(f"{video_checkpoint}: not a video model")
    size = gan.config.image_size
    if poses is not None and motion is not None:
        raise MotionGenError("give --poses or --motion, not both")
    # check the driving input before the (slower) person search
    if poses is not None:
        mf = load_motions(poses)
        if mf.skeleton.name != "mediapipe15":
            raise MotionGenError(f"{poses}: poses on {mf.skeleton.name}, not the 2D joints (mediapipe15)")
        drive, source = mf.motion[0, : mf.lengths[0]], str(poses)
    elif motion is not None:
        from motiongen.skeleton.projection import project_to_2d

        mf = load_motions(motion)
        try:
            drive = project_to_2d(mf.motion[0, : mf.lengths[0]], mf.skeleton, size)
        except MotionGenError as e:
            raise MotionGenError(f"{motion}: {e}") from None
        source = f"{motion} (projected)"
    else:
        from motiongen.api import load_pretrained

        gen = load_pretrained(motion_checkpoint)
        label = gen.action_indices([action or ""])
        drive, source = None, f"{motion_checkpoint}, action {gen.action_names[label[0]]}"
    ref, ref_pose, crop = crop_person(img, size, where)
    if drive is None:
        start = (ref_pose - ref_pose[:1]).astype(np.float32)
        drive = gen.sample_labels(label, length or 60, seed, initial_pose=start)[0] + ref_pose[:1]
    else:
        drive = fit_to(drive[:length] if length else drive, ref_pose)
    frames = gan.render_frames(ref, ref_pose, drive.astype(np.float32), mirror_average=mirror_average)
    return Video(frames, drive.astype(np.float32), ref, crop, source)


def pose_images(poses: np.ndarray, size: int) -> np.ndarray:
    """Poses (T, 15, 3) drawn as images (T, size, size, 3): limbs coloured by side on white."""
    from motiongen.models.posegan import pose_maps

    sk = builtin_skeleton("mediapipe15")
    bones = sk.bones
    maps = pose_maps(torch.tensor(poses[:, :, :2]), bones, size, 1.0, 0.7).numpy()[:, sk.num_joints :]
    left = {a for a, _ in sk.mirror_pairs}
    right = {b for _, b in sk.mirror_pairs}
    colour = np.array(
        [[31, 119, 180] if j in left else [214, 39, 40] if j in right else [40, 40, 40] for _, j in bones]
    )
    strength = maps.max(1)  # (T, H, W)
    which = maps.argmax(1)
    img = 255 - strength[..., None] * (255 - colour[which])
    return img.clip(0, 255).astype(np.uint8)


def side_by_side(video: Video) -> np.ndarray:
    """(T, H, 2W, 3): the driving pose beside the generated frame."""
    return np.concatenate([pose_images(video.poses, video.frames.shape[1]), video.frames], 2)
