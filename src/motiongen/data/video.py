"""Video data (`modality: video`): clips of RGB frames with their action, person and 2D poses.

Readers: the Weizmann strips (`clips.csv` + one PNG strip per clip, frame i in columns
64i..64(i+1)), a folder of frames (one clip, in name order), and a video file (.mp4, .avi, .mov,
.mkv, .webm, .gif) through imageio-ffmpeg. Poses (the `mediapipe15` skeleton, pixels of the
frames) come from `data.poses2d.clip_poses`, cached per clip on the frames' content.

Weizmann does not record who performs a clip; `weizmann_persons.csv` beside this file is our
table of clip -> person, made by looking at the clips' frames (docs/formats.md says how), and
`WEIZMANN_TEST_PERSONS` are the people held out of training (the persons' split). For choosing
between settings without touching them, `SPLITS` adds two validation folds inside the training
persons (sorted, every other one: `val-fold0` and `val-fold1`, each trained on `train-foldK`, the
training persons outside it).
"""

from __future__ import annotations

import csv
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motiongen.errors import MotionGenError
from motiongen.skeleton import builtin_skeleton, mirror_pose

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".gif")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp")
WEIZMANN_TILE = 64
WEIZMANN_FPS = 25.0
WEIZMANN_TEST_PERSONS = ("p02", "p04", "p06")  # never in training: 12 clips, all four actions each
SPLITS = ("train", "test", "all", "train-fold0", "val-fold0", "train-fold1", "val-fold1")
MAX_FRAMES = 20_000  # frames of one clip (13 min at 25 fps): more is refused, not allocated


@dataclass
class VideoDataset:
    """Clips of frames (T_i, H, W, 3) uint8, one action and one person each; `poses[i]` (T_i, J, 3)
    in the frames' pixels (x, y, 0) and `detected[i]` (T_i,) once read (`with_poses`)."""

    modality = "video"

    clips: list[np.ndarray]
    actions: np.ndarray
    action_names: list[str]
    persons: list[str]
    fps: float
    names: list[str] = field(default_factory=list)
    source: str = ""
    files: list[str] = field(default_factory=list)  # the file each clip came from
    poses: list[np.ndarray] | None = None
    detected: list[np.ndarray] | None = None
    skipped: list[tuple[str, str]] = field(default_factory=list)  # (file, why) of clips left out

    def __post_init__(self) -> None:
        self.actions = np.asarray(self.actions, dtype=np.int64)
        n = len(self.clips)
        if not (len(self.actions) == len(self.persons) == n):
            raise MotionGenError(f"{self.source}: {n} clips, {len(self.actions)} actions, {len(self.persons)} persons")
        self.names = self.names or [str(i) for i in range(n)]
        self.files = self.files or [""] * n

    def __len__(self) -> int:
        return len(self.clips)

    @property
    def skeleton(self):
        return builtin_skeleton("mediapipe15")

    @property
    def frame_size(self) -> tuple[int, int]:
        """(height, width) of every frame (a dataset's frames share one size)."""
        return tuple(self.clips[0].shape[1:3]) if self.clips else (0, 0)

    @property
    def lengths(self) -> np.ndarray:
        return np.array([len(c) for c in self.clips], dtype=np.int64)

    @property
    def person_names(self) -> list[str]:
        return sorted(set(self.persons))

    def facts(self) -> dict:
        """What a model is built from and a checkpoint records: frames, joints, classes, persons."""
        h, w = self.frame_size
        return {
            "modality": self.modality,
            "frame_size": [h, w],
            "num_joints": self.skeleton.num_joints,
            "num_classes": len(self.action_names),
            "action_names": list(self.action_names),
            "persons": self.person_names,
            "skeleton": self.skeleton.to_dict(),
            "fps": self.fps,
            "source": Path(self.source).name,
        }

    def summary(self) -> dict:
        lengths = self.lengths
        h, w = self.frame_size
        out = {
            "source": self.source,
            "modality": self.modality,
            "clips": len(self),
            "frames": int(lengths.sum()),
            "frame_size": f"{w}x{h}",
            "fps": self.fps,
            "classes": {
                n: int(c)
                for n, c in zip(self.action_names, np.bincount(self.actions, minlength=len(self.action_names)))
            },
            "persons": {p: self.persons.count(p) for p in self.person_names},
            "length_min": int(lengths.min()) if len(lengths) else 0,
            "length_max": int(lengths.max()) if len(lengths) else 0,
        }
        if self.detected is not None:
            det = np.concatenate(self.detected)
            out["pose_detection_rate"] = round(float(det.mean()), 4)
            out["pose_detection_rate_per_class"] = {
                n: round(float(np.concatenate([d for d, c in zip(self.detected, self.actions) if c == a]).mean()), 4)
                for a, n in enumerate(self.action_names) if (self.actions == a).any()
            }  # fmt: skip
            out["skipped"] = [f"{f}: {why}" for f, why in self.skipped]
        return out

    def split(self, which: str) -> VideoDataset:
        """The persons' split: 'train' (people not in WEIZMANN_TEST_PERSONS), 'test', 'all', or a
        validation fold inside the training persons: 'val-foldK' (K = 0, 1: every other training
        person, sorted) and 'train-foldK' (the training persons outside it)."""
        if which == "all":
            return self
        if which not in SPLITS:
            raise MotionGenError(f"split {which!r}: choose {', '.join(SPLITS)}")
        train = sorted({p for p in self.persons if p not in WEIZMANN_TEST_PERSONS})
        if which in ("train", "test"):
            keep = train if which == "train" else [p for p in self.persons if p in WEIZMANN_TEST_PERSONS]
        else:
            fold = train[int(which[-1]) :: 2]
            keep = fold if which.startswith("val") else [p for p in train if p not in fold]
        return self.persons_subset(keep, f"the {which} persons")

    @staticmethod
    def trained_on(which: str) -> str:
        """The split a model measured on `which` (test or val-foldK) is trained on."""
        if which == "test":
            return "train"
        if which in SPLITS and which.startswith("val-"):
            return which.replace("val-", "train-")
        raise MotionGenError(f"split {which!r} is not one a model is measured on: choose test, val-fold0 or val-fold1")

    def persons_subset(self, persons, what: str = "") -> VideoDataset:
        """The clips of the given persons (a validation fold inside the training persons, say)."""
        wanted = set(persons)
        keep = [i for i, p in enumerate(self.persons) if p in wanted]
        if not keep:
            raise MotionGenError(f"{self.source}: no clip of {what or 'persons ' + ', '.join(sorted(wanted))}")
        pick = lambda xs: None if xs is None else [xs[i] for i in keep]  # noqa: E731
        return VideoDataset([self.clips[i] for i in keep], self.actions[keep], self.action_names, pick(self.persons),
                            self.fps, pick(self.names), self.source, pick(self.files), pick(self.poses),
                            pick(self.detected), list(self.skipped))  # fmt: skip

    def with_poses(self, progress: bool = True, **settings) -> VideoDataset:
        """The clips with their 2D poses read (MediaPipe, cached per clip); a clip in which no
        frame gives a plausible pose is dropped and listed in `skipped` (never silently)."""
        from motiongen.data.poses2d import clip_poses

        poses, detected, keep = [], [], []
        for i, clip in enumerate(self.clips):
            try:
                p, d = clip_poses(clip, where=self.names[i], **settings)
            except MotionGenError as e:
                if len(self) == 1:
                    raise
                self.skipped.append((self.files[i] or self.names[i], str(e)))
                continue
            poses.append(p)
            detected.append(d)
            keep.append(i)
            if progress:
                print(f"\rposes: {i + 1}/{len(self)} clips", end="", flush=True, file=sys.stderr)
        if progress:
            print(file=sys.stderr)
        if not keep:
            raise MotionGenError(f"{self.source}: no clip gives a plausible pose")
        pick = lambda xs: [xs[i] for i in keep]  # noqa: E731
        self.clips, self.actions, self.persons = pick(self.clips), self.actions[keep], pick(self.persons)
        self.names, self.files = pick(self.names), pick(self.files)
        self.poses, self.detected = poses, detected
        return self

    def pose_dataset(self):
        """The 2D poses as a MotionDataset (skeleton mediapipe15): what a pose model trains on."""
        from motiongen.data.dataset import MotionDataset

        if self.poses is None:
            self.with_poses()
        return MotionDataset([p.astype(np.float32) for p in self.poses], self.actions, self.action_names,
                             self.skeleton, self.fps, list(self.names), self.source, list(self.skipped))  # fmt: skip

    def batcher(self, length: int, scale: float, mirror: bool, seed: int, device: str = "cpu", *_, clip_frames: int = 0,
                sequence: int = 0, background: bool = False, **__):  # fmt: skip
        """Training pairs for a pose-guided image model: per item, a reference frame and a target
        frame of the same clip (both with a detected pose), their poses, action and person; images
        (B, 3, H, W) in [-1, 1]. With `mirror`, half the pairs are mirrored left-right, both frames
        and both poses (x -> W - x, left and right joints swapped): "mirrored" (B,) says which, and
        "recorded_pose" holds the target poses as recorded, for a critic that reads the frame
        flipped back. With `clip_frames` (a video classifier's), windows of that many
        consecutive frames instead, flipped left-right half the time: "clip" (B, T, 3, H, W). With
        `sequence` (the GAN's GP smoothness term), each batch also holds one clip's `sequence`
        consecutive poses from one reference frame: "seq_ref" (1, 3, H, W), "seq_ref_pose" (1, J, 2),
        "seq_pose" (sequence, J, 2), "seq_action" (1,). With `background`, "background" (B, 3, H, W):
        the median of each pair's clip's frames, the wall wherever the person moves (mirrored with its
        pair). Drawn from an rng seeded by (seed, step), so resume is exact."""
        import torch

        if clip_frames:
            return self._clip_batcher(clip_frames, seed, device)
        if self.poses is None:
            raise MotionGenError(f"{self.source}: read the poses first (with_poses)")
        good = [np.flatnonzero(d) for d in self.detected]
        perm = self.skeleton.mirror_permutation
        medians = [np.median(c, 0).round().astype(np.uint8) for c in self.clips] if background else None

        def batch(step: int, batch_size: int, rank: int = 0, world: int = 1) -> dict:
            rng = np.random.default_rng([seed, step, rank])
            ci = rng.integers(0, len(self), batch_size)
            ref, tgt, pose, ref_pose = [], [], [], []
            for c in ci:
                a, b = rng.choice(good[c], 2)
                ref.append(self.clips[c][a])
                tgt.append(self.clips[c][b])
                pose.append(self.poses[c][b, :, :2])
                ref_pose.append(self.poses[c][a, :, :2])
            ref, tgt, pose, ref_pose = np.stack(ref), np.stack(tgt), np.stack(pose), np.stack(ref_pose)
            extra = {}
            wall = np.stack([medians[c] for c in ci]) if background else None
            if mirror:  # drawn after the pairs, so a recipe without mirroring replays as before
                flip = rng.random(batch_size) < 0.5
                width = tgt.shape[2]
                extra = {"mirrored": torch.tensor(flip, device=device),
                         "recorded_pose": torch.tensor(pose, dtype=torch.float32, device=device)}  # fmt: skip
                ref[flip], tgt[flip] = ref[flip][:, :, ::-1], tgt[flip][:, :, ::-1]
                if background:
                    wall[flip] = wall[flip][:, :, ::-1]
                pose[flip] = mirror_pose(pose[flip], perm, width)
                ref_pose[flip] = mirror_pose(ref_pose[flip], perm, width)
            return {
                "ref": frames_to_tensor(ref).to(device),
                "target": frames_to_tensor(tgt).to(device),
                "pose": torch.tensor(pose, dtype=torch.float32, device=device),
                "ref_pose": torch.tensor(ref_pose, dtype=torch.float32, device=device),
                **extra,
                **({"background": frames_to_tensor(wall).to(device)} if background else {}),
                **self._labels(ci, device),
                **(self._sequence(rng, sequence, device) if sequence else {}),
            }

        return batch

    def _sequence(self, rng: np.random.Generator, frames: int, device: str) -> dict:
        """One clip's `frames` consecutive poses (from a start where all are detected, where the
        clip has one) and a detected reference frame of the same clip."""
        import torch

        c = int(rng.integers(0, len(self)))
        n, found = len(self.clips[c]), self.detected[c]
        every = range(max(1, n - frames + 1))
        starts = [s for s in every if found[s : s + frames].all()] or list(every)
        s = int(rng.choice(starts))
        idx = np.minimum(np.arange(s, s + frames), n - 1)
        a = int(rng.choice(np.flatnonzero(found)))
        return {
            "seq_ref": frames_to_tensor(self.clips[c][a : a + 1]).to(device),
            "seq_ref_pose": torch.tensor(self.poses[c][a : a + 1, :, :2], dtype=torch.float32, device=device),
            "seq_pose": torch.tensor(self.poses[c][idx, :, :2], dtype=torch.float32, device=device),
            "seq_action": torch.tensor(self.actions[c : c + 1], device=device),
        }

    def _labels(self, ci: np.ndarray, device: str) -> dict:
        """The action and person index (into `person_names`) of clips `ci`, as a batch's tensors."""
        import torch

        person_index = {p: i for i, p in enumerate(self.person_names)}
        return {"action": torch.tensor(self.actions[ci], device=device),
                "person": torch.tensor([person_index[self.persons[c]] for c in ci], device=device)}  # fmt: skip

    def _clip_batcher(self, frames: int, seed: int, device: str):
        def batch(step: int, batch_size: int, rank: int = 0, world: int = 1) -> dict:
            rng = np.random.default_rng([seed, step, rank])
            ci = rng.integers(0, len(self), batch_size)
            clips = []
            for c in ci:
                n = len(self.clips[c])
                start = int(rng.integers(0, max(1, n - frames + 1)))
                x = self.clips[c][np.minimum(np.arange(start, start + frames), n - 1)]
                clips.append(x[:, :, ::-1] if rng.random() < 0.5 else x)
            return {"clip": frames_to_tensor(np.stack(clips)).to(device), **self._labels(ci, device)}

        return batch


def frames_to_tensor(frames: np.ndarray):
    """Frames (..., H, W, 3) uint8 -> a float tensor (..., 3, H, W) in [-1, 1], the video models' images."""
    import torch

    x = torch.tensor(np.ascontiguousarray(frames)).float().div(127.5).sub(1)
    return x.movedim(-1, -3)


def tensor_to_frames(x) -> np.ndarray:
    """(N, 3, H, W) in [-1, 1] -> frames (N, H, W, 3) uint8."""
    return ((x.clamp(-1, 1) + 1) * 127.5).round().byte().permute(0, 2, 3, 1).numpy()


# ---- readers -------------------------------------------------------------------------------------
def read_image(path: Path) -> np.ndarray:
    import imageio.v3 as iio

    if not path.is_file():
        raise MotionGenError(f"{path}: no such image")
    try:
        img = np.asarray(iio.imread(path, plugin="pillow"))
    except Exception as e:  # imageio raises many kinds for a file that is not an image
        raise MotionGenError(f"{path}: not a readable image ({type(e).__name__}: {str(e)[:100]})") from None
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, -1)
    if img.ndim != 3 or img.shape[-1] not in (3, 4) or img.dtype != np.uint8:
        raise MotionGenError(f"{path}: expected an 8-bit RGB image, got shape {img.shape} {img.dtype}")
    return img[..., :3]


def read_video_file(path: str | Path) -> tuple[np.ndarray, float]:
    """Frames (T, H, W, 3) uint8 and fps of a video file (imageio-ffmpeg)."""
    import imageio.v3 as iio

    path = Path(path)
    if not path.is_file():
        raise MotionGenError(f"{path}: no such video file")
    try:
        meta = iio.immeta(path, plugin="FFMPEG")
        frames = []
        for f in iio.imiter(path, plugin="FFMPEG"):
            frames.append(np.asarray(f)[..., :3])
            if len(frames) > MAX_FRAMES:
                raise MotionGenError(f"{path}: more than {MAX_FRAMES:,} frames; cut the video first")
    except MotionGenError:
        raise
    except Exception as e:
        raise MotionGenError(f"{path}: cannot decode the video ({type(e).__name__}: {str(e)[:100]})") from None
    if not frames:
        raise MotionGenError(f"{path}: the video has no frames")
    fps = meta.get("fps")
    fps = float(fps) if isinstance(fps, (int, float)) and 0 < fps < 1e4 else WEIZMANN_FPS
    return _stack_frames(frames, path), fps


def _stack_frames(frames: list[np.ndarray], where) -> np.ndarray:
    sizes = {f.shape for f in frames}
    if len(sizes) > 1:
        raise MotionGenError(
            f"{where}: frames of mixed sizes ({', '.join(str(s[1]) + 'x' + str(s[0]) for s in sorted(sizes)[:3])})"
        )
    clip = np.stack(frames)
    if clip.dtype != np.uint8:
        raise MotionGenError(f"{where}: frames must be 8-bit RGB, got {clip.dtype}")
    return clip


def read_frame_folder(path: str | Path) -> np.ndarray:
    """A folder of images, one frame each, in name order -> (T, H, W, 3) uint8."""
    path = Path(path)
    files = sorted(f for f in path.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES) if path.is_dir() else []
    if not files:
        raise MotionGenError(f"{path}: no frames ({', '.join(IMAGE_SUFFIXES)} files) in the folder")
    if len(files) > MAX_FRAMES:
        raise MotionGenError(f"{path}: more than {MAX_FRAMES:,} frames")
    return _stack_frames([read_image(f) for f in files], path)


def read_frames(path: str | Path) -> tuple[np.ndarray, float]:
    """Any one clip: a video file, a folder of frames, a Weizmann strip or one image (one frame)."""
    path = Path(path)
    if path.is_dir():
        return read_frame_folder(path), WEIZMANN_FPS
    if path.suffix.lower() in VIDEO_SUFFIXES:
        return read_video_file(path)
    if path.suffix.lower() in IMAGE_SUFFIXES:
        img = read_image(path)
        h, w = img.shape[:2]
        if h == WEIZMANN_TILE and w % WEIZMANN_TILE == 0 and w > WEIZMANN_TILE:  # a strip of 64x64 frames
            return img.reshape(h, w // h, h, 3).transpose(1, 0, 2, 3).copy(), WEIZMANN_FPS
        return img[None], WEIZMANN_FPS
    if not path.exists():
        raise MotionGenError(f"{path}: no such file or folder")
    raise MotionGenError(f"{path}: not a video ({', '.join(VIDEO_SUFFIXES)}), an image or a folder of frames")


def weizmann_persons() -> dict[str, str]:
    """Our table of Weizmann clip -> person (weizmann_persons.csv beside this file)."""
    table = Path(__file__).with_name("weizmann_persons.csv")
    with open(table, newline="") as fh:
        return {r["file"]: r["person"] for r in csv.DictReader(fh)}


def read_weizmann(path: str | Path, skip_bad: bool = False) -> VideoDataset:
    path = Path(path)
    table = path / "clips.csv"
    if not table.exists():
        raise MotionGenError(f"{path}: no clips.csv (columns file,action,frames)")
    try:
        with open(table, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise MotionGenError(f"{table}: cannot read ({e})") from None
    if not rows or not {"file", "action", "frames"} <= set(rows[0]):
        raise MotionGenError(f"{table}: expected columns file,action,frames")
    persons = weizmann_persons()
    rows.sort(key=lambda r: r["file"])
    names = sorted({r["action"] for r in rows})
    clips, actions, who, stems, files = [], [], [], [], []
    for n, r in enumerate(rows, start=2):
        f = path / r["file"]
        try:
            frames, _ = read_frames(f)
            if str(len(frames)) != r["frames"].strip():
                raise MotionGenError(f"{f}: {len(frames)} frames, {table.name} line {n} says {r['frames']}")
        except MotionGenError:
            if skip_bad:
                continue
            raise
        clips.append(frames)
        actions.append(names.index(r["action"]))
        who.append(persons.get(r["file"], "unknown"))
        stems.append(f.stem)
        files.append(str(f))
    if not clips:
        raise MotionGenError(f"{path}: no readable clip")
    return VideoDataset(clips, np.array(actions), names, who, WEIZMANN_FPS, stems, str(path), files)


def read_video_folder(path: str | Path, skip_bad: bool = False) -> VideoDataset:
    """A folder of video files (or of frame folders) with labels.csv (file,action[,person])."""
    path = Path(path)
    with open(path / "labels.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = sorted({r["action"].strip() for r in rows if r.get("action")})
    clips, actions, who, stems, files, fps = [], [], [], [], [], WEIZMANN_FPS
    for r in rows:
        f = path / r["file"].strip()
        try:
            frames, fps = read_frames(f)
        except MotionGenError:
            if skip_bad:
                continue
            raise
        clips.append(frames)
        actions.append(names.index(r["action"].strip()))
        who.append((r.get("person") or "unknown").strip())
        stems.append(f.stem)
        files.append(str(f))
    return VideoDataset(clips, np.array(actions), names, who, fps, stems, str(path), files)


def is_video_dataset(path: Path) -> bool:
    if (path / "clips.csv").exists():
        return True
    if (path / "labels.csv").exists():
        return any(f.suffix.lower() in VIDEO_SUFFIXES for f in path.iterdir())
    return False


def load_video_dataset(path: str | Path, skip_bad: bool = False) -> VideoDataset:
    path = Path(path)
    if (path / "clips.csv").exists():
        return read_weizmann(path, skip_bad)
    if (path / "labels.csv").exists():
        return read_video_folder(path, skip_bad)
    raise MotionGenError(f"{path}: not a video dataset (a Weizmann folder with clips.csv, or videos with labels.csv)")
