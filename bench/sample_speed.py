"""Sampling speed of the shipped HumanAct12 model: motions/s for 60 frames at batch 1 and 1024,
and peak memory (each batch size measured in its own process)."""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import peak_rss_mb, write  # noqa: E402


def one(batch: int) -> None:
    from motiongen.api import load_pretrained

    gen = load_pretrained("humanact12")
    labels = np.arange(batch) % len(gen.action_names)
    gen.sample_labels(labels, 60, 0)  # warm-up
    reps = 20 if batch == 1 else 3
    t = time.perf_counter()
    for r in range(reps):
        gen.sample_labels(labels, 60, r)
    rate = batch * reps / (time.perf_counter() - t)
    print(f"{rate} {peak_rss_mb()}")


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--one":
        return one(int(sys.argv[2]))
    out = {"length": 60, "model": "humanact12"}
    for batch in (1, 1024):
        r = subprocess.run([sys.executable, __file__, "--one", str(batch)], capture_output=True, text=True, check=True)
        rate, rss = map(float, r.stdout.split()[-2:])
        out[f"batch_{batch}_motions_per_s"] = round(rate, 1)
        out[f"batch_{batch}_peak_rss_mb"] = round(rss, 1)
    write("sample_speed", out)


if __name__ == "__main__":
    main()
