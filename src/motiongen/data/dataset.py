"""The one dataset type every reader returns: clips of joint positions with action labels."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motiongen.errors import MotionGenError
from motiongen.skeleton import Skeleton


def action_key(name: str) -> str:
    """How an action name is matched everywhere (`--action`, labels, motion files): case and
    surrounding space ignored, ' ' and '_' alike."""
    return str(name).strip().lower().replace(" ", "_")


@dataclass
class MotionDataset:
    """Variable-length clips of positions, each (T_i, J, 3) float32, with an action index each.

    A dataset reports its own facts (`facts`: joints, classes, skeleton, modality, ...), which a
    model is sized from and a checkpoint records, and supplies its training batches (`batcher`);
    a dataset of another modality (video frames, 2D poses) offers the same two methods.
    """

    @property
    def modality(self) -> str:
        """What kind of data the clips are: 3D joints, or 2D image-plane poses stored as (x, y, 0)."""
        return "joints2d" if self.skeleton.dims == 2 else "joints3d"

    clips: list[np.ndarray]
    actions: np.ndarray  # (N,) int64, index into action_names
    action_names: list[str]
    skeleton: Skeleton
    fps: float
    names: list[str] = field(default_factory=list)  # clip ids, e.g. file stems
    source: str = ""
    skipped: list[tuple[str, str]] = field(default_factory=list)  # (file, reason) of skipped clips
    # finer labels inside the actions, where the data has them (HumanAct12's 34 sub-classes):
    # subactions (N,) index into subaction_names, each of which belongs to one action (subaction_parents)
    subactions: np.ndarray | None = None
    subaction_names: list[str] = field(default_factory=list)
    subaction_parents: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.actions = np.asarray(self.actions, dtype=np.int64)
        if len(self.clips) != len(self.actions):
            raise MotionGenError(f"{self.source}: {len(self.clips)} clips but {len(self.actions)} labels")
        if self.subactions is not None:
            self.subactions = np.asarray(self.subactions, dtype=np.int64)
            parents = np.asarray(self.subaction_parents, dtype=np.int64)
            if (
                len(self.subactions) != len(self.actions)
                or len(parents) != len(self.subaction_names)
                or not np.all((self.subactions >= 0) & (self.subactions < len(parents)))
                or not np.array_equal(parents[self.subactions], self.actions)
            ):
                raise MotionGenError(f"{self.source}: sub-action labels do not match the clips' actions")
        if not self.names:
            self.names = [str(i) for i in range(len(self.clips))]

    def __len__(self) -> int:
        return len(self.clips)

    def __getitem__(self, i: int) -> tuple[np.ndarray, int]:
        return self.clips[i], int(self.actions[i])

    @property
    def num_classes(self) -> int:
        return len(self.action_names)

    @property
    def lengths(self) -> np.ndarray:
        return np.array([len(c) for c in self.clips], dtype=np.int64)

    @property
    def num_frames(self) -> int:
        return int(self.lengths.sum())

    def facts(self) -> dict:
        """What a model is built from and a checkpoint's config.json records about the data."""
        facts = {
            "modality": self.modality,
            "num_joints": self.skeleton.num_joints,
            "num_classes": self.num_classes,
            "action_names": list(self.action_names),
            "skeleton": self.skeleton.to_dict(),
            "fps": self.fps,
            "source": Path(self.source).name,
        }
        if self.subactions is not None:  # each sub-action: its action and how many clips it has
            counts = np.bincount(self.subactions, minlength=len(self.subaction_names))
            facts["subactions"] = [{"name": n, "action": int(p), "clips": int(c)}
                                   for n, p, c in zip(self.subaction_names, self.subaction_parents, counts)]  # fmt: skip
        return facts

    def batcher(self, length: int, scale: float, mirror: bool, seed: int, device: str = "cpu", pad_mask: bool = False,
                chain_clips: bool = False, chain_blend: int = 8, inner_starts: float = 0.0):  # fmt: skip
        """The training batches: random windows of `length` frames (`data.batching.WindowBatcher`)."""
        from motiongen.data.batching import WindowBatcher

        return WindowBatcher(self.clips, self.actions, self.skeleton, length, scale, 0.5 if mirror else 0.0,
                             seed, device, pad_mask, chain_clips, chain_blend, inner_starts,
                             self.subactions)  # fmt: skip

    def class_counts(self) -> np.ndarray:
        return np.bincount(self.actions, minlength=self.num_classes)

    def action_index(self, name: str) -> int:
        """Index of an action by name (case-insensitive, '_' and ' ' alike) or by number."""
        key = action_key(name)
        for i, n in enumerate(self.action_names):
            if action_key(n) == key:
                return i
        if key.isdigit() and int(key) < self.num_classes:
            return int(key)
        raise MotionGenError(f"unknown action {name!r}: choose from {', '.join(self.action_names)}")

    def subset(self, index: np.ndarray | list[int]) -> MotionDataset:
        index = list(index)
        return MotionDataset(
            clips=[self.clips[i] for i in index],
            actions=self.actions[index],
            action_names=self.action_names,
            skeleton=self.skeleton,
            fps=self.fps,
            names=[self.names[i] for i in index],
            source=self.source,
            subactions=None if self.subactions is None else self.subactions[index],
            subaction_names=self.subaction_names,
            subaction_parents=self.subaction_parents,
        )

    def summary(self) -> dict:
        lengths = self.lengths
        edges = [0, 16, 32, 60, 100, 200, 400, 800, 1600, 10**9]
        hist = np.histogram(lengths, bins=edges)[0] if len(lengths) else np.zeros(len(edges) - 1, int)
        return {
            "source": self.source,
            "clips": len(self),
            "frames": self.num_frames,
            "skeleton": self.skeleton.name,
            "joints": self.skeleton.num_joints,
            "fps": self.fps,
            "classes": {n: int(c) for n, c in zip(self.action_names, self.class_counts())},
            "length_min": int(lengths.min()) if len(lengths) else 0,
            "length_max": int(lengths.max()) if len(lengths) else 0,
            "length_histogram": {
                (f"{a}-{b - 1}" if b < 10**9 else f">={a}"): int(h) for a, b, h in zip(edges[:-1], edges[1:], hist)
            },
            "skipped": len(self.skipped),
        }


def check_motion(x: np.ndarray, num_joints: int, where: str) -> np.ndarray:
    """Validate one clip (T, J, 3) and return it as float32; `where` names the file in errors."""
    if not isinstance(x, np.ndarray) or not (np.issubdtype(x.dtype, np.floating) or np.issubdtype(x.dtype, np.integer)):
        raise MotionGenError(f"{where}: not an array of real numbers (dtype {getattr(x, 'dtype', type(x).__name__)})")
    if x.ndim != 3 or x.shape[2] != 3:
        raise MotionGenError(f"{where}: expected shape (T, {num_joints}, 3), got {tuple(x.shape)}")
    if x.shape[1] != num_joints:
        raise MotionGenError(f"{where}: has {x.shape[1]} joints, the skeleton has {num_joints}")
    if x.shape[0] == 0:
        raise MotionGenError(f"{where}: has no frames")
    with np.errstate(over="ignore"):
        x = x.astype(np.float32) if x.dtype != np.float32 else x
    if not np.isfinite(x).all():  # after the cast: 1e300 in float64 is Inf in float32
        bad = int((~np.isfinite(x)).any(axis=(1, 2)).argmax())
        raise MotionGenError(f"{where}: contains NaN or Inf, or values beyond float32 (first at frame {bad})")
    return x


def load_npy_clip(path: str | Path, num_joints: int) -> np.ndarray:
    """Read one (T, J, 3) .npy clip, refusing pickles, truncated files and bad values."""
    try:
        with open(path, "rb") as fh:
            magic = fh.read(6)
    except FileNotFoundError:
        raise MotionGenError(f"{path}: file not found") from None
    except OSError as e:
        raise MotionGenError(f"{path}: cannot read ({e.strerror or e})") from None
    if magic != b"\x93NUMPY":
        raise MotionGenError(f"{path}: not a .npy array file (no NumPy header; a text, BVH or other file?)")
    try:
        x = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise MotionGenError(f"{path}: file not found") from None
    except (ValueError, OSError, EOFError) as e:
        raise MotionGenError(f"{path}: not a readable .npy array ({str(e).splitlines()[0][:120]})") from None
    return check_motion(x, num_joints, str(path))
