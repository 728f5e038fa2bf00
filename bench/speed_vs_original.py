"""motiongen against the published Action2Motion code, side by side in one process: sampling
(60 frames, batch 1 and 1024) and the training step (batch 128, 60 frames, 60% own-prediction
iterations), random weights at HumanAct12's sizes, repetitions interleaved, medians. The original
modules are `bench/original_a2m.py` (a faithful re-statement, documented there). Writes the
figures, the ratios against the goals of issue #22 and the machine's load to
`bench/results/speed_vs_original.json`. Needs no data.

    python bench/speed_vs_original.py [--reps 7]
"""

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import write  # noqa: E402
from original_a2m import OriginalA2M  # noqa: E402

from motiongen.checkpoint import read_meta  # noqa: E402
from motiongen.config import from_dict  # noqa: E402
from motiongen.models.a2m import A2MConfig, ActionToMotion  # noqa: E402
from motiongen.skeleton import get_skeleton  # noqa: E402
from motiongen.training.config import TrainConfig  # noqa: E402
from motiongen.training.steps import SupervisedStep  # noqa: E402

T, CLASSES = 60, 12
SHIPPED = from_dict(A2MConfig, read_meta("humanact12")["run"]["model"], "humanact12")  # its architecture
PLAIN = A2MConfig()  # Action2Motion as published


def ours(cfg: A2MConfig) -> ActionToMotion:
    torch.manual_seed(0)
    return ActionToMotion(cfg, 24, CLASSES, get_skeleton("smpl24")).eval()


def original() -> OriginalA2M:
    torch.manual_seed(0)
    return OriginalA2M().eval()


def sampler(model, batch: int):
    action = torch.arange(batch) % CLASSES
    if isinstance(model, OriginalA2M):
        return lambda: model.sample(action, T)
    g = torch.Generator().manual_seed(0)
    return lambda: model.sample(action, T, g)


def trainer_step(model, batch: int = 128):
    """One training step with the own-prediction share of 60%: the mean of the two kinds, weighted."""
    motion = torch.randn(batch, T, 24, 3) * 0.3
    action = torch.arange(batch) % CLASSES
    if isinstance(model, OriginalA2M):
        opt = torch.optim.Adam(model.parameters(), lr=2e-4)
        model.train()
        return {
            own: (lambda own=own: model.train_step(motion.flatten(-2), action, opt, not own)) for own in (True, False)
        }
    step = SupervisedStep(model, model, TrainConfig(lr=2e-4))
    out = {}
    for own in (True, False):

        def run(own=own):
            model.config.own_prediction_ratio = 1.0 if own else 0.0
            step.run({"motion": motion, "action": action})

        out[own] = run
    return out


def interleaved(fns: dict, reps: int) -> dict:
    """Median seconds of each function, the functions taking turns each repetition (one warm-up)."""
    times = {k: [] for k in fns}
    for fn in fns.values():
        fn()
    for _ in range(reps):
        for k, fn in fns.items():
            t = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t)
    return {k: statistics.median(v) for k, v in times.items()}


def cli_start() -> dict:
    """Whole-process wall time of `motiongen --help` and `sample --num 1` (median of 3)."""
    out = {}
    for name, argv in (("cli_help_s", ["--help"]),
                       ("cli_sample_one_s", ["sample", "--checkpoint", "humanact12", "--action", "walk", "--num", "1",
                                             "--out", os.devnull + ".npz"])):  # fmt: skip
        ts = []
        for _ in range(3):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "motiongen", *argv], capture_output=True, check=False)
            ts.append(time.perf_counter() - t)
        out[name] = round(statistics.median(ts), 3)
    import_t = subprocess.run([sys.executable, "-X", "importtime", "-c", "import motiongen.cli"],
                              capture_output=True, text=True).stderr.splitlines()  # fmt: skip
    out["import_motiongen_cli_s"] = round(int(import_t[-1].split("|")[1]) / 1e6, 3) if import_t else None
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--reps", type=int, default=7)
    args = p.parse_args()
    torch.set_num_threads(2)
    load = os.getloadavg()
    shipped, plain, orig = ours(SHIPPED), ours(PLAIN), original()
    out = {"length": T, "load_average_before": [round(v, 2) for v in load], "reps": args.reps}
    with torch.inference_mode():
        for batch, reps in ((1, args.reps * 4), (1024, args.reps)):
            m = interleaved({"shipped": sampler(shipped, batch), "plain": sampler(plain, batch),
                             "original": sampler(orig, batch)}, reps)  # fmt: skip
            for k, v in m.items():
                out[f"sample_batch{batch}_{k}_ms_per_motion"] = round(1e3 * v / batch, 3)
                out[f"sample_batch{batch}_{k}_motions_per_s"] = round(batch / v, 1)
            print(batch, m, flush=True)
    names = ("shipped", "plain", "original")
    steps = {name: trainer_step(model) for name, model in zip(names, (ours(SHIPPED), ours(PLAIN), original()))}
    m = interleaved({(n, own): fn for n, d in steps.items() for own, fn in d.items()}, max(3, args.reps // 2))
    for name in names:
        step_s = 0.6 * m[(name, True)] + 0.4 * m[(name, False)]
        out[f"train_step_batch128_{name}_ms"] = round(1e3 * step_s, 1)
        out[f"train_step_batch128_{name}_own_prediction_ms"] = round(1e3 * m[(name, True)], 1)
        out[f"train_step_batch128_{name}_teacher_forced_ms"] = round(1e3 * m[(name, False)], 1)
    print(m, flush=True)
    out.update(cli_start())
    o = out
    out["ratios"] = {
        "sample_batch1_original_over_shipped": round(o["sample_batch1_original_ms_per_motion"]
                                                     / o["sample_batch1_shipped_ms_per_motion"], 2),
        "sample_batch1024_shipped_over_original": round(o["sample_batch1024_shipped_motions_per_s"]
                                                        / o["sample_batch1024_original_motions_per_s"], 2),
        "train_original_over_plain": round(o["train_step_batch128_original_ms"] / o["train_step_batch128_plain_ms"], 2),
        "train_original_over_shipped": round(o["train_step_batch128_original_ms"]
                                             / o["train_step_batch128_shipped_ms"], 2),
    }  # fmt: skip
    out["goals"] = {
        "sample_batch1_shipped_ms_at_most_5": o["sample_batch1_shipped_ms_per_motion"] <= 5,
        "sample_batch1024_shipped_at_least_10000_per_s": o["sample_batch1024_shipped_motions_per_s"] >= 10_000,
        "train_at_least_3x_original": out["ratios"]["train_original_over_plain"] >= 3,
    }
    out["load_average_after"] = [round(v, 2) for v in os.getloadavg()]
    write("speed_vs_original", out)


if __name__ == "__main__":
    main()
