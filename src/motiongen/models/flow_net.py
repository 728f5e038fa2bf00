"""MotionFlow's network parts: the adaLN-zero transformer block, the flow time's features, the
overlapping tokens' embedding and output (as matrix products), and the critic of adversarial
distillation. `motiongen.models.flow` puts them together."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


class TanhGELU(nn.Module):
    """GELU with the tanh approximation (as trained). Outside autograd it is computed as
    x * sigmoid(2 z), which is 0.5 x (1 + tanh z), in place: this machine's float32 tanh runs
    at a sixth of its sigmoid's speed, and sampling's GELU took 6-11% of a call (docs/results.md)."""

    C = math.sqrt(8 / math.pi)  # 2 sqrt(2 / pi)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if torch.is_grad_enabled() and x.requires_grad:
            return F.gelu(x, approximate="tanh")
        z = x * x
        z.mul_(0.044715 * self.C).add_(self.C).mul_(x)
        return z.sigmoid_().mul_(x)


class Block(nn.Module):
    """Pre-norm transformer block whose norms are shifted, scaled and gated by the condition (adaLN-zero)."""

    def __init__(self, width: int, heads: int, ffn: int):
        super().__init__()
        self.heads = heads
        self.norm1 = nn.LayerNorm(width, elementwise_affine=False)
        self.qkv = nn.Linear(width, 3 * width)
        self.proj = nn.Linear(width, width)
        self.norm2 = nn.LayerNorm(width, elementwise_affine=False)
        self.mlp = nn.Sequential(nn.Linear(width, ffn * width), TanhGELU(), nn.Linear(ffn * width, width))
        self.ada = nn.Linear(width, 6 * width)
        nn.init.zeros_(self.ada.weight)
        nn.init.zeros_(self.ada.bias)

    def forward(self, h: torch.Tensor, c: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
        B, N, W = h.shape
        s1, b1, g1, s2, b2, g2 = self.ada(c)[:, None].chunk(6, -1)
        q, k, v = (
            self.qkv(torch.addcmul(b1, self.norm1(h), 1 + s1)).view(B, N, 3, self.heads, -1).permute(2, 0, 3, 1, 4)
        )
        # attention written out: over 15 tokens, two batched matrix products and a softmax take a
        # third of the time of torch's fused CPU kernel (docs/results.md, MotionFlow's speed)
        s = (q * q.shape[-1] ** -0.5) @ k.transpose(-1, -2)
        if mask is not None:
            s = s.masked_fill(~mask, float("-inf"))
        a = s.softmax(-1) @ v
        h = torch.addcmul(h, g1, self.proj(a.transpose(1, 2).reshape(B, N, W)))
        return torch.addcmul(h, g2, self.mlp(torch.addcmul(b2, self.norm2(h), 1 + s2)))


def timestep_features(t: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal features (B, dim) of flow times t (B,) in [0, 1]."""
    half = dim // 2
    freqs = torch.exp(-math.log(1000.0) * torch.arange(half, dtype=torch.float32, device=t.device) / half)
    a = 1000.0 * t[:, None] * freqs[None]
    return torch.cat([a.cos(), a.sin()], -1)


def overlap_embed(x: torch.Tensor, conv: nn.Conv1d, P: int) -> torch.Tensor:
    """`conv` (kernel 2P, stride P) over frames x (B, (N + 1) P, C) -> (B, N, W) as ONE matrix
    product over P-frame blocks: each block is multiplied by both halves of the kernel, and token
    i is its block's first half plus the next block's second (a CPU's 1-D convolution took about
    2.5x as long at these shapes: `docs/experiments.md`, MotionFlow item 9)."""
    B, L, C = x.shape
    W = len(conv.weight)
    halves = conv.weight.permute(0, 2, 1).reshape(W, 2, P * C).transpose(0, 1).reshape(2 * W, P * C)
    z = F.linear(x.reshape(B, L // P, P * C), halves)  # (B, N + 1, 2W)
    return z[:, :-1, :W] + z[:, 1:, W:] + conv.bias


def overlap_add(h: torch.Tensor, deconv: nn.ConvTranspose1d, P: int) -> torch.Tensor:
    """`deconv` (kernel 2P, stride P) of tokens h (B, N, W) -> frames (B, (N + 1) P, D): each token
    writes 2P frames by one matrix product, and the halves that meet are summed."""
    B, N, W = h.shape
    D = deconv.weight.shape[1]
    z = (h @ deconv.weight.permute(0, 2, 1).reshape(W, 2 * P * D)).view(B, N, 2, P * D)
    y = h.new_empty(B, N + 1, P * D)
    y[:, :N] = z[:, :, 0]
    y[:, N:] = 0
    y[:, 1:] += z[:, :, 1]
    return y.view(B, (N + 1) * P, D) + deconv.bias


class MotionCritic(nn.Module):
    """An action-conditioned discriminator of normalised windows (B, T, D) (adversarial
    distillation): positions and velocities through strided 1-D convolutions with spectral norm,
    a score per stretch of 4 frames (a PatchGAN over time) plus the projection of the action onto
    its features, averaged over the stretches inside each window's own frames."""

    def __init__(self, dim: int, num_classes: int, width: int):
        super().__init__()
        sn = nn.utils.parametrizations.spectral_norm
        self.convs = nn.ModuleList([sn(nn.Conv1d(2 * dim + 1, width, 5, padding=2)),
                                    sn(nn.Conv1d(width, width, 4, stride=2, padding=1)),
                                    sn(nn.Conv1d(width, 2 * width, 4, stride=2, padding=1))])  # fmt: skip
        self.score = sn(nn.Linear(2 * width, 1))
        self.action = sn(nn.Embedding(num_classes, 2 * width))
        self.register_buffer("steps", torch.zeros((), dtype=torch.long))  # the student's steps against it so far

    def forward(self, x: torch.Tensor, own: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Scores (B,): higher for windows that look real for their action."""
        m = own[..., None].to(x.dtype)
        vel = F.pad(x.diff(dim=1), (0, 0, 1, 0)) * m * F.pad(m[:, 1:] * m[:, :-1], (0, 0, 1, 0))
        h = torch.cat([x * m, vel, m], -1).transpose(1, 2)
        for conv in self.convs:
            h = F.leaky_relu(conv(h), 0.2)
        h = h.transpose(1, 2)  # (B, T / 4, C)
        s = self.score(h)[..., 0] + (h * self.action(action)[:, None]).sum(-1)
        inside = F.avg_pool1d(m.transpose(1, 2), 4, 4, ceil_mode=True)[:, 0, : s.shape[1]] > 0.5
        return (s * inside).sum(1) / inside.sum(1).clamp(min=1)
