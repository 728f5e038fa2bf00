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
    chain_clips: bool = False  # a window past its clip's end goes on into a same-action clip, not padding
    inner_starts: float = 0.0  # share of windows starting at a random frame of their clip (with pad_mask)
    chain_blend: int = 8  # frames interpolated between chained clips
    split: str = "all"  # a video dataset's persons' split: train, test, all, or a fold (data/video.py SPLITS)


@dataclass
class TrainConfig:
    steps: int = 1000
    batch_size: int = 128  # the global batch, split across processes under torchrun
    lr: float = 2e-4
    weight_decay: float = 0.0
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-8  # Adam's eps (our losses are means over frames, not sums)
    grad_clip: float = 1.0  # max gradient norm; 0 disables
    # linear: constant for the first half of the steps, then linearly to 0
    schedule: Literal["constant", "cosine", "step", "linear"] = "constant"
    warmup_steps: int = 0
    seed: int = 0
    log_every: int = 50
    ckpt_every: int = 500
    eval_every: int = 0  # 0: no periodic evaluation; else one protocol replication (no MMD) per `eval_every` steps
    eval_evaluator: str = ""  # the evaluator for it: a shipped name (humanact12, cmu) or a folder/file
    init_from: str = ""  # start from this checkpoint's weights (a shipped name or a folder), fresh optimiser
    reinit: tuple[str, ...] = ()  # with init_from: modules (name prefixes) that start from fresh weights instead
    freeze: tuple[str, ...] = ()  # modules whose weights this phase leaves as they are (no gradient)
    discriminator_lr_ratio: float = 1.0  # adversarial steps: the discriminator's lr over the generator's
    image_pool: int = 0  # adversarial steps: past fakes kept for the discriminator (0: none)
    # decay of an exponential moving average of the weights (0: off); checkpoints then hold the
    # average, the weights one samples, and carry the raw ones in trainer_state.pt for resume
    ema: float = 0.0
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
    unknown = sorted(map(str, set(raw) - {"data", "model", "train"}))
    if unknown:
        raise MotionGenError(f"config: unknown section(s) {', '.join(unknown)}; known: data, model, train")
    for section in ("data", "model", "train"):
        if raw.get(section) is not None and not isinstance(raw[section], dict):
            raise MotionGenError(f"config: `{section}` must be a mapping of keys, not {raw[section]!r}")
    model = dict(raw.get("model") or {})
    name = model.get("name")
    if name not in model_configs:
        raise MotionGenError(f"config: model.name must be one of {sorted(model_configs)}, got {name!r}")
    cfg = RunConfig(
        data=from_dict(DataConfig, raw.get("data"), "data"),
        model=from_dict(model_configs[name], model, "model"),
        train=from_dict(TrainConfig, raw.get("train"), "train"),
    )
    check_run_config(cfg)
    return cfg


MAX_LENGTH = 10_000  # training window frames: beyond this a batch of 128 no longer fits a laptop's memory
MAX_BATCH = 65_536  # clips per batch: more is a typo, not a batch (100,000,000 ended in a segfault)


def check_run_config(cfg: RunConfig) -> None:
    """Ranges a run needs, refused before any data is read."""
    import math

    t, d = cfg.train, cfg.data
    for key, value, ok in [
        ("train.steps", t.steps, 1 <= t.steps <= 10**9),
        ("train.batch_size", t.batch_size, 1 <= t.batch_size <= MAX_BATCH),
        ("train.betas", list(t.betas), len(t.betas) == 2 and all(0 <= b < 1 for b in t.betas)),
        ("train.eps", t.eps, math.isfinite(t.eps) and t.eps > 0),
        (
            "train.discriminator_lr_ratio",
            t.discriminator_lr_ratio,
            math.isfinite(t.discriminator_lr_ratio) and t.discriminator_lr_ratio > 0,
        ),
        ("train.image_pool", t.image_pool, 0 <= t.image_pool <= 10_000),
        ("train.ema", t.ema, 0 <= t.ema < 1),
        ("train.threads", t.threads, 0 <= t.threads <= 1024),
        ("train.lr", t.lr, math.isfinite(t.lr) and t.lr >= 0),
        ("train.weight_decay", t.weight_decay, math.isfinite(t.weight_decay) and t.weight_decay >= 0),
        ("train.grad_clip", t.grad_clip, math.isfinite(t.grad_clip) and t.grad_clip >= 0),
        ("train.warmup_steps", t.warmup_steps, t.warmup_steps >= 0),
        ("train.log_every", t.log_every, t.log_every >= 0),
        ("train.ckpt_every", t.ckpt_every, t.ckpt_every >= 0),
        ("train.eval_every", t.eval_every, t.eval_every >= 0),
        ("train.seed", t.seed, 0 <= t.seed < 2**63),
        ("data.length", d.length, 1 <= d.length <= MAX_LENGTH),
        ("data.scale", d.scale, math.isfinite(d.scale) and d.scale > 0),
        ("data.chain_blend", d.chain_blend, 0 <= d.chain_blend <= MAX_LENGTH),
        ("data.inner_starts", d.inner_starts, 0 <= d.inner_starts <= 1),
    ]:
        if not ok:
            raise MotionGenError(f"{key}={value} is out of range")
    from motiongen.data.video import SPLITS

    if d.split not in SPLITS:
        raise MotionGenError(f"data.split={d.split!r}: choose {', '.join(SPLITS)}")
    if t.device not in ("auto", "cpu", "cuda"):
        raise MotionGenError(f"train.device={t.device!r}: choose auto, cpu or cuda")
    if t.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise MotionGenError("train.device=cuda: no CUDA device here (train.device=auto uses one when there is)")
