"""The action-recognition network behind FID, accuracy, diversity and multimodality (PROTOCOL §1).

Same layout and parameter names as the evaluator Action2Motion published, so its legacy
`torch.save` files load into this class (`motiongen.metrics.evaluator.load_legacy_evaluator`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from motiongen.models.registry import register_model


@dataclass
class EvaluatorConfig:
    name: str = "evaluator"
    hidden: int = 128
    layers: int = 2
    features: int = 30


@register_model("evaluator")
class MotionEvaluator(nn.Module):
    """GRU(J*3 -> 128, 2 layers) -> last hidden -> Linear 128->30 -> tanh (features) -> Linear 30->C."""

    config_class = EvaluatorConfig
    train_step = "supervised"

    @classmethod
    def from_config(cls, cfg: EvaluatorConfig, facts: dict) -> MotionEvaluator:
        return cls(cfg, facts["num_joints"], facts["num_classes"])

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
