"""Layers shared by more than one model family."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from motiongen.errors import MotionGenError


class GaussianGRU(nn.Module):
    """Linear embedding -> GRU -> (mu, logvar) of a diagonal Gaussian, for a whole sequence or one step."""

    def __init__(self, input_size: int, hidden: int, latent: int, layers: int):
        super().__init__()
        self.embed = nn.Linear(input_size, hidden)
        self.gru = nn.GRU(hidden, hidden, layers, batch_first=True)
        self.mu = nn.Linear(hidden, latent)
        self.logvar = nn.Linear(hidden, latent)

    def forward(
        self, x: torch.Tensor, h: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """x (B, T, in) -> mu, logvar (B, T, Z) and the hidden state (layers, B, H)."""
        y, h = self.gru(self.embed(x), h)
        return self.mu(y), self.logvar(y), h


def mlp(i: int, h: int, o: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(i, h), nn.LeakyReLU(0.2), nn.Linear(h, h), nn.LeakyReLU(0.2), nn.Linear(h, o))


def gaussian_kl(mu: torch.Tensor, logvar: torch.Tensor, mu_p: torch.Tensor, logvar_p: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, e^logvar) || N(mu_p, e^logvar_p)), summed over the last dim -> (B,)."""
    return 0.5 * (logvar_p - logvar + (logvar.exp() + (mu - mu_p) ** 2) / logvar_p.exp() - 1).sum(-1)


def ssim_index(x: torch.Tensor, y: torch.Tensor, data_range: float, sigma: float = 1.5, size: int = 11) -> torch.Tensor:
    """Structural similarity (Wang et al. 2004) of images (B, C, H, W) with values spanning
    `data_range`, per image (B,): Gaussian window (size 11, std 1.5), C1 = (0.01 L)^2,
    C2 = (0.03 L)^2, per channel, valid region, averaged over pixels and channels. Differentiable:
    the video GAN's SSIM term and `metrics.core.ssim` are this one function."""
    g = torch.exp(-((torch.arange(size, dtype=x.dtype, device=x.device) - size // 2) ** 2) / (2 * sigma**2))
    w = ((g[:, None] * g[None]) / g.sum() ** 2).expand(x.shape[1], 1, size, size)
    blur = lambda z: nn.functional.conv2d(z, w, groups=x.shape[1])  # noqa: E731
    mx, my = blur(x), blur(y)
    vx, vy, cxy = blur(x * x) - mx**2, blur(y * y) - my**2, blur(x * y) - mx * my
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    s = ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx**2 + my**2 + c1) * (vx + vy + c2))
    return s.flatten(1).mean(1)


def check_nonnegative(value: float, name: str = "temperature") -> None:
    """A finite number >= 0 (a temperature, a noise scale), or a one-line error naming it."""
    if not (np.isfinite(value) and value >= 0):
        raise MotionGenError(f"{name} must be a finite number >= 0, not {value}")


def check_frame_size(name: str, image_size: int, facts: dict) -> None:
    """A video model takes square frames of `image_size`: the data's `frame_size` must be that, or a one-line error."""
    size = facts.get("frame_size", [image_size] * 2)
    if list(size) != [image_size, image_size]:
        raise MotionGenError(f"{name}: frames are {size[1]}x{size[0]}, the model takes {image_size}x{image_size}")


def conv_trunk(filters: int, depth: int, refine: bool = False) -> tuple[nn.Sequential, int]:
    """An image trunk of `depth` stages (3x3 conv stride 2, instance norm with affine, ReLU; with
    `refine` a stride-1 3x3 conv, norm and ReLU after each), filters doubling per stage: 64x64 ->
    64 / 2^depth. Returns the trunk and its output channels (the video critics' and classifiers')."""
    layers, cin = [], 3
    for i in range(depth):
        cout = filters * 2**i
        layers += [nn.Conv2d(cin, cout, 3, 2, 1), nn.InstanceNorm2d(cout, affine=True), nn.ReLU(True)]
        if refine:
            layers += [nn.Conv2d(cout, cout, 3, 1, 1), nn.InstanceNorm2d(cout, affine=True), nn.ReLU(True)]
        cin = cout
    return nn.Sequential(*layers), cin
