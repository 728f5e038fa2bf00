"""Does MediaPipe find a video generator's people when their face is real? The held-out clips of
a split, DrNet's setup (the 10th frame as the reference, the next 30 from the real poses): the
generator's frames as made; with the real frame's pixels put back in a disc of `--radius` px
about the target head joint; and, a control, the same disc about the pelvis. For each, the share
of frames in which MediaPipe finds a person and the share read within 2 px of the target pose,
misses counted (means over clips). Writes bench/results/video_face_check.json.

    MOTIONGEN_DATA=... python bench/video_face_check.py --checkpoint runs/X/checkpoint --split val-fold0
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from common import data_root, write

from motiongen.data import load_dataset
from motiongen.metrics.video import cases, pose_errors
from motiongen.models.posegan import disc_mask
from motiongen.models.registry import load_checkpoint

DISCS = {"as made": None, "real face": 8, "real pelvis (control)": 0}  # mediapipe15's head and pelvis


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="video_weizmann")
    ap.add_argument("--split", default="test")
    ap.add_argument("--radius", type=float, default=4.0)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    model = load_checkpoint(args.checkpoint)[0].eval()
    test = load_dataset(data_root() / "weizmann", "video", split=args.split)
    shares = {name: [] for name in DISCS}
    for c in cases(test):
        made = model.render_frames(c.ref, c.ref_pose, c.poses)
        for name, joint in DISCS.items():
            frames = made
            if joint is not None:
                disc = disc_mask(torch.tensor(c.poses[:, joint]), args.radius, made.shape[1])[:, 0, :, :, None].bool()
                frames = np.where(disc.numpy(), c.real, made)
            err = pose_errors(frames, c.poses)
            shares[name].append((float(np.isfinite(err).mean()), float(np.mean(np.nan_to_num(err, nan=np.inf) <= 2))))
    rows = {name: {"found": round(float(np.mean([a for a, _ in v])), 3), "within_2px": round(float(np.mean([b for _, b in v])), 3)}
            for name, v in shares.items()}  # fmt: skip
    for name, row in rows.items():
        print(name, row)
    write("video_face_check", {"checkpoint": str(args.checkpoint), "split": args.split, "radius_px": args.radius,
                               "clips": len(shares["as made"]), "rows": rows})  # fmt: skip


if __name__ == "__main__":
    main()
