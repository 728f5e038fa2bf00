"""MotionFlow's sampling speed beside the shipped Action2Motion extension and GlocalNet, in one run:
60-frame motions at batch 1 (ms per motion) and batch 1024 (motions/s), the models taking turns
each repetition (medians), and MotionFlow's matrix-product FLOPs per motion against this machine's
measured float32 GEMM peak (issue #32's speed lines). The peak is measured in every batch-1024
round beside the models, and each round's share is taken against that round's own peak (their
median and range are reported), since this machine's speed moves within minutes. The shipped
checkpoints by default; any other MotionFlow checkpoint with --flow; the distilled one-step
student (`--fast`, its own defaults: 1 step, no guidance) beside them when it exists, and the
same student with sampling's chunking switched off (`flow_fast_unchunked`: the whole batch of
1024 through the network at once), to show what `SAMPLE_CHUNK` buys. Writes
`bench/results/flow_speed.json`. Needs no data.

    python bench/flow_speed.py [--flow flow_humanact12] [--fast flow_humanact12_1step] [--reps 5]
"""

import argparse
import os
import statistics
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import timed_rounds, write  # noqa: E402
from roofline import flops, gemm_rate  # noqa: E402

from motiongen.models import flow as flow_module  # noqa: E402
from motiongen.models import load_checkpoint  # noqa: E402

T = 60


def sampler(model, batch: int, **options):
    action = torch.arange(batch) % model.num_classes
    g = torch.Generator().manual_seed(0)
    return lambda: model.sample(action, T, g, **options)


def timed(fn, unchunked: bool):
    """fn, or fn with MotionFlow's sampling over the whole batch at once (its chunking switched off)."""
    if not unchunked:
        return fn

    def run():
        flow_module.SAMPLE_CHUNK, chunk = 1 << 30, flow_module.SAMPLE_CHUNK
        try:
            return fn()
        finally:
            flow_module.SAMPLE_CHUNK = chunk

    return run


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
        flow_runs["flow_fast_unchunked"] = (fast, {})  # what SAMPLE_CHUNK buys, in the same rounds
    runs.update(flow_runs)
    with torch.inference_mode():
        mflop = {k: flops(sampler(model, 1024, **o)) / 1024 / 1e6 for k, (model, o) in flow_runs.items()}
    peaks: list[float] = []  # the GEMM peak is measured in every round, beside the models, as the machine's speed moves
    for batch, reps in ((1, args.reps * 6), (1024, args.reps)):
        fns = {k: timed(sampler(v, batch, **o), k.endswith("_unchunked")) for k, (v, o) in runs.items()}
        if batch == 1024:
            fns["gemm_peak"] = lambda: peaks.append(max(gemm_rate(2048, 2048, 2048), gemm_rate(15360, 192, 576)))
        for fn in fns.values():  # one warm-up call each
            fn()
        rounds = timed_rounds(fns, reps)
        for k, v in rounds.items():
            if k == "gemm_peak":
                continue
            med = statistics.median(v)
            out[f"batch{batch}_{k}_ms_per_motion"] = round(1e3 * med / batch, 3)
            out[f"batch{batch}_{k}_motions_per_s"] = round(batch / med, 1)
        print(batch, {k: round(statistics.median(v), 4) for k, v in rounds.items()}, flush=True)
    peaks = peaks[1:]  # the first is the warm-up's
    out["peak_gflops_per_round"] = [round(p, 1) for p in peaks]
    out["peak_gflops"] = round(statistics.median(peaks), 1)
    for k in flow_runs:
        rate = out[f"batch1024_{k}_motions_per_s"]
        # each round's share against that round's own peak, then their median
        shares = [mflop[k] * 1e6 * 1024 / t / (p * 1e9) for t, p in zip(rounds[k], peaks)]
        out.update({f"{k}_mflop_per_motion": round(mflop[k], 2),
                    f"{k}_gflops_at_batch1024": round(mflop[k] * rate / 1e3, 1),
                    f"{k}_share_of_peak": round(statistics.median(shares), 3),
                    f"{k}_share_of_peak_range": [round(min(shares), 3), round(max(shares), 3)]})  # fmt: skip
    out["goals"] = {"batch1_ms": 10, "batch1024_motions_per_s": 1000, "share_of_peak": 0.5}
    write("flow_speed", out)


if __name__ == "__main__":
    main()
