"""Action2Motion (Guo et al., ACM MM 2020) and its extension (Terauchi & Yanai) in one model.

A conditional temporal VAE over root-offset joint positions, generated frame by frame:

    condition c_t = [one-hot action, t / T (time counter)]
    posterior  q(z_t | x_t, c_t)        GRU over [x_t, c_t]          (1 layer)
    prior      p(z_t | x_{t-1}, c_t)    GRU over [x_{t-1}, c_t]      (1 layer)
    decoder    x_t = D(x_{t-1}, z_t, c_t)  GRU (2 layers) -> FC -> pose (or -> GCN -> per-joint head)
    loss       sum_t |x_t - D(...)|^2 + lambda_kl * KL(q_t || p_t)      ("prior loss", per frame)
               [+ lambda_v * sum_t |(x_t - x_{t-1}) - (x^_t - x^_{t-1})|^2, off by default]

Extension options:
- `initial_pose_generator`: an initial-frame encoder q(z_0 | x_1, a) and an initial-condition
  decoder g(z_0, a) that gives the decoder's previous-pose input for frame 1 (instead of zeros);
  trained with |g(z_0, a) - x_1|^2 + KL(q(z_0) || N(0, I)); at generation z_0 ~ N(0, I).
- `decoder: gcn`: the decoder's FC output becomes per-joint node features, then 3 graph
  convolutions over the skeleton (normalised adjacency with self-loops), then a linear head with
  separate weights for each joint.

`representation: lie` is Action2Motion's Lie-algebra variant: a pose is the root's position and
every joint's local rotation as an axis-angle vector, found by inverse kinematics on the skeleton's
rest pose; the reconstruction loss weighs the root trajectory by `root_weight` (0.8 as published),
and generated poses go through forward kinematics with the skeleton's bone lengths (rigid bones).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch
from torch import nn

from motiongen.errors import MotionGenError
from motiongen.models.base import MotionGenerator, SampleOption
from motiongen.models.layers import GaussianGRU, check_nonnegative, gaussian_kl, mlp
from motiongen.models.registry import register_model
from motiongen.skeleton import Skeleton
from motiongen.skeleton.kinematics import lie_to_positions, positions_to_lie


@dataclass
class A2MConfig:
    name: str = "a2m"
    hidden: int = 128
    latent: int = 30
    prior_layers: int = 1
    posterior_layers: int = 1
    decoder_layers: int = 2
    kl_weight: float = 1e-4  # published position-based setting (1e-3 for its Lie-algebra variant)
    own_prediction_ratio: float = 0.6  # share of iterations that feed the decoder its own output
    time_counter: bool = True
    initial_pose_generator: bool = False
    initial_kl_weight: float = 1e-4
    decoder: Literal["fc", "gcn"] = "fc"
    gcn_features: int = 32
    representation: Literal["positions", "lie"] = "positions"
    root_weight: float = 0.8  # lie only: weight of the root trajectory's reconstruction term
    velocity_weight: float = 0.0  # motion-flow term (GlocalNet's); 0 = the published loss
    temperature: float = 1.0  # default sampling temperature (sample, evaluate, the API); training ignores it


class GraphConv(nn.Module):
    """X' = A_hat X W + b with A_hat = D^-1/2 (A + I) D^-1/2 (Kipf & Welling)."""

    def __init__(self, adjacency: np.ndarray, in_features: int, out_features: int):
        super().__init__()
        a = adjacency + np.eye(len(adjacency))
        d = 1.0 / np.sqrt(a.sum(1))
        self.register_buffer("a_hat", torch.tensor(d[:, None] * a * d[None, :], dtype=torch.float32))
        self.linear = nn.Linear(in_features, out_features)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, J, F)
        return self.a_hat @ self.linear(x)


class GCNHead(nn.Module):
    """hidden -> per-joint node features -> 3 graph convolutions -> per-joint linear head -> (B, J*3).

    `root_translation`: a linear head on the hidden state adds the root's position in front (lie).
    """

    def __init__(
        self, hidden: int, adjacency: np.ndarray, features: int, layers: int = 3, root_translation: bool = False
    ):
        super().__init__()
        J = len(adjacency)
        self.J, self.F = J, features
        self.embed = nn.Linear(hidden, J * features)
        self.convs = nn.ModuleList(GraphConv(adjacency, features, features) for _ in range(layers))
        self.head_weight = nn.Parameter(torch.randn(J, features, 3) / np.sqrt(features))
        self.head_bias = nn.Parameter(torch.zeros(J, 3))
        self.root = nn.Linear(hidden, 3) if root_translation else None

    def forward(self, h: torch.Tensor) -> torch.Tensor:  # (..., H) -> (..., J*3), or (..., 3 + J*3)
        x = self.embed(h).unflatten(-1, (self.J, self.F))  # (..., J, F)
        for conv in self.convs:
            x = torch.nn.functional.leaky_relu(conv(x), 0.2) + x
        lead = x.shape[:-2]  # the per-joint heads as one batched product over joints
        x = torch.bmm(x.reshape(-1, self.J, self.F).transpose(0, 1), self.head_weight).transpose(0, 1)
        out = (x + self.head_bias).reshape(*lead, self.J * 3)
        return out if self.root is None else torch.cat([self.root(h), out], -1)


class Decoder(nn.Module):
    """Linear embedding -> GRU -> FC to the pose, or the GCN head."""

    def __init__(self, input_size: int, hidden: int, layers: int, pose_dim: int, head: nn.Module | None):
        super().__init__()
        self.embed = nn.Linear(input_size, hidden)
        self.gru = nn.GRU(hidden, hidden, layers, batch_first=True)
        self.out = head if head is not None else nn.Linear(hidden, pose_dim)

    def forward(self, x: torch.Tensor, h: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """x (B, T, in) -> poses (B, T, D) and the hidden state."""
        y, h = self.gru(self.embed(x), h)
        return self.out(y), h


TEMPERATURE_HELP = (
    "scale of the latent noise's std (1: the learned prior, as published; <1: less diverse); "
    "default: the model's own (model.temperature in its config.json)"
)


@register_model("a2m")
class ActionToMotion(MotionGenerator):
    config_class = A2MConfig
    train_step = "supervised"
    sample_options = (SampleOption("temperature", float, TEMPERATURE_HELP, check_nonnegative),)
    supports_action_weights = True

    @classmethod
    def from_config(cls, cfg: A2MConfig, facts: dict) -> ActionToMotion:
        return cls(cfg, facts["num_joints"], facts["num_classes"], Skeleton.from_dict(facts["skeleton"]))

    def __init__(self, cfg: A2MConfig, num_joints: int, num_classes: int, skeleton: Skeleton):
        super().__init__()
        check_nonnegative(cfg.temperature, "model.temperature")
        self.config, self.num_joints, self.num_classes = cfg, num_joints, num_classes
        lie = cfg.representation == "lie"
        D = num_joints * 3 + 3 * lie  # lie: root position + one axis-angle per joint
        C, H, Z = num_classes + int(cfg.time_counter), cfg.hidden, cfg.latent
        self.pose_dim, self.cond_dim = D, C
        if lie:
            self.parents = skeleton.parents
            self.register_buffer("offsets", torch.tensor(skeleton.offsets, dtype=torch.float32), persistent=False)
        self.posterior = GaussianGRU(D + C, H, Z, cfg.posterior_layers)
        self.prior = GaussianGRU(D + C, H, Z, cfg.prior_layers)
        head = None
        if cfg.decoder == "gcn":
            head = GCNHead(H, skeleton.adjacency(), cfg.gcn_features, root_translation=lie)
        self.decoder = Decoder(D + C + Z, H, cfg.decoder_layers, D, head)
        if cfg.initial_pose_generator:
            self.init_encoder = mlp(D + num_classes, H, 2 * Z)
            self.init_decoder = mlp(Z + num_classes, H, D)

    # ---- pose representation -------------------------------------------------------------------
    def encode(self, motion: torch.Tensor) -> torch.Tensor:
        """Joint positions (..., J, 3) -> the model's pose vectors (..., D)."""
        if self.config.representation == "positions":
            return motion.flatten(-2)
        with torch.no_grad():  # targets only: the loss is on the Lie parameters
            return positions_to_lie(motion, self.offsets, self.parents)

    def decode(self, pose: torch.Tensor) -> torch.Tensor:
        """The model's pose vectors (..., D) -> joint positions (..., J, 3)."""
        if self.config.representation == "positions":
            return pose.unflatten(-1, (self.num_joints, 3))
        return lie_to_positions(pose, self.offsets, self.parents)

    def _recon(self, pred: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        if self.config.representation == "positions":
            return ((pred - x) ** 2).mean()
        root = ((pred[..., :3] - x[..., :3]) ** 2).mean()
        return ((pred[..., 3:] - x[..., 3:]) ** 2).mean() + self.config.root_weight * root

    # ---- helpers -------------------------------------------------------------------------------
    def _conditions(self, action_vec: torch.Tensor, T: int) -> torch.Tensor:
        """(B, C) action vectors -> (B, T, C') per-frame conditions, with the time counter t / T."""
        c = action_vec[:, None].expand(-1, T, -1)
        if not self.config.time_counter:
            return c
        t = torch.arange(T, device=c.device, dtype=c.dtype) / T
        return torch.cat([c, t[None, :, None].expand(len(c), -1, -1)], -1)

    def _one_hot(self, action: torch.Tensor) -> torch.Tensor:
        return nn.functional.one_hot(action, self.num_classes).float()

    def _initial_prev(self, a: torch.Tensor, x0: torch.Tensor | None, eps0: torch.Tensor | None):
        """The decoder's previous-pose input for frame 1: zeros, or the initial-pose generator's output."""
        if not self.config.initial_pose_generator:
            return a.new_zeros(len(a), self.pose_dim), {}
        if x0 is None:  # generation: z_0 ~ N(0, I)
            return self.init_decoder(torch.cat([eps0, a], -1)), {}
        mu0, logvar0 = self.init_encoder(torch.cat([x0, a], -1)).chunk(2, -1)
        z0 = mu0 + torch.randn_like(mu0) * (0.5 * logvar0).exp()
        prev = self.init_decoder(torch.cat([z0, a], -1))
        kl0 = gaussian_kl(mu0, logvar0, torch.zeros_like(mu0), torch.zeros_like(logvar0)).mean()
        return prev, {"init_recon": self._recon(prev, x0), "init_kl": self.config.initial_kl_weight * kl0}

    # ---- training ------------------------------------------------------------------------------
    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Loss terms for a batch: motion (B, T, J, 3) root-offset, action (B,).

        The posterior sees only real frames, so it runs over the whole sequence at once; so do the
        prior and decoder when they are fed real previous poses. When fed their own predictions
        they go frame by frame.
        """
        cfg = self.config
        x = self.encode(batch["motion"])  # (B, T, D)
        B, T, _ = x.shape
        a = self._one_hot(batch["action"])
        c = self._conditions(a, T)
        own = bool(torch.rand(()) < cfg.own_prediction_ratio)  # one choice per iteration, as published
        prev0, terms = self._initial_prev(a, x[:, 0], None)
        mu, logvar, _ = self.posterior(torch.cat([x, c], -1))
        z = mu + torch.randn_like(mu) * (0.5 * logvar).exp()  # (B, T, Z)
        if not own:
            prev = torch.cat([prev0[:, None], x[:, :-1]], 1)
            mu_p, logvar_p, _ = self.prior(torch.cat([prev, c], -1))
            pred, _ = self.decoder(torch.cat([prev, c, z], -1))
        else:
            pred, mu_p, logvar_p = self._rollout(prev0, c, z=z)
        kl = gaussian_kl(mu, logvar, mu_p, logvar_p).mean()  # per frame, summed over z, mean over B, T
        terms["recon"] = self._recon(pred, x)
        if cfg.velocity_weight:  # motion flow: frame-to-frame differences of the pose vectors
            terms["velocity"] = cfg.velocity_weight * ((pred.diff(dim=1) - x.diff(dim=1)) ** 2).mean()
        terms["kl"] = cfg.kl_weight * kl
        terms["_kl_raw"] = kl.detach()
        return terms

    # ---- generation ----------------------------------------------------------------------------
    def make_noise(self, batch: int, length: int, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """All the randomness of `sample`: per-frame prior noise and the initial-pose noise."""
        Z = self.config.latent
        return {
            "eps": torch.randn(batch, length, Z, generator=generator),
            "eps0": torch.randn(batch, Z, generator=generator),
        }

    def _sample(self, action, length, noise, generator, initial_pose, action_weights, temperature):
        """Frame by frame from the prior. `temperature` scales the standard deviation of every latent
        draw (1.0 samples the learned prior as published; below 1 trades diversity for typical
        motion). Given initial poses (B, K, J, 3) replace the first K decoded frames, and each is
        the previous pose of the next frame, as a real clip's frames are in training.

        See `_rollout` for how a frame is computed."""
        B = len(action)
        dev = next(self.parameters()).device
        noise = noise or self.make_noise(B, length, generator)
        if tuple(noise["eps"].shape[:2]) != (B, length) or len(noise["eps0"]) != B:
            raise MotionGenError(f"noise is for {tuple(noise['eps'].shape[:2])} (batch, frames), not {(B, length)}")
        eps, eps0 = temperature * noise["eps"].to(dev), temperature * noise["eps0"].to(dev)
        a = action_weights.to(dev).float() if action_weights is not None else self._one_hot(action.to(dev))
        given = None if initial_pose is None else self.encode(initial_pose.to(dev).float())  # (B, K, D)
        prev, _ = self._initial_prev(a, None, eps0)
        return self.decode(self._rollout(prev, self._conditions(a, length), eps=eps, given=given)[0])

    def _rollout(self, prev: torch.Tensor, c: torch.Tensor, z: torch.Tensor | None = None,
                 eps: torch.Tensor | None = None, given: torch.Tensor | None = None):  # fmt: skip
        """The prior and decoder frame by frame, each frame's pose fed to the next: from the first
        previous pose (B, D) and the conditions (B, T, C) -> poses (B, T, D) and the prior's mu and
        logvar (B, T, Z). The latent is `z` (B, T, Z) where given (training: the posterior's), else
        mu + eps * std (sampling); `given` (B, K, D) replaces the first K poses.

        The same computation as calling the prior and decoder modules once per frame, regrouped for
        speed (`bench/speed_vs_original.py`): the conditions' share of both embeddings is computed
        for all frames at once, both embeddings of the previous pose are one matrix product, and
        the GRU layers are `torch.gru_cell` calls, so a frame is about a dozen operations (plus
        the GCN head's)."""
        B, T, _ = c.shape
        D, H, Z = self.pose_dim, self.config.hidden, self.config.latent
        pe, de = self.prior.embed, self.decoder.embed  # inputs [prev, c] and [prev, c, z]
        w_prev = torch.cat([pe.weight[:, :D], de.weight[:, :D]]).T  # (D, 2H)
        w_z = de.weight[:, D + self.cond_dim :].T  # (Z, H)
        cond = torch.cat([c @ pe.weight[:, D:].T + pe.bias, c @ de.weight[:, D : D + self.cond_dim].T + de.bias], -1)
        w_mulv = torch.cat([self.prior.mu.weight, self.prior.logvar.weight]).T  # (H, 2Z)
        b_mulv = torch.cat([self.prior.mu.bias, self.prior.logvar.bias])
        prior_cells, decoder_cells = _gru_cells(self.prior.gru), _gru_cells(self.decoder.gru)
        hp = [prev.new_zeros(B, H) for _ in prior_cells]
        hd = [prev.new_zeros(B, H) for _ in decoder_cells]
        poses, mus, logvars = [], [], []
        for t in range(T):
            e = torch.addmm(cond[:, t], prev, w_prev)
            x = e[:, :H]
            for i, cell in enumerate(prior_cells):
                x = hp[i] = torch.gru_cell(x, hp[i], *cell)
            mu, logvar = torch.addmm(b_mulv, x, w_mulv).split(Z, 1)
            zt = z[:, t] if z is not None else torch.addcmul(mu, eps[:, t], (0.5 * logvar).exp())
            x = torch.addmm(e[:, H:], zt, w_z)
            for i, cell in enumerate(decoder_cells):
                x = hd[i] = torch.gru_cell(x, hd[i], *cell)
            prev = self.decoder.out(x)
            if given is not None and t < given.shape[1]:
                prev = given[:, t]
            poses.append(prev)
            mus.append(mu)
            logvars.append(logvar)
        return torch.stack(poses, 1), torch.stack(mus, 1), torch.stack(logvars, 1)


def _gru_cells(gru: nn.GRU) -> list[tuple[torch.Tensor, ...]]:
    """An nn.GRU's layers as `torch.gru_cell` arguments (w_ih, w_hh, b_ih, b_hh)."""
    return [tuple(getattr(gru, f"{n}_l{i}") for n in ("weight_ih", "weight_hh", "bias_ih", "bias_hh"))
            for i in range(gru.num_layers)]  # fmt: skip
