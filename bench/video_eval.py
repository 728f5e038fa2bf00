"""The pose-guided video GAN on Weizmann's held-out persons, DrNet's setup as the paper: the 10th
frame of each clip as the reference, the next `frames` generated from the clip's real poses, and
compared with the real frames (L1, SSIM, PSNR), beside two baselines: the reference frame copied to
every step, and the training frame whose pose is nearest the target pose (pelvis-centred). A GIF
of real | generated | copied for the docs.

    MOTIONGEN_DATA=... python bench/video_eval.py --checkpoint runs/video_weizmann [--gif docs/images/video_weizmann.gif]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from common import data_root, interval, write

from motiongen.data import load_dataset
from motiongen.metrics.core import image_l1, psnr, ssim
from motiongen.models.registry import load_checkpoint


def to_image(x: torch.Tensor) -> np.ndarray:
    return ((x.clamp(-1, 1) + 1) * 127.5).round().byte().permute(0, 2, 3, 1).numpy()


def to_tensor(frames: np.ndarray) -> torch.Tensor:
    return torch.tensor(frames).permute(0, 3, 1, 2).float().div(127.5).sub(1)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="runs/video_weizmann")
    ap.add_argument("--start", type=int, default=10, help="the reference frame (DrNet: the 10th)")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--gif", default=None)
    ap.add_argument("--name", default="video_weizmann")
    args = ap.parse_args()
    torch.set_num_threads(2)
    model, meta = load_checkpoint(args.checkpoint)
    model.eval()
    root = data_root() / "weizmann"
    test = load_dataset(root, "video", split="test")
    train = load_dataset(root, "video", split="train")
    bank_pose = np.concatenate([p[d][:, :, :2] - p[d][:, :1, :2] for p, d in zip(train.poses, train.detected)])
    bank_img = np.concatenate([c[d] for c, d in zip(train.clips, train.detected)])
    rows = {k: {"l1": [], "ssim": [], "psnr": []} for k in ("generated", "copy", "nearest")}
    strips, gen_time, gen_frames = [], 0.0, 0
    for clip, pose in zip(test.clips, test.poses):
        s, n = args.start, min(args.frames, len(clip) - args.start - 1)
        real = clip[s + 1 : s + 1 + n]
        target = torch.tensor(pose[s + 1 : s + 1 + n, :, :2])
        ref = to_tensor(clip[s : s + 1]).expand(n, -1, -1, -1)
        ref_pose = torch.tensor(pose[s : s + 1, :, :2]).expand(n, -1, -1)
        t = time.perf_counter()
        with torch.inference_mode():
            fake = to_image(model.render(ref, target, ref_pose))
        gen_time, gen_frames = gen_time + time.perf_counter() - t, gen_frames + n
        copy = np.repeat(clip[s : s + 1], n, 0)
        centred = pose[s + 1 : s + 1 + n, :, :2] - pose[s + 1 : s + 1 + n, :1, :2]
        near = bank_img[[int(np.argmin(((bank_pose - c) ** 2).sum((1, 2)))) for c in centred]]
        for name, x in (("generated", fake), ("copy", copy), ("nearest", near)):
            rows[name]["l1"].append(image_l1(x, real))
            rows[name]["ssim"].append(ssim(x, real))
            rows[name]["psnr"].append(psnr(x, real))
        strips.append(np.concatenate([real, fake, copy], 2))  # (n, 64, 192, 3)
    table = {k: {m: interval(v) for m, v in r.items()} for k, r in rows.items()}
    figures = {"checkpoint": str(args.checkpoint), "model": meta["run"]["model"], "step": meta.get("step"),
               "held_out_clips": list(test.names), "reference_frame": args.start, "frames": args.frames,
               "table_mean_and_95_interval_over_clips": table,
               "generation_frames_per_s": round(gen_frames / gen_time, 1)}  # fmt: skip
    write(args.name, figures)
    if args.gif:
        import imageio.v3 as iio

        T = min(len(x) for x in strips)
        grid = np.concatenate([x[:T] for x in strips[:6]], 1)  # clips stacked vertically
        iio.imwrite(args.gif, grid, duration=80, loop=0)
        iio.imwrite(args.gif.replace(".gif", ".png"), np.concatenate(list(grid[:: max(1, T // 6)][:6]), 1))
        print(f"wrote {args.gif}")


if __name__ == "__main__":
    main()
