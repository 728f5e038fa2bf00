"""The cross-space critic (`posenet`) on Weizmann: the pose network F's error in pixels against
MediaPipe's poses on the held-out persons' frames (people it never saw) and on the training
persons', and the identity classifier C's accuracy on the training persons' frames (the only
people it knows), per clip, with 95% intervals over clips. Writes bench/results/posenet_weizmann.json.

    MOTIONGEN_DATA=... python bench/posenet_eval.py [--checkpoint posenet_weizmann] [--name posenet_weizmann]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from common import data_root, interval, write

from motiongen.data import load_dataset
from motiongen.data.video import frames_to_tensor
from motiongen.models.registry import load_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="posenet_weizmann")
    ap.add_argument("--name", default="posenet_weizmann", help="bench/results/NAME.json")
    args = ap.parse_args()
    torch.set_num_threads(2)
    net, meta = load_checkpoint(args.checkpoint)
    persons = meta["data"]["persons"]
    ds = load_dataset(data_root() / "weizmann", "video").with_poses(progress=False)
    out = {"checkpoint": args.checkpoint}
    for split in ("test", "train"):
        part = ds.split(split)
        errors, correct = [], []
        for clip, pose, det, person in zip(part.clips, part.poses, part.detected, part.persons):
            x = frames_to_tensor(clip[det])
            with torch.inference_mode():
                p, logits = net.forward_all(x)
            errors.append(float(np.abs(p.numpy() - pose[det, :, :2]).sum(-1).mean()))
            if split == "train":
                correct.append(float((logits.argmax(-1).numpy() == persons.index(person)).mean()))
        out[f"{split}_pose_l1_px"] = interval(errors, 3)
        out[f"{split}_clips"] = len(part)
        if correct:
            out["train_identity_accuracy"] = interval(correct, 3)
    out["note"] = "pose L1: |dx| + |dy| per joint, mean over a clip's frames with a detected pose, 64x64 frames"
    write(args.name, out)


if __name__ == "__main__":
    main()
