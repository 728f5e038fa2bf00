"""The one trainer for every model trained by steps (minGPT's Trainer, detectron2's hooks).

The loop, the hooks (before/after train and step), logging, checkpoints and exact resume live
here; what a step does (one optimizer on summed losses, a GAN's two alternating ones) is a small
class in `training/steps.py`, chosen by the model. Every step reseeds torch from (seed, step) and
the dataset's batcher draws its batch from an rng seeded the same way, so a resumed run continues
exactly where an uninterrupted one would be, and under torchrun each process takes its slice of
the same global batch. Models fitted in closed form or by L-BFGS (`fit(dataset) -> self`) skip
the loop (`training.run.train`) and are saved in the same checkpoint format. With `train.ema`
the trainer keeps an exponential moving average of the weights (torch's `AveragedModel`; DiT and
EDM sample from one): checkpoints and the periodic evaluation use the average.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch
import torch.distributed as dist

from motiongen.checkpoint import save_checkpoint
from motiongen.errors import MotionGenError
from motiongen.training.config import TrainConfig
from motiongen.training.steps import STEPS


class HookBase:
    """Called around the loop; override what you need (detectron2's HookBase)."""

    def before_train(self, trainer: Trainer) -> None:
        pass

    def before_step(self, trainer: Trainer, step: int) -> None:
        pass

    def after_step(self, trainer: Trainer, step: int, logs: dict[str, float]) -> None:
        pass

    def after_train(self, trainer: Trainer) -> None:
        pass


@dataclass
class Trainer:
    """The loop: seed, batch, step, log, hooks, checkpoints and exact resume; nothing about the model.

    `batcher(step, batch_size, rank, world) -> batch` is the dataset's; what a step does is the
    `StepBase` the model declares (`model.train_step`, a name in `training.steps.STEPS`)."""

    model: torch.nn.Module
    cfg: TrainConfig
    batcher: Callable[..., dict[str, Any]]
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
        kind = getattr(self.model, "train_step", None)
        if kind not in STEPS:
            raise MotionGenError(f"model {type(self.model).__name__} is not trained by steps (train_step={kind!r})")
        self.stepper = STEPS[kind](self.model, self.net, self.cfg)
        self.step = 0
        self.ema = None
        if self.cfg.ema:
            from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn

            self.ema = AveragedModel(self.model, multi_avg_fn=get_ema_multi_avg_fn(self.cfg.ema))

    def sampled_model(self) -> torch.nn.Module:
        """The weights one samples from: the moving average with `train.ema`, else the trained ones.
        (`AveragedModel` copies the trained model's buffers at every update, such as a flow model's
        statistics, set by its first batch.)"""
        return self.model if self.ema is None else self.ema.module

    def _saved_weights(self) -> dict[str, torch.Tensor]:
        weights = self.model.state_dict()
        if self.ema is not None:  # the average's parameters; buffers (normalisation, counts) as trained
            weights.update(dict(self.ema.module.named_parameters()))
        return weights

    # ---- state ---------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "step": self.step,
            **self.stepper.state_dict(),
            "torch_rng": torch.get_rng_state(),
            "history": [list(h.items()) for h in self.history],
            **({} if self.ema is None else {"ema": self.ema.state_dict(), "raw_weights": self.model.state_dict()}),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.step = int(state["step"])
        self.stepper.load_state_dict(state)
        torch.set_rng_state(state["torch_rng"])
        self.history = [dict(h) for h in state["history"]]
        if self.ema is not None:
            if "ema" not in state:
                raise MotionGenError("train.ema is on, but the run being resumed was trained without it")
            self.model.load_state_dict(state["raw_weights"])  # the checkpoint's own weights are the average
            self.ema.load_state_dict(state["ema"])

    def save(self, path: str | Path | None = None) -> Path | None:
        if self.rank != 0:
            return None
        meta = {**self.meta, "step": self.step}
        return save_checkpoint(path or Path(self.cfg.out_dir) / "checkpoint", self._saved_weights(), meta,
                               self.state_dict())  # fmt: skip

    # ---- loop ----------------------------------------------------------------------------------
    def train_step(self, step: int) -> dict[str, float]:
        torch.manual_seed(self.cfg.seed * 1_000_003 + step)
        batch = self.batcher(step, self.cfg.batch_size, self.rank, self.world)
        logs = self.stepper.run(batch)
        if self.ema is not None:
            self.ema.update_parameters(self.model)
        return logs

    def fit(self) -> Trainer:
        for h in self.hooks:
            h.before_train(self)
        try:
            while self.step < self.cfg.steps:
                for h in self.hooks:
                    h.before_step(self, self.step)
                logs = self.train_step(self.step)
                bad = {k: v for k, v in logs.items() if isinstance(v, float) and not math.isfinite(v)}
                if bad:  # stop at once: the weights after this step are not worth keeping
                    ckpt = Path(self.cfg.out_dir) / "checkpoint" / "config.json"
                    kept = "the last good checkpoint is kept" if ckpt.exists() else "no checkpoint was written"
                    raise MotionGenError(f"{self.cfg.out_dir}: step {self.step + 1}: non-finite loss "
                                         f"({', '.join(f'{k}={v}' for k, v in bad.items())}); training stopped, "
                                         f"{kept} (lower train.lr, or check the data)")  # fmt: skip
                self.step += 1
                self.history.append({"step": self.step, **logs})
                for h in self.hooks:
                    h.after_step(self, self.step, logs)
        except KeyboardInterrupt:  # Ctrl-C: keep every finished step, then stop
            if self.step > 0 and self.rank == 0:
                out = self.save()
                print(f"\ninterrupted at step {self.step}: checkpoint in {out}; continue with "
                      f"`motiongen train --resume {Path(self.cfg.out_dir)}`", file=sys.stderr)  # fmt: skip
            raise
        for h in self.hooks:
            h.after_train(self)
        return self


class ProgressHook(HookBase):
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


class CheckpointHook(HookBase):
    def __init__(self, every: int):
        self.every = every

    def after_step(self, trainer: Trainer, step: int, logs: dict[str, float]) -> None:
        if self.every and step % self.every == 0 and step < trainer.cfg.steps:
            trainer.save()

    def after_train(self, trainer: Trainer) -> None:
        trainer.save()


class EvalHook(HookBase):
    """Calls fn(model, step) -> dict every `every` steps on rank 0 and records the result."""

    def __init__(self, every: int, fn: Callable[[torch.nn.Module, int], dict[str, float]], log_file: str | Path):
        self.every, self.fn, self.log_file = every, fn, log_file

    def after_step(self, trainer: Trainer, step: int, logs: dict[str, float]) -> None:
        if trainer.rank == 0 and self.every and step % self.every == 0:
            result = self.fn(trainer.sampled_model(), step)
            with open(self.log_file, "a") as fh:
                fh.write(json.dumps({"step": step, **result}) + "\n")


class RefitHook(HookBase):
    """Calls fn(step) before each of `steps` (a model's alternation of fits and epochs, as the video
    GAN's Algorithm 1: every rank refits the same way, from the same weights); with `log_file`, the
    dict fn returns (what the refit did) is recorded there by rank 0."""

    def __init__(self, steps: list[int], fn: Callable[[int], dict | None], log_file: str | Path | None = None):
        self.steps, self.fn, self.log_file = set(steps), fn, log_file

    def before_step(self, trainer: Trainer, step: int) -> None:
        if step in self.steps:
            report = self.fn(step)
            if self.log_file and report is not None and trainer.rank == 0:
                with open(self.log_file, "a") as fh:
                    fh.write(json.dumps(report) + "\n")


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
