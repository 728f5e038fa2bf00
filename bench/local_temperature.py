"""A GlocalNet noise scale matched to the data, with no evaluator. Two statistics:

    speed   (`local_temperature`, LocGen's noise): long samples' mean joint speed against the real
            clips' (every frame of every HumanAct12 clip, pooled)
    spread  (`temperature`, GloGen's and the initial pose's noise; LocGen's stays at 1): how far
            apart two motions of one class are, the mean distance between their joints frame by
            frame (root-offset, 60 frames), averaged over 400 same-class pairs per class and over
            the classes by their clip counts, against the same for real windows (random 60-frame
            crops, short clips padded: the protocol's windows)

Samples one set the size and class mix of the data (seed 12345, never an evaluation seed) at each
scale of a grid and interpolates linearly between the two grid points that bracket the real value.
Writes `bench/results/{local_temperature,temperature}_NAME.json`.

    MOTIONGEN_DATA=... python bench/local_temperature.py --checkpoint CKPT --name run5
    MOTIONGEN_DATA=... python bench/local_temperature.py --checkpoint CKPT --name run7 --statistic spread \
        --grid 0.5 0.6 0.7 0.8 0.9 1.0
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, write  # noqa: E402

from motiongen.api import load_pretrained  # noqa: E402
from motiongen.data import load_dataset  # noqa: E402
from motiongen.data.transforms import prepare_batch  # noqa: E402
from motiongen.metrics import core  # noqa: E402

SEED, PAIRS = 12345, 400


def spread(x: np.ndarray, labels: np.ndarray) -> float:
    """Mean joint distance (m) between two motions of one class, frame by frame, class-weighted."""
    rng = np.random.default_rng(SEED)
    out, weights = [], []
    for c in np.unique(labels):
        idx = np.flatnonzero(labels == c)
        i, j = rng.choice(idx, PAIRS), rng.choice(idx, PAIRS)
        keep = i != j
        out.append(np.linalg.norm(x[i[keep]] - x[j[keep]], axis=-1).mean())
        weights.append(len(idx))
    return float(np.average(out, weights=weights))


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--name", required=True)
    p.add_argument("--statistic", choices=["speed", "spread"], default="speed")
    p.add_argument("--length", type=int, default=None, help="frames per sample (speed: 240, spread: 60)")
    p.add_argument("--grid", type=float, nargs="+", default=[0.0, 0.25, 0.5, 0.75, 1.0])
    args = p.parse_args()
    ds = load_dataset(data_root() / "humanact12")
    labels = np.asarray(ds.actions)
    model = load_pretrained(args.checkpoint)
    if args.statistic == "speed":
        option, length, unit = "local_temperature", args.length or 240, "cm/frame"
        steps = [len(c) - 1 for c in ds.clips]  # the clips' mean joint speed over all their frames, pooled
        real = 100 * sum(core.joint_speed(c[None]) * n for c, n in zip(ds.clips, steps)) / sum(steps)

        def measure(t):
            return 100 * core.joint_speed(model.sample_labels(labels, length, seed=SEED, local_temperature=t))
    else:
        option, length, unit = "temperature", args.length or 60, "cm"
        real = 100 * spread(prepare_batch(ds.clips, length, np.random.default_rng(SEED)), labels)

        def measure(t):
            x = model.sample_labels(labels, length, seed=SEED, temperature=t, local_temperature=1.0)
            return 100 * spread(x, labels)  # samples are root-offset, as the real windows

    values = {}
    for t in args.grid:
        values[t] = measure(t)
        print(f"{option} {t}: {values[t]:.3f} {unit} (real {real:.3f})", flush=True)
    grid = sorted(values)
    chosen = None
    for a, b in zip(grid, grid[1:]):
        if (values[a] - real) * (values[b] - real) <= 0 and values[a] != values[b]:
            chosen = a + (real - values[a]) * (b - a) / (values[b] - values[a])
            break
    key, real_key = {"speed": ("speed_cm_per_frame", "real_clips_speed_cm_per_frame"),
                     "spread": ("spread_cm", "real_windows_spread_cm")}[args.statistic]  # fmt: skip
    write(f"{option}_{args.name}", {
        "checkpoint": args.checkpoint, "statistic": args.statistic, "length": length, "seed": SEED,
        real_key: round(real, 4), key: {str(t): round(v, 4) for t, v in values.items()},
        f"chosen_{option}": None if chosen is None else round(chosen, 3),
    })  # fmt: skip


if __name__ == "__main__":
    main()
