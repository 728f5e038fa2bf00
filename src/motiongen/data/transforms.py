"""Clip transforms: the protocol's crop/pad/root-offset, normalisation statistics, mirroring."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motiongen.skeleton import Skeleton


def crop_or_pad(clip: np.ndarray, length: int, rng: np.random.Generator) -> np.ndarray:
    """A random window of `length` frames, or the clip padded by repeating its last pose (PROTOCOL §2.2)."""
    T = len(clip)
    if T >= length:
        start = int(rng.integers(0, T - length + 1))
        return clip[start : start + length]
    return np.concatenate([clip, np.repeat(clip[-1:], length - T, axis=0)], axis=0)


def root_offset(clip: np.ndarray, root: int = 0) -> np.ndarray:
    """Subtract the root joint's position in the first frame from every joint of every frame (§2.3)."""
    return clip - clip[:1, root : root + 1]


def prepare_clip(
    clip: np.ndarray, length: int, rng: np.random.Generator, scale: float = 1.0, root: int = 0
) -> np.ndarray:
    """PROTOCOL §2: scale (CMU: 1/20), crop or pad to `length`, then root offset. (T, J, 3) -> (L, J, 3)."""
    x = crop_or_pad(clip, length, rng)
    return root_offset(x * scale if scale != 1 else x, root)  # scaled after the crop: the same values, less work


def prepare_batch(
    clips: list[np.ndarray], length: int, rng: np.random.Generator, scale: float = 1.0, root: int = 0
) -> np.ndarray:
    """prepare_clip for each clip, stacked to (N, L, J, 3) float32; one draw of the rng per clip."""
    return np.stack([prepare_clip(c, length, rng, scale, root) for c in clips]).astype(np.float32)


@dataclass
class NormStats:
    """Per-coordinate mean and std (J, 3) over all frames of root-offset clips."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, clips: list[np.ndarray], root: int = 0, eps: float = 1e-4) -> NormStats:
        frames = np.concatenate([root_offset(c, root) for c in clips], axis=0)
        return cls(frames.mean(0).astype(np.float32), np.maximum(frames.std(0), eps).astype(np.float32))

    def normalize(self, x: np.ndarray) -> np.ndarray:
        return (x - self.mean) / self.std

    def denormalize(self, x: np.ndarray) -> np.ndarray:
        return x * self.std + self.mean


def lateral_axis(skeleton: Skeleton) -> int:
    """The data axis most perpendicular to the skeleton's up axis (mirroring flips it)."""
    up = np.abs(np.asarray(skeleton.up, dtype=float))
    return int(np.argsort(up)[0]) if up.max() > 0 else 0


def mirror(clip: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Left/right mirror image (..., J, 3): reflect a horizontal axis and swap paired joints."""
    out = clip[..., skeleton.mirror_permutation, :].copy()
    out[..., lateral_axis(skeleton)] *= -1
    return out
