"""Python API: load a trained (or shipped) generator and sample motions in dataset units.

    from motiongen import api
    gen = api.load_pretrained("humanact12")
    motions = gen.sample(["walk", "sit"], num=2, length=60, seed=0)   # (4, 60, 24, 3) numpy
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from motiongen.errors import MotionGenError
from motiongen.skeleton import Skeleton
from motiongen.training.checkpoint import load_checkpoint


@dataclass
class Generator:
    """A trained model with the data facts it needs to speak in dataset units and action names."""

    model: torch.nn.Module
    meta: dict

    @property
    def action_names(self) -> list[str]:
        return list(self.meta["action_names"])

    @property
    def skeleton(self) -> Skeleton:
        return Skeleton.from_dict(self.meta["data"]["skeleton"])

    @property
    def fps(self) -> float:
        return float(self.meta["data"]["fps"])

    @property
    def scale(self) -> float:
        return float(self.meta["data"]["scale"])

    def action_indices(self, actions: list[str | int] | str) -> np.ndarray:
        if isinstance(actions, str):
            actions = self.action_names if actions == "all" else [actions]
        out = []
        lookup = {n.lower().replace(" ", "_"): i for i, n in enumerate(self.action_names)}
        for a in actions:
            if isinstance(a, (int, np.integer)):
                if not 0 <= a < len(self.action_names):
                    raise MotionGenError(f"action index {a} is outside 0..{len(self.action_names) - 1}")
                out.append(int(a))
                continue
            key = str(a).strip().lower().replace(" ", "_")
            if key not in lookup:
                raise MotionGenError(f"unknown action {a!r}: choose from {', '.join(self.action_names)} or all")
            out.append(lookup[key])
        return np.array(out, dtype=np.int64)

    def sample_labels(
        self,
        labels: np.ndarray,
        length: int,
        seed: int,
        batch_size: int = 1024,
        initial_pose: np.ndarray | None = None,
        noise: dict | None = None,
        action_weights: np.ndarray | None = None,
    ) -> np.ndarray:
        """Motions (N, length, J, 3) in dataset units for action indices (N,); same seed, same motions."""
        g = torch.Generator().manual_seed(int(seed))
        out = []
        for i in range(0, len(labels), batch_size):
            sl = slice(i, i + batch_size)
            a = torch.as_tensor(labels[sl], dtype=torch.long)
            nz = noise or self.model.make_noise(len(a), length, g)
            if noise is not None:
                nz = {k: v[sl] for k, v in noise.items()}
            init = None
            if initial_pose is not None:
                init = torch.as_tensor(np.broadcast_to(initial_pose * self.scale, (len(a),) + initial_pose.shape[-2:]))
            w = None if action_weights is None else torch.as_tensor(action_weights[sl])
            x = self.model.sample(a, length, noise=nz, action_weights=w, initial_pose=init)
            out.append(x.numpy() / self.scale)
        return np.concatenate(out).astype(np.float32)

    def sample(self, actions: list[str | int] | str, num: int = 1, length: int = 60, seed: int = 0) -> np.ndarray:
        labels = np.repeat(self.action_indices(actions), num)
        return self.sample_labels(labels, length, seed)


def load_pretrained(name_or_path: str | Path) -> Generator:
    """A shipped model by name ('humanact12', 'cmu') or any checkpoint/run folder."""
    model, meta = load_checkpoint(name_or_path)
    if not hasattr(model, "sample"):
        raise MotionGenError(f"{name_or_path}: holds a {type(model).__name__}, not a generator")
    return Generator(model, meta)
