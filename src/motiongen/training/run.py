"""`motiongen train`: config -> dataset -> model -> the one Trainer, with resume and torchrun."""

from __future__ import annotations

import os
from pathlib import Path

import torch
import torch.distributed as dist

from motiongen.data import load_dataset
from motiongen.data.dataset import MotionDataset
from motiongen.errors import MotionGenError
from motiongen.training.checkpoint import load_trainer_state, read_meta, resolve_checkpoint
from motiongen.training.config import RunConfig, build_run_config, load_yaml, merge, parse_overrides
from motiongen.training.registry import MODEL_CONFIGS, build_model
from motiongen.training.trainer import CheckpointHook, ProgressHook, Trainer, WindowBatcher, setup_distributed


def resolve_config(config: str | None, overrides: list[str], resume: str | None) -> RunConfig:
    """The run config: the resumed run's own config (or a YAML file), then the overrides."""
    if resume:
        raw = read_meta(resume)["run"]  # the run's folder or its checkpoint/ folder
        run_dir = Path(resume).parent if Path(resume).name == "checkpoint" else Path(resume)
        raw["train"]["out_dir"] = str(run_dir)
    elif config:
        raw = load_yaml(config)
    else:
        raise MotionGenError("give --config FILE.yaml (or --resume DIR)")
    return build_run_config(merge(raw, parse_overrides(overrides)), MODEL_CONFIGS)


def data_facts(ds: MotionDataset, cfg: RunConfig) -> dict:
    """What config.json records about the data, and what models are sized from."""
    return {
        "num_joints": ds.skeleton.num_joints,
        "num_classes": ds.num_classes,
        "action_names": ds.action_names,
        "skeleton": ds.skeleton.to_dict(),
        "fps": ds.fps,
        "scale": cfg.data.scale,
        "length": cfg.data.length,
        "source": Path(ds.source).name,
    }


def expand_path(path: str) -> str:
    out = os.path.expandvars(path)
    if "$" in out:
        raise MotionGenError(f"data.path {path!r}: set MOTIONGEN_DATA or pass data.path=FOLDER")
    return out


def train(
    cfg: RunConfig,
    resume: str | None = None,
    dataset: MotionDataset | None = None,
    quiet: bool = False,
    extra_hooks: list | None = None,
) -> Trainer:
    device = setup_distributed() if cfg.train.device in ("auto", "cuda") else "cpu"
    if cfg.train.threads:
        torch.set_num_threads(cfg.train.threads)
    ds = dataset or load_dataset(expand_path(cfg.data.path), cfg.data.format)
    facts = data_facts(ds, cfg)
    torch.manual_seed(cfg.train.seed)  # the initial weights
    model = build_model(cfg.model, facts).to(device)
    batcher = WindowBatcher(
        ds, cfg.data.length, cfg.data.scale, 0.5 if cfg.data.mirror else 0.0, cfg.train.seed, device
    )
    meta = {
        "run": cfg.to_dict(),
        "data": facts,
        "action_names": ds.action_names,
        "skeleton": ds.skeleton.name,
    }
    out = Path(cfg.train.out_dir)
    hooks = [CheckpointHook(cfg.train.ckpt_every)]
    if not quiet:
        hooks.insert(0, ProgressHook(cfg.train.log_every, out / "log.jsonl"))
        if not dist.is_initialized() or dist.get_rank() == 0:
            out.mkdir(parents=True, exist_ok=True)
    trainer = Trainer(model, cfg.train, batcher, meta, hooks + list(extra_hooks or []))
    if resume:
        from safetensors.torch import load_file

        model.load_state_dict(load_file(str(resolve_checkpoint(resume) / "model.safetensors")), strict=True)
        trainer.load_state_dict(load_trainer_state(resume))
        if trainer.step >= cfg.train.steps:
            raise MotionGenError(f"{resume}: already at step {trainer.step} of {cfg.train.steps}; raise train.steps")
    trainer.fit()
    return trainer
