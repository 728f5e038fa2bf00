"""The 2D GPDM on Weizmann's held-out persons: held-out log-likelihood per point per action, and
samples started from each held-out clip's first pose against the real clip (joint speed, jitter),
with a GIF of real | sampled for the docs.

    MOTIONGEN_DATA=... python bench/gpdm_weizmann.py [--checkpoint gpdm_weizmann] [--gif docs/images/gpdm_weizmann.gif]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from common import data_root, write

from motiongen.api import load_pretrained
from motiongen.data import load_dataset


def speed_jitter(x: np.ndarray, fps: float) -> tuple[float, float]:
    """Mean joint speed (px/frame) and mean jerk magnitude (px/s^3) of one clip (T, J, 3)."""
    v = np.linalg.norm(np.diff(x, axis=0), axis=-1).mean()
    jerk = np.linalg.norm(np.diff(x, n=3, axis=0), axis=-1).mean() * fps**3
    return float(v), float(jerk)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="gpdm_weizmann")
    ap.add_argument("--gif", default=None, help="also write real | sampled poses of the held-out clips")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    gen = load_pretrained(args.checkpoint)
    test = load_dataset(data_root() / "weizmann", "video_poses", split="test")
    train = load_dataset(data_root() / "weizmann", "video_poses", split="train")
    scale = gen.scale
    train_speed = np.array([speed_jitter(c, train.fps)[0] for c in train.clips])  # what the GPDM was fitted to
    rows, real_stats, fake_stats, motions, titles = {}, [], [], [], []
    for a, name in enumerate(test.action_names):
        idx = [i for i in range(len(test)) if test.actions[i] == a]
        lls = []
        for i in idx:
            clip = test.clips[i]
            x = torch.tensor(clip[None] * scale)
            lls.append(float(gen.model.log_likelihood(x, torch.tensor([a]))[0]))
            init = (clip[:1] - clip[:1, :1]).astype(np.float32)
            fake = gen.sample_labels(np.array([a]), len(clip), args.seed + i, initial_pose=init)[0] + clip[:1, :1]
            real_stats.append(speed_jitter(clip, test.fps))
            fake_stats.append(speed_jitter(fake, test.fps))
            motions += [clip, fake]
            titles += [f"{test.names[i]} real", f"{name} GPDM"]
        rs, fs = np.array(real_stats[-len(idx) :]), np.array(fake_stats[-len(idx) :])
        rows[name] = {"held_out_log_likelihood_per_point": round(float(np.mean(lls)), 3), "clips": len(idx),
                      "real_speed": round(float(rs[:, 0].mean()), 3), "sample_speed": round(float(fs[:, 0].mean()), 3),
                      "speed_ratio": round(float(fs[:, 0].mean() / rs[:, 0].mean()), 3),
                      "training_persons_speed": round(float(train_speed[train.actions == a].mean()), 3)}  # fmt: skip
    r, f = np.array(real_stats), np.array(fake_stats)
    figures = {
        "checkpoint": args.checkpoint,
        "held_out_persons": sorted(set(test.names)),
        "per_action": rows,
        "real_speed_px_per_frame": round(float(r[:, 0].mean()), 3),
        "sample_speed_px_per_frame": round(float(f[:, 0].mean()), 3),
        "speed_ratio": round(float(f[:, 0].mean() / r[:, 0].mean()), 3),
        # the training persons' own clips, the speed the GPDM was fitted to, over the held-out persons'
        "training_persons_speed_px_per_frame": round(float(train_speed.mean()), 3),
        "training_over_held_out_speed": round(float(train_speed.mean() / r[:, 0].mean()), 3),
        "real_jitter_px_per_s3": round(float(r[:, 1].mean()), 1),
        "sample_jitter_px_per_s3": round(float(f[:, 1].mean()), 1),
        "jitter_ratio": round(float(f[:, 1].mean() / r[:, 1].mean()), 3),
    }
    write("gpdm_weizmann", figures)
    if args.gif:
        from motiongen.render import render_file

        n = min(len(motions), 16)
        T = min(len(m) for m in motions[:n])
        print(
            f"wrote {render_file([m[:T] for m in motions[:n]], gen.skeleton, args.gif, test.fps, titles[:n], cols=8)}"
        )


if __name__ == "__main__":
    main()
