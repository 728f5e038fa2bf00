"""`motiongen train`: config -> dataset -> model -> the one Trainer, with resume and torchrun."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

import torch
import torch.distributed as dist

from motiongen.checkpoint import load_trainer_state, load_weights, read_meta
from motiongen.data import load_dataset
from motiongen.data.dataset import MotionDataset
from motiongen.errors import MotionGenError
from motiongen.training.config import RunConfig, build_run_config, load_yaml, merge, parse_overrides
from motiongen.training.registry import MODEL_CONFIGS, build_model
from motiongen.training.trainer import (
    CheckpointHook,
    EvalHook,
    ProgressHook,
    Trainer,
    WindowBatcher,
    setup_distributed,
)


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


def warm_start(model: torch.nn.Module, init_from: str, facts: dict) -> dict:
    """Load another checkpoint's weights into `model` (same model config, same data layout):
    training continues from them with a fresh optimiser and schedule, e.g. in a later session.
    Returns what config.json records as `parent`: that checkpoint's run config, step and parent."""
    other = read_meta(init_from)
    for key in ("num_joints", "action_names", "skeleton"):
        if other["data"].get(key) != facts[key]:
            raise MotionGenError(
                f"train.init_from {init_from}: trained on other {key.replace('_', ' ')} than this data"
            )
    load_weights(model, init_from)
    parent = {"checkpoint": str(init_from), "step": other.get("step"), "run": other["run"]}
    if "parent" in other:
        parent["parent"] = other["parent"]
    return parent


EVAL_METRICS = ("fid", "accuracy", "diversity", "multimodality")


def protocol_eval(cfg: RunConfig, ds: MotionDataset, meta: dict) -> Callable[[torch.nn.Module, int], dict]:
    """The periodic evaluation: one replication of the protocol (PROTOCOL §3-§4, no MMD) of the
    model being trained against the training data, seeded by the step. A progress signal for
    choosing when to stop, not a result to report (that is `motiongen evaluate`, 20 replications)."""
    from motiongen.api import Generator
    from motiongen.metrics.evaluator import load_evaluator
    from motiongen.metrics.protocol import ModelSource, run_protocol

    if not cfg.train.eval_evaluator:
        raise MotionGenError("train.eval_every needs train.eval_evaluator (humanact12, cmu, or a folder)")
    ev = load_evaluator(cfg.train.eval_evaluator, ds.skeleton.num_joints, ds.num_classes, ds.skeleton.name)

    def evaluate(model: torch.nn.Module, step: int) -> dict:
        gen = Generator(model, meta)
        src = ModelSource("model", lambda labels, length, seed: gen.sample_labels(labels, length, seed))
        rows = run_protocol(ds.clips, ds.actions, ds.num_classes, ds.skeleton, ds.fps, ev, [src], reps=1,
                            seed=step, with_mmd=False, progress=False)  # fmt: skip
        return {k: round(v, 4) for k, (v, _) in rows[1].summary().items() if k in EVAL_METRICS}

    return evaluate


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
    model = build_model(cfg.model, facts)
    meta = {"run": cfg.to_dict(), "data": facts}  # facts carry the label names and the skeleton
    if resume:  # a resumed warm start keeps its lineage
        parent = read_meta(resume).get("parent")
    else:
        parent = warm_start(model, cfg.train.init_from, facts) if cfg.train.init_from else None
    if parent:
        meta["parent"] = parent
    model = model.to(device)
    batcher = WindowBatcher(
        ds, cfg.data.length, cfg.data.scale, 0.5 if cfg.data.mirror else 0.0, cfg.train.seed, device
    )
    out = Path(cfg.train.out_dir)
    if not dist.is_initialized() or dist.get_rank() == 0:
        out.mkdir(parents=True, exist_ok=True)
    hooks = [CheckpointHook(cfg.train.ckpt_every)]
    if not quiet:
        hooks.insert(0, ProgressHook(cfg.train.log_every, out / "log.jsonl"))
    if cfg.train.eval_every:
        if not hasattr(model, "sample"):
            raise MotionGenError(f"train.eval_every: model {cfg.model.name!r} does not generate motions")
        hooks.append(EvalHook(cfg.train.eval_every, protocol_eval(cfg, ds, meta), out / "eval.jsonl"))
    trainer = Trainer(model, cfg.train, batcher, meta, hooks + list(extra_hooks or []))
    if resume:
        load_weights(model, resume)
        trainer.load_state_dict(load_trainer_state(resume))
        if trainer.step >= cfg.train.steps:
            raise MotionGenError(f"{resume}: already at step {trainer.step} of {cfg.train.steps}; raise train.steps")
    trainer.fit()
    if dist.is_initialized():  # leave the process group cleanly: gloo threads alive at exit abort the process
        dist.barrier()
        dist.destroy_process_group()
    return trainer
