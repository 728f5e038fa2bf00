"""Training speed of Action2Motion and its extension on HumanAct12: steps/s at batch 128 (60 frames)."""

import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, peak_rss_mb, write  # noqa: E402

from motiongen.data import load_dataset  # noqa: E402
from motiongen.models import build_model  # noqa: E402
from motiongen.training.run import data_facts, resolve_config  # noqa: E402
from motiongen.training.trainer import Trainer  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
# (row name, config, overrides)
RUNS = [
    ("a2m_humanact12", "a2m_humanact12", []),
    ("a2m_ipg_humanact12", "a2m_ipg_humanact12", []),
    ("a2m_gcn_humanact12", "a2m_gcn_humanact12", []),
    ("a2m_ipg_gcn_humanact12", "a2m_ipg_gcn_humanact12", []),
    ("a2m_ipg_gcn_lie_humanact12", "a2m_ipg_gcn_humanact12", ["model.representation=lie"]),
]


def main(steps: int = 60) -> None:
    ds = load_dataset(data_root() / "humanact12")
    out = {"batch_size": 128, "length": 60, "steps_timed": steps, "threads": torch.get_num_threads()}
    for name, config, overrides in RUNS:
        cfg = resolve_config(str(CONFIGS / f"{config}.yaml"), ["train.threads=0", *overrides], None)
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
