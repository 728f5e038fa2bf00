"""Readers of each on-disk format, all returning a `MotionDataset`.

- HumanAct12 folder: `P..G..R..F....T....A....npy`, (T, 24, 3) metres, action = coarse class of `A`.
- CMU (Action2Motion subset) folder: `pose_clip.csv` (motion,action_type) + `<motion>.npy` (T, 20, 3).
- Motion folder (users' own data): `labels.csv` (file,action), per-clip `.npy` (T, J, 3), and
  `skeleton.json` (a Skeleton as JSON, or `{"name": "smpl24"}` for a built-in; optional "fps").
- BVH: one `.bvh` file, or a folder of them with an optional `labels.csv`.
- A motion file (`.npz`, see `motionfile.py`).
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Callable

import numpy as np

from motiongen.data.dataset import MotionDataset, action_key, load_npy_clip
from motiongen.errors import MotionGenError
from motiongen.skeleton import Skeleton, builtin_skeleton, get_skeleton

HUMANACT12_ACTIONS = [
    "warm_up", "walk", "run", "jump", "drink", "lift_dumbbell", "sit", "eat",
    "turn_steering_wheel", "phone", "boxing", "throw",
]  # fmt: skip
CMU_ACTIONS = ["Walk", "Wash", "Run", "Jump", "Animal Behavior", "Dance", "Step", "Climb"]
_HUMANACT12_NAME = re.compile(r"^P\d{2}G\d{2}R\d{2}F\d{4}T\d{4}A(\d{2})(\d{2})\.npy$")


def _read_clips(
    items: list[tuple[Path, int]], load: Callable[[Path], np.ndarray], skip_bad: bool
) -> tuple[list[np.ndarray], list[int], list[str], list[tuple[str, str]]]:
    clips, actions, names, skipped = [], [], [], []
    for path, action in items:
        try:
            clips.append(load(path))
        except MotionGenError as e:
            if not skip_bad:
                raise
            skipped.append((str(path), str(e)))
            continue
        actions.append(action)
        names.append(path.stem)
    return clips, actions, names, skipped


def _require_dir(path: Path) -> None:
    if not path.exists():
        raise MotionGenError(f"{path}: no such file or folder")
    if not path.is_dir():
        raise MotionGenError(f"{path}: not a folder")


def _finish(ds: MotionDataset) -> MotionDataset:
    if len(ds) == 0:
        why = f" (all {len(ds.skipped)} clips were bad)" if ds.skipped else ""
        raise MotionGenError(f"{ds.source}: no clips could be read{why}")
    return ds


def read_humanact12(path: str | Path, skip_bad: bool = False) -> MotionDataset:
    path = Path(path)
    _require_dir(path)
    items, codes = [], {}
    for f in sorted(path.glob("*.npy")):
        m = _HUMANACT12_NAME.match(f.name)
        if m is None:
            continue
        coarse = int(m.group(1))
        if not 1 <= coarse <= len(HUMANACT12_ACTIONS):
            raise MotionGenError(f"{f}: action code A{m.group(1)}{m.group(2)} is not a HumanAct12 class")
        items.append((f, coarse - 1))
        codes[f.stem] = m.group(1) + m.group(2)
    if not items:
        raise MotionGenError(f"{path}: no HumanAct12 clips (P..G..R..F....T....A....npy) in this folder")
    skel = get_skeleton("smpl24")
    clips, actions, names, skipped = _read_clips(items, lambda f: load_npy_clip(f, skel.num_joints), skip_bad)
    sub_names = sorted({codes[n] for n in names})  # the fine sub-classes (A0101..A1202), in code order
    index = {c: i for i, c in enumerate(sub_names)}
    subs = np.array([index[codes[n]] for n in names], dtype=np.int64)
    ds = MotionDataset(clips, np.array(actions), list(HUMANACT12_ACTIONS), skel, skel.fps, names, str(path), skipped,
                       subs, sub_names, [int(c[:2]) - 1 for c in sub_names])  # fmt: skip
    return _finish(ds)


def _read_labels(csv_path: Path, file_col: str, action_col: str) -> list[tuple[str, str]]:
    try:
        with open(csv_path, newline="") as fh:
            reader = csv.DictReader(fh)
            if reader.fieldnames is None or file_col not in reader.fieldnames or action_col not in reader.fieldnames:
                raise MotionGenError(f"{csv_path}: expected columns {file_col},{action_col}, got {reader.fieldnames}")
            rows = []
            for n, r in enumerate(reader, start=2):
                if not r.get(file_col):
                    continue
                if not isinstance(r.get(action_col), str) or not r[action_col].strip():
                    raise MotionGenError(f"{csv_path}: line {n} has no {action_col}")
                rows.append((r[file_col].strip(), r[action_col].strip()))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise MotionGenError(f"{csv_path}: cannot read labels ({e})") from None
    if not rows:
        raise MotionGenError(f"{csv_path}: no rows")
    seen: dict[str, str] = {}
    for f, a in rows:
        if f in seen:
            how = "twice" if seen[f] == a else f"with two actions ({seen[f]!r}, {a!r})"
            raise MotionGenError(f"{csv_path}: {f} is listed {how}")
        seen[f] = a
    by_key: dict[str, str] = {}
    for a in sorted({a for _, a in rows}):
        k = action_key(a)
        if k in by_key:
            raise MotionGenError(f"{csv_path}: actions {by_key[k]!r} and {a!r} differ only in case or spacing; "
                                 "write one name")  # fmt: skip
        by_key[k] = a
    return rows


def _labelled_items(
    folder: Path, rows: list[tuple[str, str]], action_names: list[str], suffix: str, skip_bad: bool, csv_path: Path
) -> tuple[list[tuple[Path, int]], list[tuple[str, str]]]:
    items, skipped = [], []
    for i, (name, action) in enumerate(rows, start=2):
        f = folder / (name if name.endswith(suffix) else name + suffix)
        if action not in action_names:
            raise MotionGenError(f"{csv_path}: line {i}: unknown action {action!r}")
        if not f.exists():
            msg = f"{csv_path}: line {i}: file {f.name} is missing"
            if not skip_bad:
                raise MotionGenError(msg)
            skipped.append((str(f), msg))
            continue
        items.append((f, action_names.index(action)))
    return items, skipped


def read_cmu(path: str | Path, skip_bad: bool = False) -> MotionDataset:
    path = Path(path)
    _require_dir(path)
    csv_path = path / "pose_clip.csv"
    if not csv_path.exists():
        raise MotionGenError(f"{path}: no pose_clip.csv (the CMU set's labels)")
    rows = _read_labels(csv_path, "motion", "action_type")
    items, missing = _labelled_items(path, rows, CMU_ACTIONS, ".npy", skip_bad, csv_path)
    skel = get_skeleton("cmu20")
    clips, actions, names, skipped = _read_clips(items, lambda f: load_npy_clip(f, skel.num_joints), skip_bad)
    return _finish(
        MotionDataset(clips, np.array(actions), list(CMU_ACTIONS), skel, skel.fps, names, str(path), missing + skipped)
    )


def _folder_skeleton(path: Path) -> tuple[Skeleton, float]:
    for name in ("skeleton.json", "skeleton.bvh"):
        f = path / name
        if f.exists():
            if f.suffix == ".bvh":
                from motiongen.data.bvh import read_bvh_skeleton

                skel = read_bvh_skeleton(f)
                return skel, skel.fps
            try:
                d = json.loads(f.read_text())
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
                raise MotionGenError(f"{f}: not valid JSON ({e})") from None
            if not isinstance(d, dict):
                raise MotionGenError(f"{f}: a skeleton must be a JSON object, not {type(d).__name__}")
            if set(d) <= {"name", "fps"} and "name" in d:
                skel = builtin_skeleton(str(d["name"]))
            else:
                skel = Skeleton.from_json(f)
            try:
                fps = float(d.get("fps", skel.fps))
            except (TypeError, ValueError):
                fps = float("nan")
            if not (fps > 0 and fps < 1e4):
                raise MotionGenError(f"{f}: fps must be a positive number, not {d.get('fps')!r}")
            return skel, fps
    raise MotionGenError(f"{path}: no skeleton.json (or skeleton.bvh) describing the joints")


def read_motion_folder(path: str | Path, skip_bad: bool = False) -> MotionDataset:
    path = Path(path)
    _require_dir(path)
    csv_path = path / "labels.csv"
    if not csv_path.exists():
        raise MotionGenError(f"{path}: no labels.csv (columns file,action)")
    skel, fps = _folder_skeleton(path)
    rows = _read_labels(csv_path, "file", "action")
    action_names = sorted({a for _, a in rows})
    items, missing = _labelled_items(path, rows, action_names, ".npy", skip_bad, csv_path)
    clips, actions, names, skipped = _read_clips(items, lambda f: load_npy_clip(f, skel.num_joints), skip_bad)
    return _finish(
        MotionDataset(clips, np.array(actions), action_names, skel, fps, names, str(path), missing + skipped)
    )


def read_bvh_folder(path: str | Path, skip_bad: bool = False) -> MotionDataset:
    """One .bvh file or a folder of them; the first file's hierarchy is the skeleton."""
    from motiongen.data.bvh import read_bvh

    path = Path(path)
    files = [path] if path.is_file() else sorted(path.glob("*.bvh"))
    if not files:
        raise MotionGenError(f"{path}: no .bvh files")
    labels = {}
    if path.is_dir() and (path / "labels.csv").exists():
        labels = {Path(f).stem: a for f, a in _read_labels(path / "labels.csv", "file", "action")}
    action_names = sorted(set(labels.values())) or ["unknown"]
    clips, actions, names, skipped, skel, fps = [], [], [], [], None, None
    for f in files:
        try:
            x, s, r = read_bvh(f)
            if skel is not None and s.joint_names != skel.joint_names:
                raise MotionGenError(f"{f}: its hierarchy differs from {files[0].name}'s")
        except MotionGenError as e:
            if not skip_bad:
                raise
            skipped.append((str(f), str(e)))
            continue
        if labels and f.stem not in labels:
            if not skip_bad:
                raise MotionGenError(f"{f}: not in {path / 'labels.csv'}; give it a row (or pass --skip-bad)")
            skipped.append((str(f), "not in labels.csv"))
            continue
        skel, fps = skel or s, fps or r
        clips.append(x)
        actions.append(action_names.index(labels.get(f.stem, action_names[0])))
        names.append(f.stem)
    if skel is None:
        raise MotionGenError(f"{path}: no .bvh file could be read ({len(skipped)} bad)")
    return _finish(MotionDataset(clips, np.array(actions), action_names, skel, fps, names, str(path), skipped))


def read_motion_file_dataset(path: str | Path) -> MotionDataset:
    from motiongen.data.motionfile import load_motions

    mf = load_motions(path)
    clips = [mf.motion[i, : mf.lengths[i]] for i in range(len(mf.motion))]
    return MotionDataset(clips, mf.action, mf.action_names, mf.skeleton, mf.fps, source=str(path))


def read_npy_clip(path: str | Path) -> MotionDataset:
    """One (T, J, 3) clip as a dataset of one: the registered skeleton with its joint count, its
    HumanAct12 action if the file name carries one."""
    from motiongen.skeleton import registered_skeletons

    path = Path(path)
    try:
        shape = np.load(path, mmap_mode="r", allow_pickle=False).shape
    except Exception:
        shape = None
    joints = shape[1] if shape is not None and len(shape) == 3 else None
    skel = next((s for s in registered_skeletons() if s.num_joints == joints), None)
    if skel is None:
        x = load_npy_clip(path, 24)  # says what is wrong with the file, if anything
        raise MotionGenError(
            f"{path}: no known skeleton has {x.shape[1]} joints; put it in a motion folder with a skeleton.json"
        )
    clip = load_npy_clip(path, skel.num_joints)
    m = _HUMANACT12_NAME.match(path.name)
    names, action = ["unknown"], 0
    if m and skel.name == "smpl24":
        names, action = list(HUMANACT12_ACTIONS), int(m.group(1)[:2]) - 1
    return MotionDataset([clip], np.array([action]), names, skel, skel.fps, [path.stem], str(path))


def detect_format(path: str | Path) -> str:
    p = Path(path)
    if not p.exists():
        raise MotionGenError(f"{p}: no such file or folder")
    if p.is_file():
        if p.suffix.lower() == ".bvh":
            return "bvh"
        if p.suffix.lower() == ".npz":
            return "npz"
        if p.suffix.lower() == ".npy":
            return "npy"
        raise MotionGenError(f"{p}: unknown file type (expected a folder, .bvh, .npz or .npy)")
    if (p / "pose_clip.csv").exists():
        return "cmu"
    from motiongen.data.video import is_video_dataset

    if is_video_dataset(p):
        return "video_poses"
    if (p / "labels.csv").exists() and any(p.glob("*.npy")):
        return "folder"
    if any(_HUMANACT12_NAME.match(f.name) for f in p.glob("*.npy")):
        return "humanact12"
    if any(p.glob("*.bvh")):
        return "bvh"
    if not any(p.iterdir()):
        raise MotionGenError(f"{p}: the folder is empty")
    raise MotionGenError(f"{p}: not a recognised dataset (HumanAct12, CMU, motion folder, BVH)")


READERS = {
    "humanact12": read_humanact12,
    "cmu": read_cmu,
    "folder": read_motion_folder,
    "bvh": read_bvh_folder,
}


def read_video_poses(path: str | Path, skip_bad: bool = False, split: str = "all") -> MotionDataset:
    """A video dataset's 2D poses (MediaPipe, cached) as a MotionDataset on `mediapipe15`,
    of the persons' `split` (train, test or all)."""
    from motiongen.data.video import load_video_dataset

    return load_video_dataset(path, skip_bad).split(split).pose_dataset()


def load_dataset(path: str | Path, format: str = "auto", skip_bad: bool = False, split: str = "all") -> MotionDataset:
    """Read any supported dataset; `format` is auto-detected unless given. A video dataset reads
    as its 2D poses (`video_poses`); `split` picks its persons (train, test, all)."""
    fmt = detect_format(path) if format == "auto" else format
    if fmt == "video_poses":
        return read_video_poses(path, skip_bad, split)
    if fmt == "video":  # frames with their poses: what a pose-guided video model trains on
        from motiongen.data.video import load_video_dataset

        return load_video_dataset(path, skip_bad).split(split).with_poses()
    if split != "all":
        raise MotionGenError(f"{path}: data.split={split!r}: only a video dataset has a persons' split")
    if fmt == "npz":
        return read_motion_file_dataset(path)
    if fmt == "npy":
        return read_npy_clip(path)
    if fmt not in READERS:
        raise MotionGenError(f"unknown dataset format {fmt!r}: choose from auto, npz, {', '.join(READERS)}")
    return READERS[fmt](path, skip_bad=skip_bad)
