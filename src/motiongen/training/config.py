"""Configs as dataclasses, read from short YAML files with `section.key=value` overrides.

A run config has three sections: `data` (where and how to read clips), `model` (the model's own
dataclass, chosen by `model.name`) and `train` (the trainer's). Unknown keys are an error.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from motiongen.errors import MotionGenError


@dataclass
class DataConfig:
    path: str = "${MOTIONGEN_DATA}/humanact12"  # a dataset folder; ${VAR} expands from the environment
    format: str = "auto"
    length: int = 60  # training window in frames
    scale: float = 1.0  # positions are multiplied by this before training (CMU: 1/20, PROTOCOL §1)
    mirror: bool = False  # left/right mirroring as augmentation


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
    out_dir: str = "runs/default"
    device: str = "auto"  # auto|cpu|cuda
    threads: int = 0  # torch CPU threads; 0 keeps torch's default


def _convert(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if origin is Literal:
        if value not in typing.get_args(tp):
            raise MotionGenError(f"{where}: {value!r} is not one of {list(typing.get_args(tp))}")
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if isinstance(value, str):
            value = [v for v in value.strip("()[] ").split(",") if v.strip()]
        return tuple(_convert(v, a, where) for v, a in zip(value, args))
    if origin is typing.Union:  # Optional[X]
        if value is None or value == "null":
            return None
        return _convert(value, [a for a in typing.get_args(tp) if a is not type(None)][0], where)
    try:
        if tp is bool:
            if isinstance(value, str):
                if value.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(value)
                return value.lower() in ("true", "1", "yes")
            return bool(value)
        if tp in (int, float, str):
            if tp is int and isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            return tp(float(value)) if tp is int and isinstance(value, str) and "e" in value.lower() else tp(value)
    except (TypeError, ValueError):
        raise MotionGenError(f"{where}: {value!r} is not a valid {getattr(tp, '__name__', tp)}") from None
    return value


def from_dict(cls: type, d: dict, where: str) -> Any:
    """Build dataclass `cls` from a dict, converting types and refusing unknown keys."""
    if d is None:
        d = {}
    if not isinstance(d, dict):
        raise MotionGenError(f"{where}: expected a mapping, got {type(d).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    unknown = sorted(set(d) - set(fields))
    if unknown:
        raise MotionGenError(f"{where}: unknown key(s) {', '.join(unknown)}; known: {', '.join(fields)}")
    return cls(**{k: _convert(v, hints[k], f"{where}.{k}") for k, v in d.items()})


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


def parse_overrides(items: list[str]) -> dict:
    """['train.steps=10', 'model.hidden=64'] -> nested dict, values parsed as YAML scalars."""
    out: dict = {}
    for item in items:
        if "=" not in item:
            raise MotionGenError(f"override {item!r} must look like section.key=value")
        key, value = item.split("=", 1)
        parts = key.strip().split(".")
        if len(parts) != 2:
            raise MotionGenError(f"override {item!r}: the key must be section.key (data., model., train.)")
        out.setdefault(parts[0], {})[parts[1]] = yaml.safe_load(value) if value != "" else ""
    return out


def merge(base: dict, extra: dict) -> dict:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k].update(v)
        else:
            out[k] = v
    return out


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


def load_yaml(path: str | Path) -> dict:
    try:
        d = yaml.safe_load(Path(path).read_text())
    except FileNotFoundError:
        raise MotionGenError(f"{path}: config file not found") from None
    except yaml.YAMLError as e:
        raise MotionGenError(f"{path}: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(d, dict):
        raise MotionGenError(f"{path}: a config must be a mapping with data/model/train sections")
    if "base" in d:  # a config may extend another one, relative to itself
        base = load_yaml(Path(path).parent / d.pop("base"))
        d = merge(base, d)
    return d
