"""Helpers shared by the benchmarks: timing, peak memory, and writing bench/results/NAME.json."""

from __future__ import annotations

import json
import os
import platform
import resource
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def timed(fn, repeat: int = 3) -> float:
    """Best wall time of `repeat` calls, in seconds."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def timed_rounds(fns: dict, rounds: int = 7) -> dict:
    """Wall times in seconds of each of `fns` (name -> callable), called in turn, one call each per
    round, `rounds` rounds: a slow spell of the machine then falls on every row alike, not on one."""
    times = {name: [] for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            t = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t)
    return times


def machine() -> dict:
    import torch

    return {"cpus": os.cpu_count(), "torch_threads": torch.get_num_threads(), "python": platform.python_version(),
            "torch": torch.__version__, "processor": platform.processor() or platform.machine()}  # fmt: skip


def write(name: str, figures: dict) -> Path:
    """Write the figures with the machine they came from. The 1-minute load average is recorded too:
    above the core count, another job shared the machine and its timings are not the machine's own."""
    load = os.getloadavg()[0]
    figures = {**figures, "load_average_1min": round(load, 2)}
    if load > (os.cpu_count() or 1) + 0.5:
        print(f"warning: load average {load:.1f} on {os.cpu_count()} cores: another job ran beside this benchmark")
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"{name}.json"
    out.write_text(
        json.dumps(
            {"benchmark": name, "date": time.strftime("%Y-%m-%d %H:%M"), "machine": machine(), **figures}, indent=1
        )
    )
    print(json.dumps(figures, indent=1))
    print(f"wrote {out}")
    return out


def data_root() -> Path:
    path = os.environ.get("MOTIONGEN_DATA")
    if not path:
        raise SystemExit("set MOTIONGEN_DATA to the folder holding humanact12/ and cmu_a2m/")
    return Path(path)


def interval(values, digits: int = 4) -> list[float]:
    """[mean, 95% interval 1.96 std / sqrt(n)] of per-item values, rounded."""
    import numpy as np

    v = np.asarray(values, dtype=np.float64)
    return [round(float(v.mean()), digits), round(float(1.96 * v.std(ddof=1) / np.sqrt(len(v))), digits)]
