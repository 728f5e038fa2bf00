"""What happens inside one training step (detectron2's `SimpleTrainer.run_step`), one class per kind.

A step owns its optimizers and learning-rate schedules, and saves all of their state for an exact
resume. The trainer picks the step a model declares (`train_step = "supervised"` beside its
registration) from `STEPS`:

- `SupervisedStep`: the model's `forward(batch)` returns named loss terms ("_"-prefixed ones are
  only logged); one AdamW over all parameters on their sum, gradient clipping, the schedule.
- `AdversarialStep`: a GAN's alternating updates with two optimizers. The model offers
  `generator_parameters()`, `discriminator_parameters()`, `generate(batch) -> fake`,
  `discriminator_losses(batch, fake) -> terms` (fake detached) and
  `generator_losses(batch, fake) -> terms`; fakes for the discriminator come through an
  `ImagePool` of past fakes (Shrivastava et al. 2017, as pix2pix/CycleGAN do) when it has a size.
"""

from __future__ import annotations

import math
from typing import Any

import torch

from motiongen.training.config import TrainConfig


def lr_factor(cfg: TrainConfig, step: int) -> float:
    """The learning-rate multiplier at `step`: linear warm-up, then constant, cosine to 0, x0.1 at 75%,
    or linear: constant for the first half and linearly to 0 over the second (Zhu et al. 2017's GANs)."""
    if cfg.warmup_steps and step < cfg.warmup_steps:
        return (step + 1) / cfg.warmup_steps
    if cfg.schedule == "cosine":
        t = (step - cfg.warmup_steps) / max(1, cfg.steps - cfg.warmup_steps)
        return 0.5 * (1 + math.cos(math.pi * min(t, 1.0)))
    if cfg.schedule == "step":
        return 0.1 ** int(step >= 0.75 * cfg.steps)
    if cfg.schedule == "linear":
        return min(1.0, 2.0 * (1.0 - step / cfg.steps))
    return 1.0


def _adamw(params, cfg: TrainConfig, lr: float | None = None) -> torch.optim.AdamW:
    return torch.optim.AdamW(
        params, lr=cfg.lr if lr is None else lr, betas=cfg.betas, eps=cfg.eps, weight_decay=cfg.weight_decay
    )


def _loss_and_logs(terms: dict[str, torch.Tensor], prefix: str = "") -> tuple[torch.Tensor, dict[str, float]]:
    loss = sum(v for k, v in terms.items() if not k.startswith("_"))
    logs = {prefix + k.lstrip("_"): float(v.detach()) for k, v in terms.items()}
    logs[prefix + "loss"] = float(loss.detach())
    return loss, logs


class StepBase:
    """One training step: `run(batch) -> logs`; `state_dict`/`load_state_dict` for resume."""

    def __init__(self, model: torch.nn.Module, net: torch.nn.Module, cfg: TrainConfig):
        self.model, self.net, self.cfg = model, net, cfg  # net: the model, or its DDP wrapper

    def run(self, batch: dict[str, Any]) -> dict[str, float]:
        raise NotImplementedError

    def state_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    def load_state_dict(self, state: dict[str, Any]) -> None:
        raise NotImplementedError


class SupervisedStep(StepBase):
    """One optimizer over all parameters, on the sum of the model's loss terms."""

    def __init__(self, model, net, cfg):
        super().__init__(model, net, cfg)
        self.optimizer = _adamw(model.parameters(), cfg)
        self.scheduler = torch.optim.lr_scheduler.LambdaLR(self.optimizer, lambda s: lr_factor(cfg, s))

    def run(self, batch):
        self.model.train()
        loss, logs = _loss_and_logs(self.net(batch))
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.cfg.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.cfg.grad_clip)
        self.optimizer.step()
        self.scheduler.step()
        return logs

    def state_dict(self):
        return {"optimizer": self.optimizer.state_dict(), "scheduler": self.scheduler.state_dict()}

    def load_state_dict(self, state):
        self.optimizer.load_state_dict(state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])


class ImagePool:
    """A buffer of past fakes: each new fake is returned as is, or (half the time, once full)
    swapped for a stored one, so the discriminator also sees older generator outputs."""

    def __init__(self, size: int):
        self.size, self.items = size, []

    def query(self, fake: torch.Tensor) -> torch.Tensor:
        if self.size <= 0:
            return fake
        out = []
        for x in fake.detach():
            if len(self.items) < self.size:
                self.items.append(x.clone())
                out.append(x)
            elif float(torch.rand(())) < 0.5:
                i = int(torch.randint(len(self.items), ()))
                out.append(self.items[i].clone())
                self.items[i] = x.clone()
            else:
                out.append(x)
        return torch.stack(out)

    def state_dict(self) -> dict[str, Any]:
        return {"size": self.size, "items": list(self.items)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.size, self.items = int(state["size"]), list(state["items"])


class AdversarialStep(StepBase):
    """A GAN's step: update the discriminator on real and (pooled, detached) fakes, then the
    generator through the discriminator, each with its own AdamW and schedule."""

    def __init__(self, model, net, cfg):
        super().__init__(model, net, cfg)
        self.optimizers = {
            "generator": _adamw(model.generator_parameters(), cfg),
            "discriminator": _adamw(model.discriminator_parameters(), cfg, cfg.lr * cfg.discriminator_lr_ratio),
        }
        self.schedulers = {
            k: torch.optim.lr_scheduler.LambdaLR(o, lambda s: lr_factor(cfg, s)) for k, o in self.optimizers.items()
        }
        self.pool = ImagePool(cfg.image_pool)

    def _update(self, name: str, loss: torch.Tensor, params) -> None:
        opt = self.optimizers[name]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if self.cfg.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(params, self.cfg.grad_clip)
        opt.step()

    def run(self, batch):
        self.model.train()
        fake = self.model.generate(batch)
        d_loss, d_logs = _loss_and_logs(self.model.discriminator_losses(batch, self.pool.query(fake)), "d_")
        self._update("discriminator", d_loss, list(self.model.discriminator_parameters()))
        g_loss, g_logs = _loss_and_logs(self.model.generator_losses(batch, fake), "g_")
        self._update("generator", g_loss, list(self.model.generator_parameters()))
        for s in self.schedulers.values():
            s.step()
        return {**d_logs, **g_logs, "loss": g_logs["g_loss"]}

    def state_dict(self):
        return {
            "optimizers": {k: o.state_dict() for k, o in self.optimizers.items()},
            "schedulers": {k: s.state_dict() for k, s in self.schedulers.items()},
            "pool": self.pool.state_dict(),
        }

    def load_state_dict(self, state):
        for k, o in self.optimizers.items():
            o.load_state_dict(state["optimizers"][k])
            self.schedulers[k].load_state_dict(state["schedulers"][k])
        self.pool.load_state_dict(state["pool"])


STEPS: dict[str, type[StepBase]] = {"supervised": SupervisedStep, "adversarial": AdversarialStep}
