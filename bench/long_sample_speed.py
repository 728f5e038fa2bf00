"""Sampling speed at long lengths: motions/s and frames/s for 60, 240 and 1,200 frames at batch 1
and 256, for the shipped Action2Motion model, GlocalNet and the GPDM (HumanAct12), in one process each."""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import write  # noqa: E402

MODELS = ("humanact12", "glocal_humanact12", "gpdm_humanact12")
LENGTHS = (60, 240, 1200)
BATCHES = (1, 256)


def one(model: str, batch: int, length: int) -> None:
    from motiongen.api import load_pretrained

    gen = load_pretrained(model)
    labels = np.arange(batch) % len(gen.action_names)
    gen.sample_labels(labels, min(length, 60), 0)  # warm-up
    reps = max(1, int(2400 / (batch * length) ** 0.5)) if batch == 1 else 2
    t = time.perf_counter()
    for r in range(reps):
        gen.sample_labels(labels, length, r)
    dt = (time.perf_counter() - t) / reps
    print(f"{batch / dt} {batch * length / dt}")


def main() -> None:
    if len(sys.argv) > 4 and sys.argv[1] == "--one":
        return one(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
    out = {"models": list(MODELS)}
    for model in MODELS:
        for batch in BATCHES:
            for length in LENGTHS:
                r = subprocess.run([sys.executable, __file__, "--one", model, str(batch), str(length)],
                                   capture_output=True, text=True, check=True)  # fmt: skip
                motions, frames = map(float, r.stdout.split()[-2:])
                out[f"{model}_batch{batch}_len{length}_motions_per_s"] = round(motions, 2)
                out[f"{model}_batch{batch}_len{length}_frames_per_s"] = round(frames, 0)
                print(model, batch, length, round(motions, 2), round(frames))
    write("long_sample_speed", out)


if __name__ == "__main__":
    main()
