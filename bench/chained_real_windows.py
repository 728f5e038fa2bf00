"""Real motion continued past its clip's end, scored like a model's long samples: what #18's
windowed lines ask of natural continuation under this protocol.

Each HumanAct12 clip starts one long "sample" and is continued by chaining
(`data.batching.WindowBatcher.chained_window`: blended in 8 frames into one of the 4 same-action
clips whose first pose is nearest its last, and so on; what GlocalNet's run 4 trained on), then
cut into consecutive 60-frame windows and scored by `evaluate_windows` against the protocol's
real windows (random crops, clips shorter than 60 frames padded with their last pose).
Writes bench/results/windows_real_chained_240.{json,md,png}.

    python bench/chained_real_windows.py [--reps 20] [--no-mmd]
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import RESULTS, data_root  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--length", type=int, default=240)
    ap.add_argument("--no-mmd", action="store_true")
    args = ap.parse_args()

    from motiongen.data import load_dataset
    from motiongen.metrics.protocol import evaluator_for
    from motiongen.metrics.windows import evaluate_windows, format_windows, write_windows

    ds = load_dataset(data_root() / "humanact12")
    ev = evaluator_for(ds)
    chain = ds.batcher(args.length, 1.0, False, 0, chain_clips=True, chain_blend=8)
    by_class = [np.flatnonzero(ds.actions == c) for c in range(ds.num_classes)]

    def draw(labels: np.ndarray, length: int, seed: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        out = np.zeros((len(labels), length, ds.skeleton.num_joints, 3), np.float32)
        for c in range(ds.num_classes):  # each clip of class c starts one chain (all of them, once each)
            where = np.flatnonzero(labels == c)
            starts = rng.choice(by_class[c], len(where), replace=len(where) > len(by_class[c]))
            for k, i in zip(where, starts):
                out[k] = chain.chained_window(int(i), rng)[:length]
        return out

    res = evaluate_windows(ds, ev, [("real clips, chained", draw)], args.length, 60, args.reps, 0, not args.no_mmd)
    title = f"humanact12, real clips continued by chaining, {args.length} frames in 60-frame windows, {args.reps} reps"
    print(format_windows(res, title))
    info = {"title": title, "data": str(ds.source), "evaluator": str(ev.source), "reps": args.reps, "seed": 0,
            "action_names": list(ds.action_names)}  # fmt: skip
    for f in write_windows(res, RESULTS / f"windows_real_chained_{args.length}", info):
        print("wrote", f)


if __name__ == "__main__":
    main()
