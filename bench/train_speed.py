"""Training speed of Action2Motion and its extension on HumanAct12: steps/s at batch 128 (60 frames)."""

import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, peak_rss_mb, write  # noqa: E402

from motiongen.data import load_dataset  # noqa: E402
from motiongen.models import build_model  # noqa: E402
from motiongen.models.a2m import A2MConfig  # noqa: E402
from motiongen.training.config import DataConfig, RunConfig, TrainConfig  # noqa: E402
from motiongen.training.run import data_facts  # noqa: E402
from motiongen.training.trainer import Trainer  # noqa: E402

# (row name, the model's options): the published model, each extension option, both, and Lie
RUNS = [
    ("a2m_humanact12", {}),
    ("a2m_ipg_humanact12", {"initial_pose_generator": True}),
    ("a2m_gcn_humanact12", {"decoder": "gcn"}),
    ("a2m_ipg_gcn_humanact12", {"initial_pose_generator": True, "decoder": "gcn"}),
    ("a2m_ipg_gcn_lie_humanact12", {"initial_pose_generator": True, "decoder": "gcn", "representation": "lie"}),
]


def main(steps: int = 60) -> None:
    ds = load_dataset(data_root() / "humanact12")
    out = {"batch_size": 128, "length": 60, "steps_timed": steps, "threads": torch.get_num_threads()}
    for name, options in RUNS:
        cfg = RunConfig(DataConfig(length=60), A2MConfig(**options), TrainConfig(batch_size=128, lr=2e-4))
        model = build_model(cfg.model, data_facts(ds, cfg))
        trainer = Trainer(model, cfg.train, ds.batcher(60, 1.0, False, 0, "cpu"), {})
        trainer.train_step(0)  # warm-up
        t = time.perf_counter()
        for s in range(1, steps + 1):
            trainer.train_step(s)
        out[f"{name}_steps_per_s"] = round(steps / (time.perf_counter() - t), 3)
    out["peak_rss_mb"] = round(peak_rss_mb(), 1)
    write("train_speed", out)


if __name__ == "__main__":
    main()
