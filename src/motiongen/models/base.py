"""The one generator interface: what every motion generator offers, whatever it is inside.

    motion = model.sample(action, length, generator=g)               # (B, T, J, 3), model units
    motion = model.sample(action, length, seed=0, initial_pose=x0)   # x0 (B, K, J, 3): frames 1..K
    noise = model.make_noise(B, length, g); model.sample(action, length, noise=noise)   # fixed randomness
    model.sample(action, length, seed=0, temperature=0.8)            # an option the model declares

A subclass implements `_sample` (and `make_noise` if its randomness can be fixed and blended,
for interpolation); `sample` checks the arguments, fills in the declared options' defaults and
runs it without gradients. Options are declared by the model (`sample_options`), with their
default read from the model's config field of the same name, so the CLI and the API pass them
through without knowing them.

Units: "model units" are dataset units times the data's `scale` (PROTOCOL §1: CMU is / 20);
`sample_motions` returns dataset units, as numpy, in batches, from a seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, ClassVar

import numpy as np
import torch
from torch import nn

from motiongen.errors import MotionGenError


@dataclass(frozen=True)
class SampleOption:
    """A sampling option a generator declares: `--NAME VALUE` on the CLI, `NAME=` in the API."""

    name: str
    type: type
    help: str
    check: Callable[[Any, str], None] | None = None  # check(value, name) raises MotionGenError


class MotionGenerator(nn.Module):
    """Base class of every registered generator. Subclasses set `num_joints`, `num_classes`, `config`."""

    modality: ClassVar[str] = "joints3d"
    sample_options: ClassVar[tuple[SampleOption, ...]] = ()
    num_joints: int
    num_classes: int

    # ---- what a subclass implements -----------------------------------------------------------
    def _sample(
        self,
        action: torch.Tensor,
        length: int,
        noise: dict[str, torch.Tensor] | None,
        generator: torch.Generator | None,
        initial_pose: torch.Tensor | None,
        action_weights: torch.Tensor | None,
        **options: Any,
    ) -> torch.Tensor:
        raise NotImplementedError

    def make_noise(self, batch: int, length: int, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """All the randomness of one `sample` call, as named tensors with the batch first."""
        raise MotionGenError(f"model {self.model_name!r} does not take fixed noise (no interpolation)")

    supports_action_weights: ClassVar[bool] = False  # blends of classes (B, C) in place of actions
    sampling_needs_autograd: ClassVar[bool] = False  # e.g. an optimiser inside sampling (gpdm): no inference mode

    # ---- the interface ------------------------------------------------------------------------
    @classmethod
    def option_names(cls) -> list[str]:
        return [o.name for o in cls.sample_options]

    def resolve_options(self, options: dict[str, Any]) -> dict[str, Any]:
        """Declared options with the config's defaults filled in; an unknown or bad one is refused."""
        declared = {o.name: o for o in self.sample_options}
        unknown = sorted(set(options) - set(declared))
        if unknown:
            have = ", ".join(declared) or "none"
            raise MotionGenError(
                f"model {self.model_name!r} has no sampling option {', '.join(unknown)} (it has: {have})"
            )
        out = {}
        for name, opt in declared.items():
            value = options.get(name)
            if value is None:
                value = getattr(self.config, name)
            if value is None:  # a config default of None: the model decides (e.g. "as another option")
                out[name] = None
                continue
            try:
                value = opt.type(value)
            except (TypeError, ValueError):
                raise MotionGenError(f"{name}: {value!r} is not a valid {opt.type.__name__}") from None
            if opt.check is not None:
                opt.check(value, name)
            out[name] = value
        return out

    def check_sample_args(
        self, action: torch.Tensor, length: int, initial_pose: torch.Tensor | None, action_weights: torch.Tensor | None
    ) -> None:
        if isinstance(length, bool) or not isinstance(length, (int, np.integer)) or length < 1:
            raise MotionGenError(f"length must be a whole number of frames >= 1, not {length!r}")
        if action.dim() != 1 or action.dtype not in (torch.int64, torch.int32):
            raise MotionGenError(
                f"action must be a 1-D tensor of class indices, got {tuple(action.shape)} {action.dtype}"
            )
        if len(action) and (action.min() < 0 or action.max() >= self.num_classes):
            raise MotionGenError(f"action indices must lie in 0..{self.num_classes - 1}")
        if initial_pose is not None:
            B, J = len(action), self.num_joints
            if initial_pose.dim() != 4 or initial_pose.shape[0] != B or tuple(initial_pose.shape[2:]) != (J, 3):
                raise MotionGenError(f"initial pose must be (B={B}, K, {J}, 3), got {tuple(initial_pose.shape)}")
            if not 1 <= initial_pose.shape[1] <= length:
                raise MotionGenError(f"initial pose has {initial_pose.shape[1]} frames; the motion has {length}")
            if not torch.isfinite(initial_pose).all():
                raise MotionGenError("initial pose contains NaN or Inf")
        if action_weights is not None:
            if not self.supports_action_weights:
                raise MotionGenError(f"model {self.model_name!r} does not blend classes (action_weights)")
            if tuple(action_weights.shape) != (len(action), self.num_classes):
                raise MotionGenError(
                    f"action_weights must be (B, {self.num_classes}), got {tuple(action_weights.shape)}"
                )

    def sample(
        self,
        action: torch.Tensor,
        length: int = 60,
        generator: torch.Generator | None = None,
        *,
        seed: int | None = None,
        noise: dict[str, torch.Tensor] | None = None,
        initial_pose: torch.Tensor | None = None,
        action_weights: torch.Tensor | None = None,
        **options: Any,
    ) -> torch.Tensor:
        """Motions (B, T, J, 3) in model units, root-offset as trained, for actions (B,) long.

        Randomness from `generator`, else from `seed`, else torch's global generator; `noise` (from
        `make_noise`) fixes it instead. `initial_pose` (B, K, J, 3) root-offset: the motion's first
        K frames. `action_weights` (B, C): blends of classes, where the model supports them.
        """
        action = torch.as_tensor(action)
        self.check_sample_args(action, length, initial_pose, action_weights)
        options = self.resolve_options(options)
        if generator is None and seed is not None:
            generator = torch.Generator().manual_seed(int(seed))
        self.eval()
        # inference mode (no autograd bookkeeping at all) is a third faster than no_grad at batch 1
        with torch.no_grad() if self.sampling_needs_autograd else torch.inference_mode():
            out = self._sample(action, int(length), noise, generator, initial_pose, action_weights, **options)
        return out.clone() if out.is_inference() else out  # a normal tensor, usable in autograd later


def check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise MotionGenError(f"seed must be a whole number in 0..2^63-1, not {seed!r}")
    return int(seed)


def sample_motions(
    model: MotionGenerator,
    labels: np.ndarray,
    length: int,
    seed: int,
    scale: float = 1.0,
    batch_size: int = 1024,
    initial_pose: np.ndarray | None = None,
    noise: dict[str, torch.Tensor] | None = None,
    action_weights: np.ndarray | None = None,
    **options: Any,
) -> np.ndarray:
    """Motions (N, length, J, 3) float32 in dataset units for action indices (N,); same seed, same motions.

    One torch.Generator seeded by `seed` serves the batches in turn. `initial_pose` (K, J, 3) or
    (J, 3), root-offset in dataset units, starts every motion; `noise` and `action_weights` are
    sliced per batch."""
    g = torch.Generator().manual_seed(check_seed(seed))
    if initial_pose is not None:
        initial_pose = np.asarray(initial_pose, dtype=np.float32)
        initial_pose = initial_pose[None] if initial_pose.ndim == 2 else initial_pose
    from tqdm.auto import tqdm

    out = []
    # a bar with an ETA appears only when sampling takes more than 2 s (and not when stderr is no terminal)
    for i in tqdm(range(0, len(labels), batch_size), desc="sample", unit="batch", delay=2.0, leave=False,
                  disable=None, dynamic_ncols=True):  # fmt: skip
        sl = slice(i, i + batch_size)
        a = torch.as_tensor(labels[sl], dtype=torch.long)
        init = None
        if initial_pose is not None:
            init = torch.tensor(np.broadcast_to(initial_pose * scale, (len(a),) + initial_pose.shape))
        nz = None if noise is None else {k: v[sl] for k, v in noise.items()}
        w = None if action_weights is None else torch.as_tensor(action_weights[sl])
        x = model.sample(a, length, g, noise=nz, initial_pose=init, action_weights=w, **options)
        out.append(x.numpy() / scale)
    if not out:
        return np.zeros((0, length, model.num_joints, 3), dtype=np.float32)
    return np.concatenate(out).astype(np.float32)
