"""The action-recognition network behind FID, accuracy, diversity and multimodality (PROTOCOL §1).

Same layout and parameter names as the evaluator Action2Motion published, so its legacy
`torch.save` files load into this class. Loading never executes code from a file: our own
weights are safetensors, the legacy files go through `torch.load(weights_only=True)`.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from motiongen.checkpoint import resolve_checkpoint
from motiongen.errors import MotionGenError


@dataclass
class EvaluatorConfig:
    name: str = "evaluator"
    hidden: int = 128
    layers: int = 2
    features: int = 30


def protocol_defaults(skeleton_name: str) -> tuple[int, float]:
    """(clip length L, position scale) of PROTOCOL §1 for a layout; other layouts use (60, 1)."""
    return {"smpl24": (60, 1.0), "cmu20": (100, 1.0 / 20)}.get(skeleton_name, (60, 1.0))


class MotionEvaluator(nn.Module):
    """GRU(J*3 -> 128, 2 layers) -> last hidden -> Linear 128->30 -> tanh (features) -> Linear 30->C."""

    def __init__(self, cfg: EvaluatorConfig, num_joints: int, num_classes: int):
        super().__init__()
        self.config = cfg
        self.num_joints, self.num_classes = num_joints, num_classes
        self.recurrent = nn.GRU(num_joints * 3, cfg.hidden, cfg.layers, batch_first=True)
        self.linear1 = nn.Linear(cfg.hidden, cfg.features)
        self.linear2 = nn.Linear(cfg.features, num_classes)

    def features_and_logits(self, motion: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """motion (B, L, J, 3), already prepared (§2) -> features (B, 30), logits (B, C)."""
        out, _ = self.recurrent(motion.flatten(2))  # zero initial state (PROTOCOL §1)
        feats = torch.tanh(self.linear1(out[:, -1]))
        return feats, self.linear2(feats)

    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Training losses for the one trainer: cross-entropy of the action."""
        _, logits = self.features_and_logits(batch["motion"])
        loss = nn.functional.cross_entropy(logits, batch["action"])
        with torch.no_grad():
            acc = (logits.argmax(-1) == batch["action"]).float().mean()
        return {"ce": loss, "_acc": acc}

    @torch.no_grad()
    def embed(self, motion: np.ndarray, batch_size: int = 2048) -> tuple[np.ndarray, np.ndarray]:
        """Features (N, 30) and logits (N, C) for prepared clips (N, L, J, 3), as float64 numpy."""
        self.eval()
        feats, logits = [], []
        for i in range(0, len(motion), batch_size):
            f, l = self.features_and_logits(torch.as_tensor(motion[i : i + batch_size], dtype=torch.float32))
            feats.append(f.double().numpy())
            logits.append(l.double().numpy())
        return np.concatenate(feats), np.concatenate(logits)


@dataclass
class LoadedEvaluator:
    """An evaluator network with the preparation it expects (clip length, scale) and its source."""

    net: MotionEvaluator
    length: int
    scale: float
    source: str
    action_names: list[str] | None = None


def _expected_shapes(num_joints: int, num_classes: int, cfg: EvaluatorConfig) -> dict[str, tuple[int, ...]]:
    return {k: tuple(v.shape) for k, v in MotionEvaluator(cfg, num_joints, num_classes).state_dict().items()}


def _check_state_dict(state: dict, num_joints: int, num_classes: int, where: str) -> None:
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise MotionGenError(f"{where}: 'model' is not a state dict of tensors")
    expected = _expected_shapes(num_joints, num_classes, EvaluatorConfig())
    missing = sorted(set(expected) - set(state))
    if missing:
        raise MotionGenError(f"{where}: missing evaluator parameter(s) {', '.join(missing)}")
    extra = sorted(set(state) - set(expected))
    if extra:
        raise MotionGenError(f"{where}: unexpected evaluator parameter(s) {', '.join(extra)}")
    for k, shape in expected.items():
        if tuple(state[k].shape) != shape:
            raise MotionGenError(f"{where}: parameter {k} has shape {tuple(state[k].shape)}, expected {shape}")


def load_legacy_evaluator(path: str | Path, num_joints: int, num_classes: int) -> MotionEvaluator:
    """A published Action2Motion evaluator file: a legacy (non-zip) torch.save of {'model': state_dict, ...}."""
    try:
        obj = torch.load(str(path), map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise MotionGenError(f"{path}: file not found") from None
    except pickle.UnpicklingError as e:
        msg = str(e).splitlines()[0][:160]
        raise MotionGenError(f"{path}: refused to load: the file holds more than weights ({msg})") from None
    except Exception as e:  # torch raises many types for a corrupt file
        raise MotionGenError(f"{path}: not a readable torch file ({type(e).__name__}: {str(e)[:120]})") from None
    state = obj.get("model") if isinstance(obj, dict) and "model" in obj else obj
    _check_state_dict(state, num_joints, num_classes, str(path))
    net = MotionEvaluator(EvaluatorConfig(), num_joints, num_classes)
    net.load_state_dict({k: v.float() for k, v in state.items()}, strict=True)
    return net.eval()


def load_evaluator(name_or_path: str | Path, num_joints: int, num_classes: int, skeleton_name: str) -> LoadedEvaluator:
    """A shipped evaluator by dataset name ('humanact12', 'cmu'), one of our checkpoint folders,
    or a published legacy evaluator file."""
    p = Path(name_or_path)
    if not p.exists():  # a shipped evaluator's name: the checkpoint resolver finds it
        p = resolve_checkpoint(f"evaluator_{name_or_path}")
    if p.is_dir():
        from motiongen.training.registry import load_checkpoint  # the registry imports this module

        net, meta = load_checkpoint(p)
        if not isinstance(net, MotionEvaluator):
            raise MotionGenError(f"{p}: not an evaluator checkpoint (it holds model {meta['run']['model']['name']!r})")
        if net.num_joints != num_joints or net.num_classes != num_classes:
            raise MotionGenError(
                f"{p}: evaluator is for {net.num_joints} joints and {net.num_classes} classes, "
                f"the data has {num_joints} joints and {num_classes} classes"
            )
        facts = meta["data"]
        return LoadedEvaluator(net, facts["length"], facts["scale"], str(p), facts["action_names"])
    if p.is_file():
        length, scale = protocol_defaults(skeleton_name)
        return LoadedEvaluator(load_legacy_evaluator(p, num_joints, num_classes), length, scale, str(p))
    raise MotionGenError(f"{name_or_path}: no such evaluator (a folder, a legacy .tar/.pt file, or humanact12|cmu)")
