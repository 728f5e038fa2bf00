"""MotionFlow's sampling speed beside the shipped Action2Motion extension and GlocalNet, in one run:
60-frame motions at batch 1 (ms per motion) and batch 1024 (motions/s), the models taking turns
each repetition (medians), and MotionFlow's matrix-product FLOPs per motion against this machine's
measured float32 GEMM peak (issue #32's speed lines). The shipped checkpoints by default; any
other MotionFlow checkpoint with --flow; the distilled one-step student (`--fast`, its own
defaults: 1 step, no guidance) beside them when it exists. Writes `bench/results/flow_speed.json`.
Needs no data.

    python bench/flow_speed.py [--flow flow_humanact12] [--fast flow_humanact12_1step] [--reps 5]
"""

import argparse
import os
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import write  # noqa: E402
from roofline import flops, gemm_rate  # noqa: E402
from speed_vs_original import interleaved  # noqa: E402

from motiongen.models import load_checkpoint  # noqa: E402

T = 60


def sampler(model, batch: int, **options):
    action = torch.arange(batch) % model.num_classes
    g = torch.Generator().manual_seed(0)
    return lambda: model.sample(action, T, g, **options)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--flow", default="flow_humanact12")
    p.add_argument("--fast", default="flow_humanact12_1step", help="'' to leave it out")
    p.add_argument("--reps", type=int, default=5)
    args = p.parse_args()
    torch.set_num_threads(2)
    models = {"flow": load_checkpoint(args.flow)[0], "a2m_extension": load_checkpoint("humanact12")[0],
              "glocal": load_checkpoint("glocal_humanact12")[0]}  # fmt: skip
    out = {"length": T, "flow_checkpoint": args.flow, "reps": args.reps,
           "load_average_before": [round(v, 2) for v in os.getloadavg()],
           "flow_default_steps": models["flow"].config.steps,
           "flow_default_guidance": models["flow"].config.guidance}  # fmt: skip
    runs = {"a2m_extension": (models["a2m_extension"], {}), "glocal": (models["glocal"], {})}
    flow_runs = {f"flow_steps{s}": (models["flow"], {"steps": s}) for s in (1, 2, 4)}  # at the default guidance
    # without guidance: half the work
    flow_runs.update({f"flow_steps{s}_guidance1": (models["flow"], {"steps": s, "guidance": 1.0})
                      for s in (1, 4)})  # fmt: skip
    if args.fast:
        fast = load_checkpoint(args.fast)[0]
        out.update(fast_checkpoint=args.fast, fast_steps=fast.config.steps, fast_guidance=fast.config.guidance)
        flow_runs["flow_fast"] = (fast, {})
    runs.update(flow_runs)
    for batch, reps in ((1, args.reps * 6), (1024, args.reps)):
        m = interleaved({k: sampler(v, batch, **o) for k, (v, o) in runs.items()}, reps)
        for k, v in m.items():
            out[f"batch{batch}_{k}_ms_per_motion"] = round(1e3 * v / batch, 3)
            out[f"batch{batch}_{k}_motions_per_s"] = round(batch / v, 1)
        print(batch, m, flush=True)
    peak = max(gemm_rate(2048, 2048, 2048), gemm_rate(15360, 192, 576))
    out["peak_gflops"] = round(peak, 1)
    for k, (model, o) in flow_runs.items():
        with torch.inference_mode():
            f = flops(sampler(model, 1024, **o)) / 1024
        rate = out[f"batch1024_{k}_motions_per_s"]
        out.update({f"{k}_mflop_per_motion": round(f / 1e6, 2),
                    f"{k}_gflops_at_batch1024": round(f * rate / 1e9, 1),
                    f"{k}_share_of_peak": round(f * rate / (peak * 1e9), 3)})  # fmt: skip
    out["goals"] = {"batch1_ms": 10, "batch1024_motions_per_s": 1000, "share_of_peak": 0.5}
    write("flow_speed", out)


if __name__ == "__main__":
    main()
