"""How fast issue #22's goals could possibly run on this machine. Throughput (batch 1024, the
training step): the arithmetic each path needs (matrix-product FLOPs counted by
`torch.utils.flop_counter.FlopCounterMode`, forward and backward) against the fastest float32
matrix products measured here (2 threads, the shapes the models use and one large square
product), so a goal above the bound needs less arithmetic or lower precision, not less
overhead. Latency (batch 1): the operations one sample dispatches (counted by a
`TorchDispatchMode`) times the measured cost of the cheapest ones, `torch.gru_cell` apart. Same
models and sizes as `bench/speed_vs_original.py` (random weights, HumanAct12's sizes, 60
frames). Writes `bench/results/roofline.json`.

    python bench/roofline.py
"""

import json
import sys
import time
from pathlib import Path

import torch
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import FlopCounterMode

sys.path.insert(0, str(Path(__file__).parent))
from common import RESULTS, write  # noqa: E402
from speed_vs_original import CLASSES, PLAIN, SHIPPED, T, original, ours, sampler, trainer_step  # noqa: E402

from motiongen.skeleton import get_skeleton  # noqa: E402


def flops(fn) -> int:
    with FlopCounterMode(display=False) as fc:
        fn()
    return fc.get_total_flops()


class OpCount(TorchDispatchMode):
    def __init__(self):
        super().__init__()
        self.ops: dict[str, int] = {}

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        self.ops[str(func)] = self.ops.get(str(func), 0) + 1
        return func(*args, **(kwargs or {}))


def per_call_us(fn, calls: int = 20000) -> float:
    for _ in range(100):
        fn()
    t = time.perf_counter()
    for _ in range(calls):
        fn()
    return 1e6 * (time.perf_counter() - t) / calls


def gemm_rate(m: int, k: int, n: int, seconds: float = 1.0) -> float:
    """Best GFLOP/s of (m x k) @ (k x n) in float32 over about `seconds`, in blocks of calls."""
    a, b, out = torch.randn(m, k), torch.randn(k, n), torch.empty(m, n)
    calls = max(1, int(2e8 // (2 * m * k * n)))
    best, end = 0.0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        t = time.perf_counter()
        for _ in range(calls):
            torch.mm(a, b, out=out)
        best = max(best, 2 * m * k * n * calls / (time.perf_counter() - t) / 1e9)
    return best


def _flow_model():
    """The default generator (MotionFlow's one-step student), or its recipe's architecture with
    random weights where it is not shipped."""
    from motiongen import DEFAULT_GENERATOR
    from motiongen.checkpoint import PRETRAINED
    from motiongen.models import load_checkpoint
    from motiongen.models.flow import FlowConfig, MotionFlow
    from motiongen.training.recipe import load_recipe

    if (PRETRAINED / DEFAULT_GENERATOR).exists():
        return load_checkpoint(DEFAULT_GENERATOR)[0]
    phases = load_recipe(Path(__file__).resolve().parent.parent / "configs" / f"{DEFAULT_GENERATOR}.yaml")
    model_cfg = phases[-1].config.model
    assert isinstance(model_cfg, FlowConfig)
    return MotionFlow(model_cfg, 24, CLASSES, get_skeleton("smpl24"), T).eval()


def main() -> None:
    torch.set_num_threads(2)
    rates = {
        "gru_step_1024x128x384": gemm_rate(1024, 128, 384),
        "gru_step_128x128x384": gemm_rate(128, 128, 384),
        "gcn_embed_1024x128x768": gemm_rate(1024, 128, 768),
        "square_2048": gemm_rate(2048, 2048, 2048),
    }
    peak = max(rates.values())
    out = {"float32_gemm_gflops": {k: round(v, 1) for k, v in rates.items()}, "peak_gflops": round(peak, 1)}
    with torch.inference_mode():
        for name, model in (("shipped", ours(SHIPPED)), ("plain", ours(PLAIN)), ("original", original())):
            f = flops(sampler(model, 1024))
            out[f"sample_batch1024_{name}_gflop"] = round(f / 1e9, 2)
            out[f"sample_batch1024_{name}_max_motions_per_s_at_peak"] = round(1024 / (f / (peak * 1e9)))
    flow = _flow_model()
    with torch.inference_mode():  # MotionFlow (issue #32): FLOPs per 60-frame motion at the default's own settings
        action = torch.arange(1024) % CLASSES
        f = flops(lambda: flow.sample(action, T, seed=0))
    out["sample_batch1024_flow_gflop"] = round(f / 1e9, 2)
    out["sample_batch1024_flow_mflop_per_motion"] = round(f / 1024 / 1e6, 1)
    out["sample_batch1024_flow_max_motions_per_s_at_peak"] = round(1024 / (f / (peak * 1e9)))
    for name, model in (("shipped", ours(SHIPPED)), ("plain", ours(PLAIN)), ("original", original())):
        fns = trainer_step(model)
        f = 0.6 * flops(fns[True]) + 0.4 * flops(fns[False])  # the 60% own-prediction mix
        out[f"train_step_batch128_{name}_gflop"] = round(f / 1e9, 2)
        out[f"train_step_batch128_{name}_min_ms_at_peak"] = round(1e3 * f / (peak * 1e9), 1)
    with torch.inference_mode():  # batch 1: what one sample dispatches, and the cheapest cost of each
        x, h, w_ih, w_hh, b = (
            torch.randn(1, 128),
            torch.randn(1, 128),
            torch.randn(384, 128),
            torch.randn(384, 128),
            torch.randn(384),
        )
        gru_us = per_call_us(lambda: torch.gru_cell(x, h, w_ih, w_hh, b, b))
        op_us = per_call_us(lambda: torch.add(x, h))
        out["batch1_gru_cell_us"], out["batch1_cheapest_op_us"] = round(gru_us, 2), round(op_us, 2)
        for name, model in (("shipped", ours(SHIPPED)), ("plain", ours(PLAIN)), ("original", original())):
            fn = sampler(model, 1)
            fn()
            with OpCount() as c:
                fn()
            gru = c.ops.get("aten.gru_cell.default", 0)
            out[f"sample_batch1_{name}_ops"] = sum(c.ops.values())
            out[f"sample_batch1_{name}_gru_cells"] = gru
            out[f"sample_batch1_{name}_floor_ms"] = round((gru * gru_us + (sum(c.ops.values()) - gru) * op_us) / 1e3, 2)
    measured = RESULTS / "speed_vs_original.json"
    if measured.exists():  # the goals as the measured original sets them
        m = json.loads(measured.read_text())
        out["goal_sample_batch1024_motions_per_s"] = 10_000
        out["goal_train_step_ms"] = round(m["train_step_batch128_original_ms"] / 3, 1)
        out["measured_from"] = f"speed_vs_original.json of {m['date']}"
    out["note"] = f"{T} frames; FLOPs of matrix products only (element-wise work is extra)"
    write("roofline", out)


if __name__ == "__main__":
    main()
