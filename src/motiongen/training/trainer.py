"""The one trainer for every gradient-trained model (minGPT's Trainer, detectron2's hooks).

A model's `forward(batch)` returns named loss terms; names starting with "_" are only logged.
The trainer sums the rest, steps, clips gradients, schedules the learning rate and runs hooks.
Every step reseeds torch from (seed, step) and draws its batch from an rng seeded the same way,
so a resumed run continues exactly where an uninterrupted one would be, and under torchrun each
process takes its slice of the same global batch.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np
import torch
import torch.distributed as dist

from motiongen.checkpoint import save_checkpoint
from motiongen.data.dataset import MotionDataset
from motiongen.data.transforms import crop_or_pad, mirror, root_offset
from motiongen.errors import MotionGenError
from motiongen.training.config import TrainConfig


class WindowBatcher:
    """Random windows of `length` frames (padded if shorter), root-offset, optionally mirrored."""

    def __init__(self, ds: MotionDataset, length: int, scale: float, mirror_prob: float, seed: int, device: str):
        self.clips = [c * scale for c in ds.clips]
        self.actions = ds.actions
        self.skeleton, self.length, self.mirror_prob = ds.skeleton, length, mirror_prob
        self.seed, self.device = seed, device

    def __call__(self, step: int, batch_size: int, rank: int = 0, world: int = 1) -> dict[str, torch.Tensor]:
        rng = np.random.default_rng([self.seed, step])
        index = rng.integers(0, len(self.clips), batch_size)
        windows = []
        for i in index:
            w = root_offset(crop_or_pad(self.clips[i], self.length, rng), self.skeleton.root)
            if self.mirror_prob and rng.random() < self.mirror_prob:
                w = mirror(w, self.skeleton)
            windows.append(w)
        lo, hi = rank * batch_size // world, (rank + 1) * batch_size // world
        motion = torch.as_tensor(np.stack(windows[lo:hi]), dtype=torch.float32, device=self.device)
        return {"motion": motion, "action": torch.as_tensor(self.actions[index[lo:hi]], device=self.device)}


class Hook(Protocol):
    def after_step(self, trainer: Trainer, step: int, logs: dict[str, float]) -> None: ...
    def after_train(self, trainer: Trainer) -> None: ...


@dataclass
class Trainer:
    model: torch.nn.Module
    cfg: TrainConfig
    batcher: Callable[..., dict[str, torch.Tensor]]
    meta: dict[str, Any]  # what config.json records besides the step
    hooks: list[Any] = field(default_factory=list)
    history: list[dict[str, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rank = dist.get_rank() if dist.is_initialized() else 0
        self.world = dist.get_world_size() if dist.is_initialized() else 1
        if self.cfg.batch_size % self.world:
            raise MotionGenError(f"train.batch_size={self.cfg.batch_size} is not divisible by {self.world} processes")
        self.net = self.model
        if self.world > 1:
            self.net = torch.nn.parallel.DistributedDataParallel(self.model)
        self.optimizer = torch.optim.AdamW(
            self.model.parameters(),
            lr=self.cfg.lr,
            betas=self.cfg.betas,
            eps=self.cfg.eps,
            weight_decay=self.cfg.weight_decay,
        )
        self.scheduler = torch.optim.lr_scheduler.LambdaLR(self.optimizer, self._lr_factor)
        self.step = 0

    def _lr_factor(self, step: int) -> float:
        c = self.cfg
        if c.warmup_steps and step < c.warmup_steps:
            return (step + 1) / c.warmup_steps
        if c.schedule == "cosine":
            t = (step - c.warmup_steps) / max(1, c.steps - c.warmup_steps)
            return 0.5 * (1 + math.cos(math.pi * min(t, 1.0)))
        if c.schedule == "step":
            return 0.1 ** int(step >= 0.75 * c.steps)
        return 1.0

    # ---- state ---------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "optimizer": self.optimizer.state_dict(),
            "scheduler": self.scheduler.state_dict(),
            "torch_rng": torch.get_rng_state(),
            "history": [list(h.items()) for h in self.history],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.step = int(state["step"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])
        torch.set_rng_state(state["torch_rng"])
        self.history = [dict(h) for h in state["history"]]

    def save(self, path: str | Path | None = None) -> Path | None:
        if self.rank != 0:
            return None
        meta = {**self.meta, "step": self.step}
        return save_checkpoint(path or Path(self.cfg.out_dir) / "checkpoint", self.model, meta, self.state_dict())

    # ---- loop ----------------------------------------------------------------------------------
    def train_step(self, step: int) -> dict[str, float]:
        torch.manual_seed(self.cfg.seed * 1_000_003 + step)
        batch = self.batcher(step, self.cfg.batch_size, self.rank, self.world)
        self.model.train()
        terms = self.net(batch)
        loss = sum(v for k, v in terms.items() if not k.startswith("_"))
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.cfg.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.cfg.grad_clip)
        self.optimizer.step()
        self.scheduler.step()
        logs = {k.lstrip("_"): float(v.detach()) for k, v in terms.items()}
        logs["loss"] = float(loss.detach())
        return logs

    def fit(self) -> Trainer:
        while self.step < self.cfg.steps:
            logs = self.train_step(self.step)
            self.step += 1
            self.history.append({"step": self.step, **logs})
            for h in self.hooks:
                h.after_step(self, self.step, logs)
        for h in self.hooks:
            h.after_train(self)
        return self


class ProgressHook:
    """A tqdm bar (rank 0) with step, losses, speed and ETA; a JSON line per `every` steps."""

    def __init__(self, every: int, log_file: str | Path | None = None):
        from tqdm.auto import tqdm

        self.every, self.log_file, self._bar, self._tqdm = max(every, 1), log_file, None, tqdm
        self._t0 = time.perf_counter()

    def after_step(self, trainer: Trainer, step: int, logs: dict[str, float]) -> None:
        if trainer.rank != 0:
            return
        if self._bar is None:
            self._bar = self._tqdm(total=trainer.cfg.steps, initial=step - 1, desc="train", dynamic_ncols=True)
        self._bar.update(1)
        if step % self.every == 0 or step == trainer.cfg.steps:
            recent = trainer.history[-self.every :]
            mean = {k: float(np.mean([h[k] for h in recent if k in h])) for k in logs}
            self._bar.set_postfix({k: f"{v:.4g}" for k, v in mean.items()}, refresh=False)
            if self.log_file:
                elapsed = time.perf_counter() - self._t0
                with open(self.log_file, "a") as fh:
                    fh.write(json.dumps({"step": step, "time_s": round(elapsed, 2), **mean}) + "\n")

    def after_train(self, trainer: Trainer) -> None:
        if self._bar is not None:
            self._bar.close()


class CheckpointHook:
    def __init__(self, every: int):
        self.every = every

    def after_step(self, trainer: Trainer, step: int, logs: dict[str, float]) -> None:
        if self.every and step % self.every == 0 and step < trainer.cfg.steps:
            trainer.save()

    def after_train(self, trainer: Trainer) -> None:
        trainer.save()


class EvalHook:
    """Calls fn(model, step) -> dict every `every` steps on rank 0 and records the result."""

    def __init__(self, every: int, fn: Callable[[torch.nn.Module, int], dict[str, float]], log_file: str | Path):
        self.every, self.fn, self.log_file = every, fn, log_file

    def after_step(self, trainer: Trainer, step: int, logs: dict[str, float]) -> None:
        if trainer.rank == 0 and self.every and step % self.every == 0:
            result = self.fn(trainer.model, step)
            with open(self.log_file, "a") as fh:
                fh.write(json.dumps({"step": step, **result}) + "\n")

    def after_train(self, trainer: Trainer) -> None:
        pass


def setup_distributed() -> str:
    """Join the torchrun process group if there is one; return the device to train on."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    cuda = torch.cuda.is_available()
    if world > 1 and not dist.is_initialized():
        dist.init_process_group(backend="nccl" if cuda else "gloo")
    if cuda:
        local = int(os.environ.get("LOCAL_RANK", "0"))
        torch.cuda.set_device(local)
        return f"cuda:{local}"
    return "cpu"
