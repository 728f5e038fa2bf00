"""Training batches of 3D joint data: random windows, root-offset, optionally mirrored."""

from __future__ import annotations

import numpy as np
import torch

from motiongen.data.transforms import crop_or_pad, mirror, root_offset
from motiongen.skeleton import Skeleton


class WindowBatcher:
    """Random windows of `length` frames (padded if shorter), root-offset, optionally mirrored.

    `batcher(step, batch_size, rank, world)` draws the global batch from an rng seeded by
    (seed, step), so a resumed run gets the batches an uninterrupted one would, and under torchrun
    each process takes its slice of the same global batch: {"motion": (B, L, J, 3), "action": (B,)},
    and with `pad_mask` also "mask" (B, L) bool, True on the clip's own frames.
    """

    def __init__(
        self, clips: list[np.ndarray], actions: np.ndarray, skeleton: Skeleton, length: int, scale: float,
        mirror_prob: float, seed: int, device: str = "cpu", pad_mask: bool = False,
    ):  # fmt: skip
        self.clips = [c * scale for c in clips]
        self.actions = actions
        self.skeleton, self.length, self.mirror_prob = skeleton, length, mirror_prob
        self.seed, self.device, self.pad_mask = seed, device, pad_mask

    def __call__(self, step: int, batch_size: int, rank: int = 0, world: int = 1) -> dict[str, torch.Tensor]:
        rng = np.random.default_rng([self.seed, step])
        index = rng.integers(0, len(self.clips), batch_size)
        windows = []
        for i in index:
            w = root_offset(crop_or_pad(self.clips[i], self.length, rng), self.skeleton.root)
            if self.mirror_prob and rng.random() < self.mirror_prob:
                w = mirror(w, self.skeleton)
            windows.append(w)
        lo, hi = rank * batch_size // world, (rank + 1) * batch_size // world
        motion = torch.as_tensor(np.stack(windows[lo:hi]), dtype=torch.float32, device=self.device)
        batch = {"motion": motion, "action": torch.as_tensor(self.actions[index[lo:hi]], device=self.device)}
        if self.pad_mask:  # which frames are the clip's own, not padding that repeats its last pose
            real = np.minimum([len(self.clips[i]) for i in index[lo:hi]], self.length)
            batch["mask"] = torch.as_tensor(np.arange(self.length)[None] < real[:, None], device=self.device)
        return batch
