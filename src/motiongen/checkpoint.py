"""Checkpoint directories: config.json + model.safetensors (+ trainer_state.pt to resume).

This module knows the folder layout and nothing about models: building a model from config.json
is the registry's job (`motiongen.models.registry.load_checkpoint`).

A training run's folder holds `checkpoint/` (replaced whole at each save) beside its logs; a
recipe's run folder holds `recipe.json` and one such folder per phase, and stands for its last
phase's checkpoint.

config.json carries everything needed to rebuild the model: the resolved run config, the data
facts the model was sized from (joints, classes, skeleton, label names, fps, scale, length) and
the package version. The directory is written under a temporary name and renamed into place.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from motiongen.errors import MotionGenError

PRETRAINED = Path(__file__).resolve().parent / "pretrained"


def save_checkpoint(
    path: str | Path, model: torch.nn.Module | dict[str, torch.Tensor], meta: dict[str, Any],
    trainer_state: dict[str, Any] | None = None,
) -> Path:  # fmt: skip
    """Write a checkpoint folder from a model (or its state dict) and its config.json record."""
    from motiongen import __version__

    path = Path(path)
    weights = model if isinstance(model, dict) else model.state_dict()
    state = {k: v.detach().contiguous().cpu() for k, v in weights.items()}
    for name, v in state.items():
        if v.is_floating_point() and not torch.isfinite(v).all():
            raise MotionGenError(f"{path}: weight {name} holds NaN or Inf; a checkpoint is never written with them")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.tmp-"))
    tmp.chmod(0o755)
    try:
        (tmp / "config.json").write_text(json.dumps({**meta, "version": __version__}, indent=1))
        save_file(state, str(tmp / "model.safetensors"))
        if trainer_state is not None:
            torch.save(trainer_state, tmp / "trainer_state.pt")
        for f in tmp.iterdir():  # safetensors writes its file private (0600); a run folder is for sharing
            f.chmod(0o644)
        old = path.with_name(f".{path.name}.old")
        if path.exists():
            if old.exists():
                shutil.rmtree(old)
            os.replace(path, old)
        os.replace(tmp, path)
        if old.exists():
            shutil.rmtree(old)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return path


def _recover(path: Path) -> None:
    """A kill between save_checkpoint's two renames leaves only `.NAME.old`: put it back."""
    old = path.with_name(f".{path.name}.old")
    if not path.exists() and (old / "config.json").exists():
        os.replace(old, path)


def phase_folder(run_dir: str | Path, index: int, name: str) -> Path:
    """Where phase `index` (0-based) of a recipe run keeps its run folder: RUN/NN_name."""
    return Path(run_dir) / f"{index + 1:02d}_{name}"


def resolve_checkpoint(name_or_path: str | Path) -> Path:
    """A checkpoint folder, or the name of a shipped one (e.g. 'humanact12')."""
    p = Path(name_or_path)
    _recover(p)
    _recover(p / "checkpoint")
    if (p / "config.json").exists():
        return p
    if (p / "checkpoint" / "config.json").exists():  # a training run's folder
        return p / "checkpoint"
    if (p / "recipe.json").exists():  # a recipe's run folder: its last phase that has a checkpoint
        try:
            names = [ph["name"] for ph in json.loads((p / "recipe.json").read_text())["phases"]]
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise MotionGenError(f"{p / 'recipe.json'}: not a readable recipe record ({e})") from None
        for i in reversed(range(len(names))):
            ckpt = phase_folder(p, i, names[i]) / "checkpoint"
            if (ckpt / "config.json").exists():
                return ckpt
    if (PRETRAINED / str(name_or_path) / "config.json").exists():
        return PRETRAINED / str(name_or_path)
    shipped = (
        sorted(d.name for d in PRETRAINED.iterdir() if (d / "config.json").exists()) if PRETRAINED.exists() else []
    )
    raise MotionGenError(f"{name_or_path}: no checkpoint there (a folder with config.json, or one of {shipped})")


def read_meta(path: str | Path) -> dict:
    p = resolve_checkpoint(path)
    try:
        meta = json.loads((p / "config.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise MotionGenError(f"{p / 'config.json'}: unreadable ({str(e)[:120]})") from None
    if not isinstance(meta, dict):
        raise MotionGenError(f"{p / 'config.json'}: not a checkpoint's config (a JSON {type(meta).__name__})")
    return meta


def named_modules(model: torch.nn.Module, names: tuple[str, ...], option: str) -> dict[str, torch.nn.Module]:
    """The model's modules of these names (as `model.named_modules()` calls them); a name it lacks
    is a one-line error naming the option that asked for it."""
    modules = dict(model.named_modules())
    unknown = [m for m in names if m not in modules]
    if unknown:
        raise MotionGenError(f"{option}: the model has no module {', '.join(unknown)}")
    return {m: modules[m] for m in names}


def check_finite_weights(state: dict[str, torch.Tensor], where: str) -> None:
    """Weights with NaN or Inf make every output NaN: refused when read, as they are when written."""
    for name, v in state.items():
        if isinstance(v, torch.Tensor) and v.is_floating_point() and not torch.isfinite(v).all():
            raise MotionGenError(f"{where}: weight {name} holds NaN or Inf (a broken checkpoint)")


def load_weights(model: torch.nn.Module, path: str | Path, keep: tuple[str, ...] = ()) -> torch.nn.Module:
    """Load a checkpoint's model.safetensors into `model`, strictly; one-line errors. The modules
    named in `keep` (name prefixes) keep the model's own weights, whether the file has them or not."""
    p = resolve_checkpoint(path)
    try:
        state = load_file(str(p / "model.safetensors"))
    except (FileNotFoundError, SafetensorError, OSError) as e:
        raise MotionGenError(f"{p / 'model.safetensors'}: unreadable weights ({e})") from None
    check_finite_weights(state, str(p / "model.safetensors"))
    if keep:
        modules = named_modules(model, keep, "train.reinit")
        own = {f"{m}.{k}": v for m, module in modules.items() for k, v in module.state_dict().items()}
        state = {k: v for k, v in state.items() if not k.startswith(tuple(f"{m}." for m in keep))} | own
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as e:
        first = str(e).splitlines()[1].strip() if len(str(e).splitlines()) > 1 else str(e)
        raise MotionGenError(f"{p / 'model.safetensors'}: weights do not fit the config ({first})") from None
    return model


def load_trainer_state(path: str | Path) -> dict:
    f = resolve_checkpoint(path) / "trainer_state.pt"
    if not f.exists():
        raise MotionGenError(f"{path}: no trainer_state.pt to resume from")
    try:
        return torch.load(f, map_location="cpu", weights_only=True)
    except Exception as e:
        raise MotionGenError(f"{f}: unreadable trainer state ({type(e).__name__}: {str(e)[:120]})") from None
