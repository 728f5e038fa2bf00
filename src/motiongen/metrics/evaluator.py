"""Loading the protocol's evaluator (PROTOCOL §1): a shipped one, a checkpoint folder, or a
legacy file Action2Motion published, with the preparation it expects (clip length, scale).

The network itself is `motiongen.models.evaluator.MotionEvaluator`. Loading never executes code
from a file: our own weights are safetensors, the legacy files go through
`torch.load(weights_only=True)`.
"""

from __future__ import annotations

import pickle
import re
from dataclasses import dataclass
from pathlib import Path

import torch

from motiongen.checkpoint import check_finite_weights, resolve_checkpoint
from motiongen.errors import MotionGenError
from motiongen.models.evaluator import EvaluatorConfig, MotionEvaluator
from motiongen.models.registry import load_checkpoint

__all__ = ["EvaluatorConfig", "MotionEvaluator", "LoadedEvaluator", "load_evaluator", "load_legacy_evaluator",
           "PROTOCOLS", "dataset_protocol"]  # fmt: skip


@dataclass(frozen=True)
class DatasetProtocol:
    """What the protocol fixes per dataset (PROTOCOL §1): clip length L, position scale, shipped evaluator."""

    length: int
    scale: float
    evaluator: str | None  # the shipped evaluator's name, for `load_evaluator`


# The one per-dataset protocol table, keyed by skeleton layout; other layouts use (60, 1, none).
PROTOCOLS = {
    "smpl24": DatasetProtocol(60, 1.0, "humanact12"),
    "cmu20": DatasetProtocol(100, 1.0 / 20, "cmu"),
}


def dataset_protocol(skeleton_name: str) -> DatasetProtocol:
    return PROTOCOLS.get(skeleton_name, DatasetProtocol(60, 1.0, None))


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
    check_finite_weights(state, where)


def load_legacy_evaluator(path: str | Path, num_joints: int, num_classes: int) -> MotionEvaluator:
    """A published Action2Motion evaluator file: a legacy (non-zip) torch.save of {'model': state_dict, ...}."""
    try:
        obj = torch.load(str(path), map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise MotionGenError(f"{path}: file not found") from None
    except pickle.UnpicklingError as e:
        # torch's own message is paragraphs long; say what it means in one sentence, naming what it found
        found = re.search(r"(?:GLOBAL|global) ([\w.]+)", str(e))
        what = f" ({found.group(1)})" if found else ""
        raise MotionGenError(
            f"{path}: refused to load: the file holds code or objects{what}, not only weights"
        ) from None
    except Exception as e:  # torch raises many types for a corrupt file
        first = (str(e).splitlines() or [""])[0]
        first = first if len(first) <= 120 else first[:117].rsplit(" ", 1)[0] + " ..."
        raise MotionGenError(f"{path}: not a readable torch file ({type(e).__name__}: {first})") from None
    state = obj.get("model") if isinstance(obj, dict) and "model" in obj else obj
    _check_state_dict(state, num_joints, num_classes, str(path))
    net = MotionEvaluator(EvaluatorConfig(), num_joints, num_classes)
    net.load_state_dict({k: v.float() for k, v in state.items()}, strict=True)
    return net.eval()


def load_evaluator(name_or_path: str | Path, num_joints: int, num_classes: int, skeleton_name: str) -> LoadedEvaluator:
    """A shipped evaluator by dataset name ('humanact12', 'cmu', 'humanact12_seed1') or folder name
    ('evaluator_humanact12_seed1'), one of our checkpoint folders,
    or a published legacy evaluator file, which gets the layout's protocol preparation (`PROTOCOLS`);
    our checkpoints record their own."""
    p = Path(name_or_path)
    if not p.exists():
        if p.suffix or len(p.parts) > 1:  # a path, not a shipped evaluator's name
            raise MotionGenError(f"{p}: no such evaluator file or folder")
        name = str(name_or_path)  # 'humanact12' or the folder's own name, 'evaluator_humanact12_seed1'
        p = resolve_checkpoint(name if name.startswith("evaluator_") else f"evaluator_{name}")
    if p.is_dir():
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
        proto = dataset_protocol(skeleton_name)
        return LoadedEvaluator(load_legacy_evaluator(p, num_joints, num_classes), proto.length, proto.scale, str(p))
    raise MotionGenError(f"{name_or_path}: no such evaluator (a folder, a legacy .tar/.pt file, or humanact12|cmu)")
