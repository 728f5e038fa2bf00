"""Wall time of the full 20-replication protocol on HumanAct12: 1191 real + 1191 generated clips
per replication (a samples file, so no model sampling time), with and without MMD."""

import argparse
import sys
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


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--reps", type=int, default=20)
    args = p.parse_args()
    ds = load_dataset(data_root() / "humanact12")
    ev = load_evaluator("humanact12", 24, 12, "smpl24")
    rng = np.random.default_rng(123)
    motion = np.stack([crop_or_pad(c, 60, rng) for c in ds.clips])
    src = FileSource(
        "samples", MotionFile(motion, ds.actions, ds.action_names, ds.skeleton, ds.fps, np.full(len(ds), 60))
    )
    out = {"reps": args.reps, "real_clips": len(ds), "generated_per_rep": len(ds)}
    for mmd in (True, False):
        t = time.perf_counter()
        run_protocol(
            ds.clips, ds.actions, 12, ds.skeleton, ds.fps, ev, [src], args.reps, 0, with_mmd=mmd, progress=False
        )
        out[f"seconds_{'with' if mmd else 'without'}_mmd"] = round(time.perf_counter() - t, 2)
    out["peak_rss_mb"] = round(peak_rss_mb(), 1)
    write("eval_speed", out)


if __name__ == "__main__":
    main()
