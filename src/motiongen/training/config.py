"""Configs as dataclasses, read from short YAML files with `section.key=value` overrides.

A run config has three sections: `data` (where and how to read clips), `model` (the model's own
dataclass, chosen by `model.name`) and `train` (the trainer's). Unknown keys are an error.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

from motiongen.config import from_dict, load_yaml, merge, parse_overrides
from motiongen.errors import MotionGenError

__all__ = ["DataConfig", "TrainConfig", "RunConfig", "build_run_config", "from_dict", "load_yaml", "merge",
           "parse_overrides"]  # fmt: skip


@dataclass
class DataConfig:
    path: str = "${MOTIONGEN_DATA}/humanact12"  # a dataset folder; ${VAR} expands from the environment
    format: str = "auto"
    length: int = 60  # training window in frames
    scale: float = 1.0  # positions are multiplied by this before training (CMU: 1/20, PROTOCOL §1)
    mirror: bool = False  # left/right mirroring as augmentation
    pad_mask: bool = False  # batches carry a mask of each window's real frames (padding repeats the last pose)


@dataclass
class TrainConfig:
    steps: int = 1000
    batch_size: int = 128  # the global batch, split across processes under torchrun
    lr: float = 2e-4
    weight_decay: float = 0.0
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-8  # Adam's eps (our losses are means over frames, not sums)
    grad_clip: float = 1.0  # max gradient norm; 0 disables
    schedule: Literal["constant", "cosine", "step"] = "constant"
    warmup_steps: int = 0
    seed: int = 0
    log_every: int = 50
    ckpt_every: int = 500
    eval_every: int = 0  # 0: no periodic evaluation; else one protocol replication (no MMD) per `eval_every` steps
    eval_evaluator: str = ""  # the evaluator for it: a shipped name (humanact12, cmu) or a folder/file
    init_from: str = ""  # start from this checkpoint's weights (a shipped name or a folder), fresh optimiser
    discriminator_lr_ratio: float = 1.0  # adversarial steps: the discriminator's lr over the generator's
    image_pool: int = 0  # adversarial steps: past fakes kept for the discriminator (0: none)
    out_dir: str = "runs/default"
    device: str = "auto"  # auto|cpu|cuda
    threads: int = 0  # torch CPU threads; 0 keeps torch's default


@dataclass
class RunConfig:
    data: DataConfig = field(default_factory=DataConfig)
    model: Any = None  # a model config dataclass (has a `name` field)
    train: TrainConfig = field(default_factory=TrainConfig)

    def to_dict(self) -> dict:
        return {
            "data": dataclasses.asdict(self.data),
            "model": dataclasses.asdict(self.model),
            "train": dataclasses.asdict(self.train),
        }


def build_run_config(raw: dict, model_configs: dict[str, type]) -> RunConfig:
    unknown = sorted(set(raw) - {"data", "model", "train"})
    if unknown:
        raise MotionGenError(f"config: unknown section(s) {', '.join(unknown)}; known: data, model, train")
    model = dict(raw.get("model") or {})
    name = model.get("name")
    if name not in model_configs:
        raise MotionGenError(f"config: model.name must be one of {sorted(model_configs)}, got {name!r}")
    return RunConfig(
        data=from_dict(DataConfig, raw.get("data"), "data"),
        model=from_dict(model_configs[name], model, "model"),
        train=from_dict(TrainConfig, raw.get("train"), "train"),
    )
