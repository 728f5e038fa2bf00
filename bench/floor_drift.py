"""Where the floor of a long motion goes: per model and action, how far the lowest joint's height
(along the skeleton's up) in the last window of a long motion lies from that in its first window.
The windowed evaluation cannot see it (every window is offset to its own first root, PROTOCOL §2),
and a motion whose floor moves sinks through the ground or floats above it. MotionFlow is
measured with each `floor` sampling option ("window": each later window's known frames offset to
their first root, height too; "motion": horizontally only). Writes bench/results/floor_drift.json.
Needs no data.

    python bench/floor_drift.py [--length 1200] [--num 10]
"""

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import machine, write  # noqa: E402

from motiongen import api  # noqa: E402

MODELS = {  # name -> sampling options to compare
    "flow_humanact12_1step": [{"floor": "window"}, {"floor": "motion"}],
    "flow_humanact12": [{"floor": "window"}, {"floor": "motion"}],
    "glocal_humanact12": [{}],
    "humanact12": [{}],
    "flow_cmu": [{"floor": "window"}, {"floor": "motion"}],
    "glocal_cmu": [{}],
}


def floor_change(gen: api.Generator, length: int, num: int, window: int, **options) -> dict:
    """Per action: mean over `num` motions of the lowest height in the last window minus that in the first, cm."""
    m = gen.sample(gen.action_names, num=num, length=length, seed=0, **options)
    # (N, T, J) metres: samples are in dataset units
    height = m @ np.asarray(gen.skeleton.up) * gen.skeleton.metres_per_unit
    low_first, low_last = height[:, :window].min((1, 2)), height[:, -window:].min((1, 2))
    change = (low_last - low_first).reshape(len(gen.action_names), num).mean(1) * 100
    return {a: round(float(c), 1) for a, c in zip(gen.action_names, change)}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--length", type=int, default=1200)
    p.add_argument("--num", type=int, default=10, help="motions per action")
    p.add_argument("--window", type=int, default=60)
    args = p.parse_args()
    torch.set_num_threads(2)
    out = {"length": args.length, "num_per_action": args.num, "window": args.window, "machine": machine(),
           "unit": "cm, lowest joint's height in the last window minus the first's (negative: sinks)", "models": {}}  # fmt: skip
    for name, runs in MODELS.items():
        gen = api.load_pretrained(name)
        for options in runs:
            key = name + "".join(f" {k}={v}" for k, v in options.items())
            per_action = floor_change(gen, args.length, args.num, args.window, **options)
            mean_abs = float(np.mean(np.abs(list(per_action.values()))))
            out["models"][key] = {"mean_abs_cm": round(mean_abs, 1), "per_action_cm": per_action}
            lo, hi = min(per_action.values()), max(per_action.values())
            print(f"{key:42s} mean |change| {mean_abs:7.1f} cm   worst {lo:8.1f} / {hi:7.1f} cm")
    write("floor_drift", out)


if __name__ == "__main__":
    main()
