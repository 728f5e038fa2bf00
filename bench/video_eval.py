"""The pose-guided video GAN on Weizmann's held-out persons, in the paper's style
(`motiongen.metrics.video`, DrNet's setup): the 10th frame of each clip as the reference, the next
`frames` generated from the clip's real poses, beside the copied reference, the nearest training
frame and the real frames: L1 / SSIM / PSNR, MediaPipe's pose error, identity and action accuracy,
and a FID and an Inception-style score in the video action classifier's features (speed:
`bench/video_speed.py`). With
`--per-step`, SSIM / PSNR / L1 against the time step up to 100 frames (the paper's Figure 6) and
its plot. A GIF of real | generated | copied for the docs.

    MOTIONGEN_DATA=... python bench/video_eval.py --checkpoint video_weizmann [--gif docs/images/video_weizmann.gif]
        [--per-step docs/images/video_per_step.png] [--name video_weizmann]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from common import data_root, write

from motiongen.data import load_dataset
from motiongen.data.video import VideoDataset
from motiongen.metrics.video import evaluate_video, per_time_step
from motiongen.models.registry import load_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="video_weizmann")
    ap.add_argument("--action-net", default="videoaction_weizmann", help="the video action classifier")
    ap.add_argument("--identity-net", default="posenet_weizmann_all", help="a posenet over every person")
    ap.add_argument("--start", type=int, default=10, help="the reference frame (DrNet: the 10th)")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--no-poses", action="store_true", help="skip MediaPipe's pose error (the slowest part)")
    ap.add_argument("--per-step", default=None, help="also the per-time-step curves to 100 frames, and their plot here")
    ap.add_argument("--gif", default=None)
    ap.add_argument("--name", default="video_weizmann")
    ap.add_argument("--split", default="test", help="whose clips: test (the held-out persons) or val-fold0/val-fold1")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--mirror-average", action="store_true", help="the model's frames made with test-time mirroring")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    model, meta = load_checkpoint(args.checkpoint)
    model.eval()
    action_net = load_checkpoint(args.action_net)[0].eval() if args.action_net else None
    identity_net, persons = None, None
    if args.identity_net:
        identity_net, imeta = load_checkpoint(args.identity_net)
        identity_net, persons = identity_net.eval(), imeta["data"]["persons"]
    root = data_root() / "weizmann"
    test = load_dataset(root, "video", split=args.split)
    train = load_dataset(root, "video", split=VideoDataset.trained_on(args.split))
    t = time.perf_counter()
    res = evaluate_video(model, test, train, action_net, identity_net, persons, args.start, args.frames,
                         read_poses=not args.no_poses, mirror_average=args.mirror_average)  # fmt: skip
    figures = {"checkpoint": str(args.checkpoint), "model": meta["run"]["model"], "step": meta.get("step"),
               "mirror_average": args.mirror_average,
               "action_net": args.action_net, "identity_net": args.identity_net,
               "split": args.split, "held_out_clips": res["clips"], "reference_frame": args.start, "frames": args.frames,
               "table_mean_and_95_interval_over_clips": res["rows"],
               "paired_difference_from_copy": res["paired_against_copy"],
               "pose_px_and_share_found_by_clip": res["pose_by_clip"],
               "eval_seconds": round(time.perf_counter() - t, 1)}  # fmt: skip
    if args.per_step:
        curves = per_time_step(model, test, args.start, 100)
        figures["per_time_step"] = curves
        plot_per_step(curves, args.per_step)
    write(args.name, figures)
    if args.gif:
        import imageio.v3 as iio

        strips = [np.concatenate([s["real"], s["generated"], s["copy"]], 2) for s in res["samples"].values()]
        T = min(len(x) for x in strips)
        grid = np.concatenate([x[:T] for x in strips[:6]], 1)  # clips stacked vertically
        iio.imwrite(args.gif, grid, duration=80, loop=0)
        iio.imwrite(args.gif.replace(".gif", ".png"), np.concatenate(list(grid[:: max(1, T // 6)][:6]), 1))
        print(f"wrote {args.gif}")


def plot_per_step(curves: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    for ax, (k, label) in zip(axes, (("ssim", "SSIM"), ("psnr", "PSNR (dB)"), ("l1", "L1"))):
        for row, style in (("generated", "-"), ("copy", "--")):
            ax.plot(curves["step"], curves[row][k], style, label="model" if row == "generated" else "copied reference")
        ax.set_xlabel("frames after the reference")
        ax.set_title(label)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
