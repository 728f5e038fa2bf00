"""The model registry: `model.name` in a config -> the class registered under it; loading any checkpoint.

Each model file registers its class beside it (detectron2's `@META_ARCH_REGISTRY.register()`):

    @register_model("a2m")
    class ActionToMotion(nn.Module):
        config_class = A2MConfig                 # the dataclass behind `model:` in a config
        train_step = "supervised"                # how the trainer steps it; None: fitted by fit(dataset)

        @classmethod
        def from_config(cls, cfg, facts): ...    # facts: the data's (num_joints, num_classes, skeleton, ...)

`import motiongen.models` imports every model file, so every class is registered before a
checkpoint is loaded; loading needs no training code.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from motiongen.checkpoint import load_weights, read_meta, resolve_checkpoint, save_checkpoint
from motiongen.config import from_dict
from motiongen.errors import MotionGenError

MODELS: dict[str, type] = {}


def register_model(name: str):
    """Class decorator: make `model.name: NAME` in a config build this class."""

    def deco(cls: type) -> type:
        if name in MODELS and MODELS[name] is not cls:
            raise ValueError(f"model name {name!r} is registered twice ({MODELS[name].__name__}, {cls.__name__})")
        for attr in ("config_class", "from_config"):
            if not hasattr(cls, attr):
                raise TypeError(f"{cls.__name__} needs `{attr}` to be registered")
        cls.model_name = name
        MODELS[name] = cls
        return cls

    return deco


def model_class(name: str, where: str = "config") -> type:
    if name not in MODELS:
        raise MotionGenError(f"{where}: unknown model {name!r}; registered: {', '.join(sorted(MODELS))}")
    return MODELS[name]


def model_configs() -> dict[str, type]:
    """model name -> its config dataclass (what `training.config` builds `model:` sections with)."""
    return {name: cls.config_class for name, cls in MODELS.items()}


def check_modality(cls, modality: str, where: str) -> None:
    """A model takes the data modalities it declares (`modalities`, else its one `modality`)."""
    takes = getattr(cls, "modalities", (getattr(cls, "modality", "joints3d"),))
    if modality not in takes:
        raise MotionGenError(f"{where}: data modality {modality!r} does not fit model {cls.__name__} "
                             f"({', '.join(takes)})")  # fmt: skip


def build_model(model_cfg: Any, data_facts: dict) -> torch.nn.Module:
    """The registered class of `model_cfg.name`, built from its config and the data's facts."""
    cls = model_class(model_cfg.name)
    check_modality(cls, data_facts.get("modality", "joints3d"), f"model {model_cfg.name!r}")
    return cls.from_config(model_cfg, data_facts)


def build_model_from_meta(meta: dict, where: str) -> torch.nn.Module:
    try:
        model_cfg = meta["run"]["model"]
        name = model_cfg["name"]
        data = meta["data"]
        if not isinstance(model_cfg, dict) or not isinstance(data, dict) or not isinstance(name, str):
            raise TypeError
    except (KeyError, TypeError):
        raise MotionGenError(f"{where}: config.json lacks run.model / data (not a motiongen checkpoint)") from None
    cls = model_class(name, f"{where}: config.json")
    modality = data.get("modality", "joints3d")  # checkpoints before modalities were recorded hold 3D joints
    check_modality(cls, modality, where)
    cfg = from_dict(cls.config_class, model_cfg, f"{where}: config.json: model")
    try:
        return cls.from_config(cfg, data)
    except MotionGenError as e:
        raise MotionGenError(f"{where}: {e}") from None
    except (KeyError, TypeError, ValueError, RuntimeError, IndexError) as e:
        what = f"missing {e}" if isinstance(e, KeyError) else str(e).splitlines()[0][:160]
        raise MotionGenError(f"{where}: config.json does not describe a buildable model ({what})") from None


def load_checkpoint(path: str | Path) -> tuple[torch.nn.Module, dict]:
    """Rebuild the model from config.json and load its weights strictly (eval mode)."""
    p = resolve_checkpoint(path)
    meta = read_meta(p)
    model = load_weights(build_model_from_meta(meta, str(p)), p)
    return model.eval(), meta


def load_frozen(path: str | Path, kind: str, where: str) -> tuple[torch.nn.Module, dict]:
    """A checkpoint that another model's losses read but never train (a critic, a teacher, a
    GPDM): loaded in eval mode without gradients, or a one-line error if it is not a `kind`."""
    model, meta = load_checkpoint(path)
    if type(model).__name__ != kind:
        raise MotionGenError(f"{where} {path} is a {type(model).__name__}, not a {kind}")
    return model.requires_grad_(False), meta


def export_half(src: str | Path, dst: str | Path) -> Path:
    """A checkpoint for shipping: its parameters as float16 (half the size), buffers as they were,
    no trainer state. Loading casts them back to the model's float32; the shipped file's numbers
    are measured on these rounded weights.

        python -c "from motiongen.models.registry import export_half as e; e('runs/X/checkpoint', 'PATH')"
    """
    model, meta = load_checkpoint(src)
    params = {name for name, _ in model.named_parameters()}
    state = {k: (v.half() if k in params else v) for k, v in model.state_dict().items()}
    return save_checkpoint(dst, state, {k: v for k, v in meta.items() if k != "version"})
