"""GlocalNet's LocGen noise scale matched to the data, with no evaluator: the `local_temperature` at
which long samples' mean joint speed equals the real clips' (every frame of every HumanAct12
clip). Samples one set the size and class mix of the data (240 frames, seed 12345, never an
evaluation seed) at each scale of a grid, and interpolates linearly between the two grid points
that bracket the real speed. Writes `bench/results/local_temperature_NAME.json`.

    MOTIONGEN_DATA=... python bench/local_temperature.py --checkpoint CKPT --name run5
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, write  # noqa: E402

from motiongen.api import load_pretrained  # noqa: E402
from motiongen.data import load_dataset  # noqa: E402
from motiongen.metrics import core  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--name", required=True)
    p.add_argument("--length", type=int, default=240)
    p.add_argument("--grid", type=float, nargs="+", default=[0.0, 0.25, 0.5, 0.75, 1.0])
    args = p.parse_args()
    ds = load_dataset(data_root() / "humanact12")
    steps = [len(c) - 1 for c in ds.clips]  # the clips' mean joint speed over all their frames, pooled
    real = sum(core.joint_speed(c[None]) * n for c, n in zip(ds.clips, steps)) / sum(steps)
    model = load_pretrained(args.checkpoint)
    labels = np.asarray(ds.actions)
    speeds = {}
    for t in args.grid:
        x = model.sample_labels(labels, args.length, seed=12345, local_temperature=t)
        speeds[t] = core.joint_speed(x)
        print(f"local_temperature {t}: {100 * speeds[t]:.3f} cm/frame (real {100 * real:.3f})", flush=True)
    grid = sorted(speeds)
    chosen = None
    for a, b in zip(grid, grid[1:]):
        if (speeds[a] - real) * (speeds[b] - real) <= 0 and speeds[a] != speeds[b]:
            chosen = a + (real - speeds[a]) * (b - a) / (speeds[b] - speeds[a])
            break
    write(f"local_temperature_{args.name}", {
        "checkpoint": args.checkpoint, "length": args.length, "seed": 12345,
        "real_clips_speed_cm_per_frame": round(100 * real, 4),
        "speed_cm_per_frame": {str(t): round(100 * v, 4) for t, v in speeds.items()},
        "chosen_local_temperature": None if chosen is None else round(chosen, 3),
    })  # fmt: skip


if __name__ == "__main__":
    main()
