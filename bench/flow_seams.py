"""Token seams of a MotionFlow model: the mean acceleration at each phase of its 4-frame tokens, the
jitter and the joint speed of 240 samples (20 per action, 60 frames), beside the real HumanAct12 clips
of at least 60 frames (their first 60). A seam shows as one phase far above the others.

    MOTIONGEN_DATA=... python bench/flow_seams.py [--checkpoint flow_humanact12 ...] [--name flow_seams]
"""

from __future__ import annotations

import argparse

import numpy as np
from common import data_root, write

from motiongen.api import load_pretrained
from motiongen.data import load_dataset
from motiongen.metrics import core


def seam_stats(x: np.ndarray, fps: float, patch: int = 4) -> dict:
    """(N, T, J, 3) metres: acceleration (mm/frame^2) by token phase, jitter (m/s^3), speed (cm/frame)."""
    a = np.linalg.norm(np.diff(x, n=2, axis=1), axis=-1).mean(axis=(0, 2)) * 1000  # (T - 2,)
    return {
        "accel_by_phase_mm_per_frame2": [round(float(a[p::patch].mean()), 1) for p in range(patch)],
        "jitter_m_per_s3": round(core.jitter(x, fps), 1),
        "joint_speed_cm_per_frame": round(100 * core.joint_speed(x), 3),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", nargs="+", default=["flow_humanact12"])
    ap.add_argument("--name", default="flow_seams")
    args = ap.parse_args()
    ds = load_dataset(data_root() / "humanact12")
    real = np.stack([c[:60] for c in ds.clips if len(c) >= 60][:240])
    rows = {"real": seam_stats(real, ds.fps)}
    for ck in args.checkpoint:
        x = load_pretrained(ck).sample(list(range(len(ds.action_names))), num=20, length=60, seed=0)
        rows[ck] = seam_stats(x, ds.fps)
    for k, v in rows.items():
        print(f"{k:40s} {v}")
    write(args.name, {"real_clips": len(real), "rows": rows})


if __name__ == "__main__":
    main()
