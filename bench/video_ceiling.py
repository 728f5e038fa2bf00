"""Where the video GAN's SSIM and PSNR are lost, and what an ideal background would give: the
held-out cases of `bench/video_eval.py` (DrNet's setup), each generated frame split into the
person and the background by a measurement-only mask, and composites that put the real pixels
back on one side or the other.

The mask is background subtraction, possible because Weizmann's camera does not move: a pixel
belongs to the person in a frame where it differs from the median of the clip's frames by more
than `--threshold` (summed over RGB, 0-255), grown by `--grow` pixels. It uses the whole clip, so
no generator can have it; it only measures. Rows, each against the real frames:

    copy                     the reference frame, the baseline of the issue's lines
    generated                the model's frames (as `bench/video_eval.py`)
    generated, real person   the model's background with the real person in: what its background costs
    generated, real wall     the real frame with the model's person in: what its person costs
    ideal plate              the reference with its person taken out where they move (the median there)
    ideal plate + generated  that plate with the model's person in: today's person on an ideal background
    ideal plate + real       that plate with the real person in: the ceiling of any warp of the reference

    MOTIONGEN_DATA=... python bench/video_ceiling.py [--checkpoint video_weizmann] [--png grid.png]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from common import data_root, write
from scipy import ndimage

from motiongen.data import load_dataset
from motiongen.metrics.core import psnr, ssim
from motiongen.metrics.protocol import mean_interval
from motiongen.metrics.video import cases
from motiongen.models.registry import load_checkpoint

ROWS = ("copy", "generated", "generated, real person", "generated, real wall", "ideal plate",
        "ideal plate + generated", "ideal plate + real")  # fmt: skip


def person_mask(frames: np.ndarray, median: np.ndarray, threshold: float, grow: int) -> np.ndarray:
    """(n, H, W, 1) bool: where each frame differs from the clip's median, grown by `grow` pixels."""
    diff = np.abs(frames.astype(np.float64) - median).sum(-1) > threshold
    grown = [ndimage.binary_dilation(d, iterations=grow) if grow else d for d in diff]
    return np.stack(grown)[..., None]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="video_weizmann")
    ap.add_argument("--split", default="test")
    ap.add_argument("--threshold", type=float, default=30.0)
    ap.add_argument("--grow", type=int, default=2)
    ap.add_argument("--png", default=None, help="also a grid: real, generated, ideal plate + generated, ideal plate")
    ap.add_argument("--name", default="video_ceiling")
    args = ap.parse_args()
    torch.set_num_threads(2)
    model = load_checkpoint(args.checkpoint)[0].eval()
    test = load_dataset(data_root() / "weizmann", "video", split=args.split)
    clip_of = dict(zip(test.names, test.clips))
    per: dict[str, dict[str, list]] = {r: {"ssim": [], "psnr": []} for r in ROWS}
    shares, grid, all_cases = [], [], cases(test)
    for case in all_cases:
        clip = clip_of[case.name]
        median = np.median(clip.astype(np.float64), 0)
        real, n = case.real, len(case.real)
        gen = model.render_frames(case.ref, case.ref_pose, case.poses)
        m = person_mask(real, median, args.threshold, args.grow)
        m_ref = person_mask(case.ref[None], median, args.threshold, args.grow)[0]
        plate = np.where(m_ref, median, case.ref).round().astype(np.uint8)
        made = {"copy": np.repeat(case.ref[None], n, 0), "generated": gen,
                "generated, real person": np.where(m, real, gen), "generated, real wall": np.where(m, gen, real),
                "ideal plate": np.repeat(plate[None], n, 0), "ideal plate + generated": np.where(m, gen, plate[None]),
                "ideal plate + real": np.where(m, real, plate[None])}  # fmt: skip
        for row, x in made.items():
            per[row]["ssim"].append(ssim(x, real))
            per[row]["psnr"].append(psnr(x, real))
        shares.append(float(m.mean()))
        grid.append(np.concatenate([real[n // 2], gen[n // 2], made["ideal plate + generated"][n // 2], plate], 0))
    copy = {k: np.array(per["copy"][k]) for k in ("ssim", "psnr")}
    rows = {r: {k: list(mean_interval(v)) for k, v in m.items()} for r, m in per.items()}
    paired = {r: {k: list(mean_interval(np.array(per[r][k]) - copy[k])) for k in ("ssim", "psnr")} for r in ROWS}
    write(args.name, {"checkpoint": args.checkpoint, "split": args.split, "clips": [c.name for c in all_cases],
                      "threshold": args.threshold, "grow": args.grow,
                      "person_share_of_pixels": round(float(np.mean(shares)), 3),
                      "table_mean_and_95_interval_over_clips": rows, "paired_against_copy": paired})  # fmt: skip
    print(f"{'row':26s} {'SSIM':>7s} {'vs copy':>8s} {'PSNR':>7s} {'vs copy':>8s}")
    for r in ROWS:
        s, p = rows[r]["ssim"][0], rows[r]["psnr"][0]
        print(f"{r:26s} {s:7.3f} {paired[r]['ssim'][0]:+8.3f} {p:7.2f} {paired[r]['psnr'][0]:+8.2f}")
    if args.png:
        import imageio.v3 as iio

        big = np.concatenate(grid, 1).repeat(3, 0).repeat(3, 1)
        iio.imwrite(args.png, big)
        print(f"wrote {args.png} (rows: real, generated, ideal plate + generated, ideal plate; a column per clip)")


if __name__ == "__main__":
    main()
