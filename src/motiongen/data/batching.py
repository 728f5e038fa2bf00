"""Training batches of 3D joint data: random windows, root-offset, optionally mirrored; optionally
windows that run on past a clip's end into other clips of the same action (`chain_clips`)."""

from __future__ import annotations

import numpy as np
import torch

from motiongen.data.transforms import crop_or_pad, mirror, root_offset
from motiongen.errors import MotionGenError
from motiongen.skeleton import Skeleton

CHAIN_CANDIDATES = 4  # a chained clip goes on into one of this many same-action clips: those whose start is nearest


def chain_successors(
    clips: list[np.ndarray], actions: np.ndarray, root: int, k: int = CHAIN_CANDIDATES
) -> list[np.ndarray]:
    """For each clip, the indices of the k clips of its action (itself included) whose first body
    pose (root-centred) is nearest its last one: the motion-graph rule (Kovar et al. 2002) for which
    clips can follow it with the least blending."""
    starts = np.stack([(c[0] - c[0, root]).ravel() for c in clips])
    ends = np.stack([(c[-1] - c[-1, root]).ravel() for c in clips])
    out = []
    for i in range(len(clips)):
        same = np.flatnonzero(actions == actions[i])
        d = np.linalg.norm(starts[same] - ends[i], axis=1)
        out.append(same[np.argsort(d, kind="stable")[:k]])
    return out


def blend_into(a: np.ndarray, b: np.ndarray, frames: int, root: int, up: np.ndarray) -> np.ndarray:
    """Clip b (T, J, 3) moved to continue from a's last frame: `frames` transition frames that
    interpolate the root-centred body and the root's height from a's last pose to b's first, then
    b itself, shifted horizontally so its root starts where a's ended."""
    last, first = a[-1], b[0]
    shift = last[root] - first[root]
    shift = shift - (shift @ up) * up  # horizontal only: b keeps its own floor height
    w = (np.arange(1, frames + 1) / (frames + 1))[:, None, None]
    body = (1 - w) * (last - last[root]) + w * (first - first[root])
    height = (1 - w) * (last[root] @ up) + w * (first[root] @ up)
    level = last[root] - (last[root] @ up) * up + height * up  # (frames, 1, 3) broadcast below
    return np.concatenate([body + level, b + shift], axis=0)


INNER_MIN_FRAMES = 8  # an inner start leaves at least this many of its clip's frames (two tokens)


class WindowBatcher:
    """Random windows of `length` frames (padded if shorter), root-offset, optionally mirrored.

    `batcher(step, batch_size, rank, world)` draws the global batch from an rng seeded by
    (seed, step), so a resumed run gets the batches an uninterrupted one would, and under torchrun
    each process takes its slice of the same global batch: {"motion": (B, L, J, 3), "action": (B,)},
    and with `pad_mask` also "mask" (B, L) bool, True on the clip's own frames.

    With `inner_starts` p, a share p of the windows start at a random frame of their clip, up to
    INNER_MIN_FRAMES before its end (a short clip included, which otherwise always starts at its
    first frame), padded and masked after it: windows that start seated or mid-step, as a long
    motion's later windows do (docs/experiments.md, MotionFlow item 22). Needs `pad_mask`.

    With `chain_clips` a window that runs past its clip's end is not padded: it goes on into a clip
    of the same action (one of the CHAIN_CANDIDATES whose start is nearest, `chain_successors`)
    through `chain_blend` interpolated frames (`blend_into`), and so on, so a model sees what follows
    the end of an action: the action again. Every frame is then real (the mask is all True).
    """

    def __init__(
        self, clips: list[np.ndarray], actions: np.ndarray, skeleton: Skeleton, length: int, scale: float,
        mirror_prob: float, seed: int, device: str = "cpu", pad_mask: bool = False, chain_clips: bool = False,
        chain_blend: int = 8, inner_starts: float = 0.0, subactions: np.ndarray | None = None,
    ):  # fmt: skip
        self.clips = [c * scale for c in clips]
        self.actions, self.subactions = actions, subactions
        self.skeleton, self.length, self.mirror_prob = skeleton, length, mirror_prob
        self.seed, self.device, self.pad_mask = seed, device, pad_mask
        self.chain_blend = chain_blend
        if not 0 <= inner_starts <= 1 or (inner_starts and (not pad_mask or chain_clips)):
            raise MotionGenError(f"data.inner_starts must be in 0..1, with pad_mask and without chain_clips "
                                 f"(got {inner_starts})")  # fmt: skip
        self.inner_starts = inner_starts
        self.successors = chain_successors(self.clips, actions, skeleton.root) if chain_clips else None
        self.up = np.asarray(skeleton.up, dtype=np.float64)

    def chained_window(self, i: int, rng: np.random.Generator) -> np.ndarray:
        """A window of clip i from the start crop_or_pad would take, run on through chained clips."""
        clip = self.clips[i]
        start = int(rng.integers(0, max(len(clip) - self.length, 0) + 1))
        seq = clip[start:]
        while len(seq) < self.length:
            i = int(self.successors[i][rng.integers(len(self.successors[i]))])
            seq = np.concatenate([seq, blend_into(seq, self.clips[i], self.chain_blend, self.skeleton.root, self.up)])
        return seq[: self.length]

    def __call__(self, step: int, batch_size: int, rank: int = 0, world: int = 1) -> dict[str, torch.Tensor]:
        rng = np.random.default_rng([self.seed, step])
        index = rng.integers(0, len(self.clips), batch_size)
        windows, own, mirrored = [], [], []
        for i in index:
            clip = self.clips[i]
            if self.inner_starts and rng.random() < self.inner_starts:  # drawn only when on: old runs replay
                start = int(rng.integers(0, max(len(clip) - INNER_MIN_FRAMES, 0) + 1))
                clip = clip[start:]
                w = crop_or_pad(clip[: self.length], self.length, rng)
            else:
                w = self.chained_window(i, rng) if self.successors else crop_or_pad(clip, self.length, rng)
            own.append(self.length if self.successors else len(clip))
            w = root_offset(w, self.skeleton.root)
            flip = bool(self.mirror_prob and rng.random() < self.mirror_prob)
            if flip:
                w = mirror(w, self.skeleton)
            windows.append(w)
            mirrored.append(flip)
        lo, hi = rank * batch_size // world, (rank + 1) * batch_size // world
        motion = torch.as_tensor(np.stack(windows[lo:hi]), dtype=torch.float32, device=self.device)
        batch = {"motion": motion, "action": torch.as_tensor(self.actions[index[lo:hi]], device=self.device)}
        if self.mirror_prob:  # which windows were mirrored (a model may be told: MotionFlow's `mirror_flag`)
            batch["mirrored"] = torch.as_tensor(mirrored[lo:hi], dtype=torch.long, device=self.device)
        if self.subactions is not None:
            batch["subaction"] = torch.as_tensor(self.subactions[index[lo:hi]], device=self.device)
        if self.pad_mask:  # which frames are the clip's own, not padding that repeats its last pose
            real = np.minimum(own[lo:hi], self.length)
            batch["mask"] = torch.as_tensor(np.arange(self.length)[None] < real[:, None], device=self.device)
        return batch
