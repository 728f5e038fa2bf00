"""The model registry: `model.name` in a config -> (config dataclass, builder); loading any checkpoint."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import torch

from motiongen.checkpoint import load_weights, read_meta, resolve_checkpoint
from motiongen.errors import MotionGenError
from motiongen.metrics.evaluator import EvaluatorConfig, MotionEvaluator
from motiongen.models.a2m import A2MConfig, ActionToMotion
from motiongen.skeleton import Skeleton
from motiongen.training.config import from_dict

# builder(config, data facts) -> model; data facts: num_joints, num_classes, skeleton (dict)
MODELS: dict[str, tuple[type, Callable[[Any, dict], torch.nn.Module]]] = {
    "evaluator": (EvaluatorConfig, lambda cfg, d: MotionEvaluator(cfg, d["num_joints"], d["num_classes"])),
    "a2m": (
        A2MConfig,
        lambda cfg, d: ActionToMotion(cfg, d["num_joints"], d["num_classes"], Skeleton.from_dict(d["skeleton"])),
    ),
}

MODEL_CONFIGS = {name: cfg for name, (cfg, _) in MODELS.items()}


def build_model(model_cfg: Any, data_facts: dict) -> torch.nn.Module:
    return MODELS[model_cfg.name][1](model_cfg, data_facts)


def build_model_from_meta(meta: dict, where: str) -> torch.nn.Module:
    try:
        model_cfg = meta["run"]["model"]
        name = model_cfg["name"]
        data = meta["data"]
    except (KeyError, TypeError):
        raise MotionGenError(f"{where}: config.json lacks run.model / data (not a motiongen checkpoint)") from None
    if name not in MODELS:
        raise MotionGenError(f"{where}: unknown model {name!r} in config.json")
    return build_model(from_dict(MODELS[name][0], model_cfg, "model"), data)


def load_checkpoint(path: str | Path) -> tuple[torch.nn.Module, dict]:
    """Rebuild the model from config.json and load its weights strictly (eval mode)."""
    p = resolve_checkpoint(path)
    meta = read_meta(p)
    model = load_weights(build_model_from_meta(meta, str(p)), p)
    return model.eval(), meta
