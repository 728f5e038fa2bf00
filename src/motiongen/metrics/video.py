"""The video model's evaluation in the paper's style (Huang, Xu & Ni 2019; DrNet's setup): on each
held-out person's clip the 10th frame is the reference, and the next 30 frames are made from the
clip's real poses and set beside the real ones.

Rows: the model; two baselines that give the numbers meaning (the reference frame copied to every
step; the training frame whose pose is nearest the target pose, pelvis-centred); and the real
frames themselves (the ceiling of the classifiers, the floor of the pose error). Per clip:

    l1, ssim, psnr   against the real frames
    pose_px          MediaPipe's pose read off the frames against the target pose: per frame, the
                     mean over joints of the distance in pixels; per clip, the median over the
                     frames where a pose is found (`pose_found`: their share)
    pose_within_2px  the share of frames in which MediaPipe finds a person within 2 px of the target
                     pose: a frame with no person found counts as a miss, so this one number holds
                     both (the issue's "median pose error at most 2 px" is this share at least 0.5)
    identity         the share of frames that an identity classifier over all the persons (a
                     `posenet` trained on every person's real frames) names the reference's person
    action           whether a video action classifier trained on the training persons' real clips
                     (`videoaction`) names the clip's action

and over the set: a FID in that classifier's per-frame features (frames of the row against the
real frames) and an Inception-style score of its clip probabilities (no ImageNet weights can be had
offline: this is the feature space), and `pose_px_all_frames`, the median pose error over all the
row's frames with a frame where no person is found counted as an infinite error (None where more
than half are). Means with 95% intervals over clips (bootstrap over clips for the set measures).
`per_time_step` follows one reference frame to 100 frames (the paper's Figure 6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from motiongen.data.video import frames_to_tensor
from motiongen.metrics.core import fid, image_l1, inception_score, psnr, ssim
from motiongen.metrics.protocol import mean_interval

ROWS = ("generated", "copy", "nearest", "real")


@dataclass
class Case:
    """One held-out clip's test: the reference frame and its pose, the real frames after it and their poses."""

    name: str
    person: str
    action: int
    ref: np.ndarray  # (H, W, 3) uint8
    ref_pose: np.ndarray  # (J, 2) pixels
    real: np.ndarray  # (n, H, W, 3) uint8
    poses: np.ndarray  # (n, J, 2) pixels


def cases(test, start: int = 10, frames: int = 30) -> list[Case]:
    """DrNet's setup on every clip of `test` (a VideoDataset with poses) long enough for one frame after `start`."""
    out = []
    for i, (clip, pose) in enumerate(zip(test.clips, test.poses)):
        n = min(frames, len(clip) - start - 1)
        if n >= 1:
            out.append(Case(test.names[i], test.persons[i], int(test.actions[i]), clip[start], pose[start, :, :2],
                            clip[start + 1 : start + 1 + n], pose[start + 1 : start + 1 + n, :, :2]))  # fmt: skip
    return out


class NearestFrame:
    """The baseline that looks a pose up: the training frame whose pelvis-centred pose is nearest."""

    def __init__(self, train):
        self.pose = np.concatenate([p[d][:, :, :2] - p[d][:, :1, :2] for p, d in zip(train.poses, train.detected)])
        self.image = np.concatenate([c[d] for c, d in zip(train.clips, train.detected)])

    def __call__(self, poses: np.ndarray) -> np.ndarray:
        centred = poses - poses[:, :1]
        return self.image[[int(np.argmin(((self.pose - c) ** 2).sum((1, 2)))) for c in centred]]


def pose_errors(frames: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """(n,) per frame: MediaPipe's pose of the frame against `poses`, mean joint distance in pixels; NaN where none is found."""
    from motiongen.data.poses2d import estimate_poses

    found, detected = estimate_poses(frames)
    err = np.linalg.norm(found[..., :2] - poses, axis=-1).mean(-1)
    return np.where(detected, err, np.nan)


@torch.inference_mode()
def _identity_share(net, frames: np.ndarray, index: int) -> float:
    return float((net.forward_all(frames_to_tensor(frames))[1].argmax(-1) == index).float().mean())


@torch.inference_mode()
def _action_outputs(net, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame features (n, F) (the FID's space) and the clip's class probabilities (classes,), in one pass."""
    per_frame = net.frame_features(frames_to_tensor(frames)[None])
    return per_frame[0].numpy(), net.head(net.clip_features(per_frame)).softmax(-1)[0].numpy()


def _bootstrap_interval(fn, groups: list, reps: int = 200, seed: int = 0) -> tuple[float, float]:
    """fn over all groups, and 1.96 std of fn over resamples of the groups (clips)."""
    rng = np.random.default_rng(seed)
    values = [fn([groups[i] for i in rng.integers(0, len(groups), len(groups))]) for _ in range(reps)]
    return float(fn(groups)), float(1.96 * np.std(values))


def evaluate_video(model, test, train, action_net=None, identity_net=None, identity_persons: list[str] | None = None,
                   start: int = 10, frames: int = 30, read_poses: bool = True,
                   mirror_average: bool = False) -> dict:  # fmt: skip
    """The table: {"rows": {row: {metric: [mean, 95% interval]}}, "paired_against_copy": {row: {metric:
    [mean, interval] of the per-clip difference from the copied reference}}, "clips", "samples", "per_clip",
    "pose_by_clip": {row: {clip: [median pose error px or None where no pose is found, share found]}}}. A
    row's pose error is the mean over the clips where MediaPipe finds a person at all, so read it
    beside its share found. `mirror_average`: the model's frames made with test-time mirroring."""
    near = NearestFrame(train)
    per: dict[str, dict[str, list]] = {r: {} for r in ROWS}
    feats: dict[str, list] = {r: [] for r in ROWS}
    probs: dict[str, list] = {r: [] for r in ROWS}
    samples, all_cases = {}, cases(test, start, frames)
    errors: dict[str, list] = {r: [] for r in ROWS}  # per clip, per frame; NaN where no person is found
    for case in all_cases:
        made = {"generated": model.render_frames(case.ref, case.ref_pose, case.poses, mirror_average=mirror_average),
                "copy": np.repeat(case.ref[None], len(case.poses), 0), "nearest": near(case.poses), "real": case.real}  # fmt: skip
        samples[case.name] = made
        for row, x in made.items():
            m = per[row]
            if row != "real":
                m.setdefault("l1", []).append(image_l1(x, case.real))
                m.setdefault("ssim", []).append(ssim(x, case.real))
                m.setdefault("psnr", []).append(psnr(x, case.real))
            if read_poses:
                errors[row].append(pose_errors(x, case.poses))
            if identity_net is not None and identity_persons is not None and case.person in identity_persons:
                m.setdefault("identity", []).append(
                    _identity_share(identity_net, x, identity_persons.index(case.person))
                )
            if action_net is not None:
                f, p = _action_outputs(action_net, x)
                feats[row].append(f)
                probs[row].append(p)
                m.setdefault("action", []).append(float(p.argmax() == case.action))
    by_clip: dict[str, dict[str, list]] = {r: {} for r in ROWS}
    if read_poses:  # every pose measure from the per-frame errors
        for r in ROWS:
            for case, err in zip(all_cases, errors[r]):
                share = float(np.isfinite(err).mean())
                px = float(np.nanmedian(err)) if share else None
                per[r].setdefault("pose_found", []).append(share)
                per[r].setdefault("pose_within_2px", []).append(float(np.mean(err <= 2.0)))  # NaN: a miss
                if px is not None:
                    per[r].setdefault("pose_px", []).append(px)
                by_clip[r][case.name] = [px, share]
    rows = {r: {k: list(mean_interval(v)) for k, v in m.items()} for r, m in per.items()}
    if read_poses:
        for r in ROWS:
            missed_inf = [np.where(np.isfinite(e), e, np.inf) for e in errors[r]]
            with np.errstate(invalid="ignore"):  # resampled medians may be inf
                med, half = _bootstrap_interval(lambda g: float(np.median(np.concatenate(g))), missed_inf)
            rows[r]["pose_px_all_frames"] = [med if np.isfinite(med) else None, half if np.isfinite(half) else None]
    if action_net is not None:
        real = np.concatenate(feats["real"])
        for r in ROWS:
            rows[r]["fid"] = list(_bootstrap_interval(lambda g: fid(np.concatenate(g), real), feats[r]))
            rows[r]["inception_score"] = list(_bootstrap_interval(lambda g: inception_score(np.stack(g)), probs[r]))
    paired = {r: {k: list(mean_interval(np.subtract(per[r][k], per["copy"][k]))) for k in ("l1", "ssim", "psnr")}
              for r in ("generated", "nearest")}  # fmt: skip
    return {"rows": rows, "paired_against_copy": paired, "clips": [c.name for c in all_cases], "samples": samples,
            "per_clip": {r: {k: v for k, v in m.items()} for r, m in per.items()}, "pose_by_clip": by_clip}  # fmt: skip


def per_time_step(model, test, start: int = 10, steps: int = 100) -> dict:
    """SSIM, PSNR and L1 of the model and of the copied reference at each step 1..steps after the
    reference frame, averaged over the clips that last that long (`clips` per step)."""
    sums = {r: {k: np.zeros(steps) for k in ("l1", "ssim", "psnr")} for r in ("generated", "copy")}
    count = np.zeros(steps)
    for case in cases(test, start, steps):
        made = {"generated": model.render_frames(case.ref, case.ref_pose, case.poses), "copy": np.repeat(case.ref[None], len(case.poses), 0)}  # fmt: skip
        n = len(case.poses)
        count[:n] += 1
        for r, x in made.items():
            for t in range(n):
                sums[r]["l1"][t] += image_l1(x[t], case.real[t])
                sums[r]["ssim"][t] += ssim(x[t], case.real[t])
                sums[r]["psnr"][t] += psnr(x[t], case.real[t])
    keep = count > 0
    return {"step": list(range(1, int(keep.sum()) + 1)), "clips": count[keep].astype(int).tolist(),
            **{r: {k: (v[keep] / count[keep]).round(4).tolist() for k, v in m.items()} for r, m in sums.items()}}  # fmt: skip


METRICS = (("l1", "L1 ↓"), ("ssim", "SSIM ↑"), ("psnr", "PSNR dB ↑"), ("pose_px", "pose error px ↓"),
           ("pose_found", "pose found"), ("pose_within_2px", "pose within 2 px ↑"),
           ("pose_px_all_frames", "median px, misses counted ↓"), ("identity", "identity acc ↑"), ("action", "action acc"),
           ("fid", "FID ↓"), ("inception_score", "IS"))  # fmt: skip


def format_video_table(rows: dict[str, dict[str, list[float]]]) -> str:
    """The rows as a markdown table: mean ± 95% interval per metric that any row has."""
    cols = [(k, label) for k, label in METRICS if any(k in m for m in rows.values())]
    digits = {"psnr": 2, "pose_px": 2, "pose_px_all_frames": 2}

    def cell(k: str, m: dict) -> str:
        if k not in m:
            return ""
        if m[k][0] is None:
            return "none: most frames missed"
        half = "?" if m[k][1] is None else f"{m[k][1]:.{digits.get(k, 3)}f}"
        return f"{m[k][0]:.{digits.get(k, 3)}f} ± {half}"

    out = ["| row | " + " | ".join(label for _, label in cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for name, m in rows.items():
        cells = [cell(k, m) for k, _ in cols]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)
