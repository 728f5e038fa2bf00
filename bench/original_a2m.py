"""A faithful re-statement of the published Action2Motion code's networks and loops (Guo et al.,
ACM MM 2020, github.com/EricGuo5513/action-to-motion, `models/networks.py` and its trainer), for
`bench/speed_vs_original.py` to time beside motiongen. Written from the paper and the code's
structure, not copied: what matters for speed is kept exactly as published.

- `GaussianGRU`: Linear embedding -> a stack of `nn.GRUCell`s (a Python loop over layers, hidden
  states kept on the module) -> Linear mu and Linear logvar -> reparameterised z.
- `DecoderGRU`: Linear embedding -> a stack of `nn.GRUCell`s -> Linear to the pose.
- Sampling: frame by frame, `prior([prev_pose, condition])` then `decoder([prev_pose, condition,
  z])`, the condition the one-hot action and the time counter t / T, the pose fed back.
- Training step: the posterior and prior run frame by frame too (the published trainer loops over
  time for every network, whether it is fed real or its own poses), with teacher forcing chosen
  per iteration (`tf_ratio`), then the MSE + KL loss and one Adam step over all three networks.
"""

from __future__ import annotations

import torch
from torch import nn


class _GRUCellStack(nn.Module):
    """What both published networks share: a Linear embedding, then `nn.GRUCell`s called one by
    one in a Python loop, their hidden states kept on the module between frames."""

    def __init__(self, input_size: int, hidden_size: int, n_layers: int):
        super().__init__()
        self.n_layers, self.hidden_size = n_layers, hidden_size
        self.embed = nn.Linear(input_size, hidden_size)
        self.gru = nn.ModuleList([nn.GRUCell(hidden_size, hidden_size) for _ in range(n_layers)])

    def init_hidden(self, batch: int) -> None:
        self.hidden = [torch.zeros(batch, self.hidden_size) for _ in range(self.n_layers)]

    def _recur(self, inputs: torch.Tensor) -> torch.Tensor:
        h_in = self.embed(inputs)
        for i in range(self.n_layers):
            self.hidden[i] = self.gru[i](h_in, self.hidden[i])
            h_in = self.hidden[i]
        return h_in


class GaussianGRU(_GRUCellStack):
    """... then Linear mu and Linear logvar, and the reparameterised z."""

    def __init__(self, input_size: int, output_size: int, hidden_size: int, n_layers: int):
        super().__init__(input_size, hidden_size, n_layers)
        self.mu_net = nn.Linear(hidden_size, output_size)
        self.logvar_net = nn.Linear(hidden_size, output_size)

    def forward(self, inputs: torch.Tensor):
        h_in = self._recur(inputs)
        mu, logvar = self.mu_net(h_in), self.logvar_net(h_in)
        z = mu + torch.randn_like(mu) * logvar.mul(0.5).exp()
        return z, mu, logvar, h_in


class DecoderGRU(_GRUCellStack):
    """... then Linear to the pose."""

    def __init__(self, input_size: int, output_size: int, hidden_size: int, n_layers: int):
        super().__init__(input_size, hidden_size, n_layers)
        self.output = nn.Linear(hidden_size, output_size)

    def forward(self, inputs: torch.Tensor):
        h_in = self._recur(inputs)
        return self.output(h_in), h_in


class OriginalA2M(nn.Module):
    """The published sizes for HumanAct12: pose 72, 12 classes + time counter, hidden 128, z 30,
    posterior and prior 1 layer, decoder 2 layers."""

    def __init__(self, pose: int = 72, classes: int = 12, hidden: int = 128, z: int = 30):
        super().__init__()
        self.pose, self.classes, self.z = pose, classes, z
        c = classes + 1
        self.posterior = GaussianGRU(pose + c, z, hidden, 1)
        self.prior = GaussianGRU(pose + c, z, hidden, 1)
        self.decoder = DecoderGRU(pose + c + z, pose, hidden, 2)

    def condition(self, action: torch.Tensor, t: int, T: int) -> torch.Tensor:
        one_hot = nn.functional.one_hot(action, self.classes).float()
        return torch.cat([one_hot, torch.full((len(action), 1), t / T)], 1)

    @torch.no_grad()
    def sample(self, action: torch.Tensor, T: int) -> torch.Tensor:
        B = len(action)
        self.prior.init_hidden(B)
        self.decoder.init_hidden(B)
        prev, out = torch.zeros(B, self.pose), []
        for t in range(T):
            h = torch.cat([prev, self.condition(action, t, T)], 1)
            z, _, _, _ = self.prior(h)
            prev, _ = self.decoder(torch.cat([h, z], 1))
            out.append(prev)
        return torch.stack(out, 1)

    def train_step(self, motion: torch.Tensor, action: torch.Tensor, opt, teacher_forcing: bool) -> float:
        B, T, D = motion.shape
        for net in (self.posterior, self.prior, self.decoder):
            net.init_hidden(B)
        prev, loss_mse, loss_kl = torch.zeros(B, D), 0.0, 0.0
        for t in range(T):
            c = self.condition(action, t, T)
            z_q, mu_q, lv_q, _ = self.posterior(torch.cat([motion[:, t], c], 1))
            _, mu_p, lv_p, _ = self.prior(torch.cat([prev, c], 1))
            pred, _ = self.decoder(torch.cat([prev, c, z_q], 1))
            loss_mse = loss_mse + ((pred - motion[:, t]) ** 2).mean()
            kl = 0.5 * (lv_p - lv_q + (lv_q.exp() + (mu_q - mu_p) ** 2) / lv_p.exp() - 1).sum(1).mean()
            loss_kl = loss_kl + kl
            prev = motion[:, t] if teacher_forcing else pred
        loss = loss_mse / T + 1e-4 * loss_kl / T
        opt.zero_grad()
        loss.backward()
        opt.step()
        return loss.item()
