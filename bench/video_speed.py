"""Generation speed of the pose-guided video generator at 64x64, side by side in one run: the
paper's size (64 filters, 9 blocks, 7x7 first layer), the issue's lighter reference (32 / 6), the
first shipped one (16 / 4, 7x7), the shipped one (warp, 16 / 4, 3x3) and the same with run 9's
background plate, each rendering 30 frames
of one reference image per call (one clip, as `motiongen video` does); then the
shipped size through `render_frames`, plain and with run 14's test-time mirroring, and the limb
warp's (`video_weizmann_limb`) through it. The rows are called in turn, one call each per round
(`--rounds`), and each row reports its median over the rounds (and its best and worst), so a slow
spell of the machine falls on every row alike.
Writes bench/results/video_speed.json.

    python bench/video_speed.py [--threads 2]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from common import timed_rounds, write

from motiongen.models.posegan import PoseGAN, PoseGANConfig
from motiongen.skeleton import builtin_skeleton

VARIANTS = {
    "paper: resnet 64 filters, 9 blocks, 7x7 stem": dict(filters=64, blocks=9, stem_kernel=7, generator="resnet"),
    "resnet 32 / 6, 7x7 stem": dict(filters=32, blocks=6, stem_kernel=7, generator="resnet"),
    "first shipped: resnet 16 / 4, 7x7 stem": dict(filters=16, blocks=4, stem_kernel=7, generator="resnet"),
    "resnet 16 / 4, 3x3 stem": dict(filters=16, blocks=4, stem_kernel=3, generator="resnet"),
    "warp 16 / 4, 7x7 stem": dict(filters=16, blocks=4, stem_kernel=7, generator="warp"),
    "shipped: warp 16 / 4, 3x3 stem": dict(filters=16, blocks=4, stem_kernel=3, generator="warp"),
    "warp 32 / 6, 3x3 stem (run 21's size)": dict(filters=32, blocks=6, stem_kernel=3, generator="warp"),
    "warp 16 / 4, 3x3 stem, background plate (run 9, not shipped)": dict(
        filters=16, blocks=4, stem_kernel=3, generator="warp", plate=True
    ),
    "warp 16 / 4, 3x3 stem, limb warp (run 16)": dict(
        filters=16, blocks=4, stem_kernel=3, generator="warp", limb_warp=True
    ),
    "warp 16 / 4, 3x3 stem, limb warp as skinning (run 17)": dict(
        filters=16, blocks=4, stem_kernel=3, generator="warp", limb_warp=True, limb_blend="coordinates"
    ),
    "warp 16 / 4, 3x3 stem, limb warp, plate where the body left (run 20)": dict(
        filters=16, blocks=4, stem_kernel=3, generator="warp", limb_warp=True, plate=True, plate_vacated=True
    ),
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=7, help="rounds; each calls every row once, in turn")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    sk = builtin_skeleton("mediapipe15")
    bones = sk.bones
    g = torch.Generator().manual_seed(0)
    ref = torch.rand(1, 3, 64, 64, generator=g) * 2 - 1
    pose = torch.rand(args.frames, 15, 2, generator=g) * 40 + 12
    calls, params = {}, {}
    for name, kw in VARIANTS.items():
        m = PoseGAN(PoseGANConfig(**kw), bones).eval()
        params[name] = round(sum(p.numel() for p in m.generator.parameters()) / 1e6, 3)

        def call(m=m):
            with torch.inference_mode():
                m.render(ref, pose, pose[:1])  # one reference for every frame, as render_frames calls it

        calls[name] = call
    # the shipped sizes through render_frames (uint8 in and out, as `motiongen video`), plain and with
    # run 14's test-time mirroring (each frame made twice)
    img = ((ref[0].permute(1, 2, 0) + 1) * 127.5).round().byte().numpy()
    shipped = PoseGAN(PoseGANConfig(**VARIANTS["shipped: warp 16 / 4, 3x3 stem"]), bones, 0, sk.mirror_permutation)
    limb = PoseGAN(
        PoseGANConfig(**VARIANTS["warp 16 / 4, 3x3 stem, limb warp (run 16)"]), bones, 0, sk.mirror_permutation
    )
    for name, m, avg in (("shipped, render_frames", shipped.eval(), False),
                         ("shipped, render_frames, mirror_average (run 14)", shipped, True),
                         ("limb warp (video_weizmann_limb), render_frames", limb.eval(), False),
                         ("limb warp, render_frames, mirror_average", limb, True)):  # fmt: skip

        def frames(m=m, avg=avg):
            m.render_frames(img, pose[0].numpy(), pose.numpy(), mirror_average=avg)

        calls[name] = frames
    for call in calls.values():  # warm-up
        call()
    rows = {}
    for name, t in timed_rounds(calls, args.rounds).items():
        fps = sorted(args.frames / x for x in t)
        rows[name] = {"frames_per_s": round(float(np.median(fps)), 1), "frames_per_s_best": round(fps[-1], 1),
                      "frames_per_s_worst": round(fps[0], 1)}  # fmt: skip
        if name in params:
            rows[name]["generator_params_M"] = params[name]
        print(name, rows[name])
    write("video_speed", {"frames_per_call": args.frames, "image_size": 64, "rounds": args.rounds, "rows": rows,
                          "note": "frames_per_s: the median over rounds, each round calling every row once in turn; "
                                  "weights untrained (speed does not depend on them); the pose maps' drawing included"})  # fmt: skip


if __name__ == "__main__":
    main()
