"""Wall time of the full 20-replication protocol on HumanAct12: 1191 real + 1191 generated clips
per replication (a samples file, so no model sampling time), with and without MMD, computed in
full (no cache); and the whole
`motiongen evaluate --checkpoint humanact12` process (sampling included, with MMD) with an empty
cache of the real side and again with it filled (`metrics/cache.py`).

    MOTIONGEN_DATA=... python bench/eval_speed.py [--reps 20] [--process-only]"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, peak_rss_mb, write  # noqa: E402

from motiongen.data import load_dataset  # noqa: E402
from motiongen.data.motionfile import MotionFile  # noqa: E402
from motiongen.data.transforms import crop_or_pad  # noqa: E402
from motiongen.metrics.evaluator import load_evaluator  # noqa: E402
from motiongen.metrics.protocol import FileSource, run_protocol  # noqa: E402


def whole_process(reps: int) -> dict:
    """`motiongen evaluate --checkpoint humanact12` end to end: a cold cache, then a warm one."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "MOTIONGEN_CACHE": cache, "MOTIONGEN_DATA": str(data_root())}
        for name in ("cold_cache", "warm_cache"):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "motiongen", "evaluate", "--checkpoint", "humanact12", "--reps",
                            str(reps), "--quiet"], env=env, check=True, capture_output=True)  # fmt: skip
            out[f"process_seconds_with_mmd_{name}"] = round(time.perf_counter() - t, 1)
            print(name, out[f"process_seconds_with_mmd_{name}"], flush=True)
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--reps", type=int, default=20)
    p.add_argument("--process-only", action="store_true", help="only the whole-process timings")
    args = p.parse_args()
    out = {"reps": args.reps, **whole_process(args.reps)}
    if args.process_only:
        write("eval_speed_process", out)
        return
    ds = load_dataset(data_root() / "humanact12")
    ev = load_evaluator("humanact12", 24, 12, "smpl24")
    rng = np.random.default_rng(123)
    motion = np.stack([crop_or_pad(c, 60, rng) for c in ds.clips])
    src = FileSource(
        "samples", MotionFile(motion, ds.actions, ds.action_names, ds.skeleton, ds.fps, np.full(len(ds), 60))
    )
    out.update({"real_clips": len(ds), "generated_per_rep": len(ds)})
    for mmd in (True, False):
        t = time.perf_counter()
        run_protocol(
            ds.clips,
            ds.actions,
            12,
            ds.skeleton,
            ds.fps,
            ev,
            [src],
            args.reps,
            0,
            with_mmd=mmd,
            progress=False,
            use_cache=False,  # the whole computation, real side included, whatever an earlier run cached
        )
        out[f"seconds_{'with' if mmd else 'without'}_mmd"] = round(time.perf_counter() - t, 2)
    out["peak_rss_mb"] = round(peak_rss_mb(), 1)
    write("eval_speed", out)


if __name__ == "__main__":
    main()
