"""GlocalNet (Battan et al., WACV 2021): long-term, class-aware motion in two stages.

A motion is seen at two rates. Every k-th frame is a key pose; each key is its root-centred body
pose P_j (J*3) and the root's displacement since the key before, dR_j (3), so a key says nothing
about where the body is, only how it moved: long samples do not drift out of the training range.

    GloGen   key poses, autoregressive at 1/k of the frame rate, as a conditional VAE:
             posterior q(z_j | y_1..y_N, a)   bidirectional GRU over the whole key sequence
                                                  (with `posterior: causal` q(z_j | y_<=j, a), a
                                                  forward GRU: z_j then carries no future plan
                                                  that the prior would have to guess)
             prior     p(z_j | y_<j, a)        GRU over the previous key (a Gaussian, or with
                                                  `prior_components` K a mixture of K; with
                                                  `prior_latent_input` also over z_{j-1})
             decoder   y_j = y_{j-1} + D(y_{j-1}, z_j, a)  (residual on the body pose; dR_j direct)
             first key: from the given initial pose, or g(z_0, a) with z_0 ~ N(0, I), or with
             `init_components` K from a learned mixture of K Gaussians per class (a prior that
             can follow where the encoder puts real poses, so a latent that carries the pose's
             detail still samples real-looking poses)
    LocGen   the k-1 frames between keys j and j+1, from keys j-1..j+2 and the action: an MLP
             giving residuals over the linear interpolation between keys j and j+1, so segments
             meet exactly at the keys and their neighbours carry the velocity across borders.
             With `local_latent` > 0 it is a conditional VAE too: a latent per segment (posterior
             from the true frames, prior N(0, I), or learned from the keys with `local_prior`, its
             log-variance bounded by `local_max_logvar`)
             carries the detail that keys do not fix, which a deterministic regression averages
             away (samples then move less than real clips).

Loss (the paper's): l1 * L_J + l2 * L_MF, L_J = mean_t ||X_t - X^_t||_2 over the pose vector,
L_MF = mean_t ||V_t - V^_t||_2 over the motion flow V_t = X_{t+1} - X_t, on the keys for GloGen
and on the dense frames for LocGen, plus the VAEs' KL terms (what keeps samples from one start
diverse; LocGen's, if it has a latent, weighs `local_kl_weight`, by default `kl_weight`).
`stage` picks what a training phase optimises: "global" (GloGen on real keys), "local" (LocGen
on real keys), "joint" (both end to end: LocGen on GloGen's reconstructed keys), "init" (the
initial-pose generator alone) or "prior" (GloGen's prior alone, fitted to its frozen posterior):
the last two retrain a part afresh with `train.reinit` after the others.

Windows padded past a clip's end are masked (`data.pad_mask: true`): the model never learns that
motion stops where a clip does. With `data.chain_clips: true` windows instead run on into other
clips of the same action (`data.batching`), so GloGen learns what follows an action's end.
Sampling costs T/k recurrent steps and one batched MLP call: linear in T, any T >= 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import torch
from torch import nn

from motiongen.errors import MotionGenError
from motiongen.models.base import MotionGenerator, SampleOption
from motiongen.models.layers import GaussianGRU, check_nonnegative, gaussian_kl, mlp
from motiongen.models.registry import register_model
from motiongen.skeleton import Skeleton


@dataclass
class GlocalConfig:
    name: str = "glocal"
    key_every: int = 5  # k: one key pose every k frames
    hidden: int = 128
    latent: int = 32
    local_hidden: int = 256
    local_latent: int = 0  # LocGen's latent per segment (0: a deterministic LocGen, as runs 1-2)
    stage: Literal["global", "local", "joint", "init", "prior"] = "joint"  # what a training phase optimises
    posterior: Literal["bidirectional", "causal"] = "bidirectional"  # GloGen's posterior: whole sequence, or keys <= j
    joint_weight: float = 1.0  # l1 (L_J)
    flow_weight: float = 1.0  # l2 (L_MF)
    kl_weight: float = 1e-3
    local_kl_weight: float | None = None  # LocGen's KL weight (None: kl_weight, as run 4)
    local_prior: bool = False  # LocGen's latent prior learned from its condition (an MLP), else N(0, I)
    local_max_logvar: float | None = 0.0  # the learned prior's log-variance is clamped above at this (None: never)
    initial_kl_weight: float = 1e-3
    init_components: int = 0  # the initial-pose generator's prior: K Gaussians per class, learned (0: N(0, I))
    prior_components: int = 0  # GloGen's prior per key: a mixture of K Gaussians (0: one Gaussian)
    prior_latent_input: bool = False  # GloGen's prior also sees the previous key's latent z_{j-1} (zeros at j = 1)
    own_prediction_ratio: float = 0.5  # share of iterations that feed GloGen its own keys
    temperature: float = 1.0  # default sampling temperature; training ignores it
    local_temperature: float | None = None  # LocGen's noise scale alone (None: `temperature`)
    context_keys: int = 0  # sampling: every C keys, GloGen's states are recomputed over the last C keys (0: never)


def _norm(x: torch.Tensor) -> torch.Tensor:
    """Euclidean norm over the last dim, with a gradient at 0."""
    return torch.sqrt((x**2).sum(-1) + 1e-8)


def _log_normal(z: torch.Tensor, mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """log N(z; mu, e^logvar), diagonal, summed over the last dim."""
    return -0.5 * (logvar + (z - mu) ** 2 / logvar.exp() + math.log(2 * math.pi)).sum(-1)


def _mixture_log_prob(z: torch.Tensor, logw: torch.Tensor, mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """log p(z) (...) under a mixture of diagonal Gaussians: log-weights (..., K), means and
    log-variances (..., K, Z)."""
    return torch.logsumexp(logw + _log_normal(z[..., None, :], mu, logvar), -1)


def _mixture_params(out: torch.Tensor, K: int, Z: int):
    """A mixture head's output (..., K(1 + 2Z)) -> log-weights (..., K), means and log-variances
    (..., K, Z) of K diagonal Gaussians (log-variances kept in [-10, 4])."""
    mu, lv = out[..., K:].unflatten(-1, (K, 2 * Z)).chunk(2, -1)
    return out[..., :K].log_softmax(-1), mu, lv.clamp(-10.0, 4.0)


def _mixture_pick(logw: torch.Tensor, mu: torch.Tensor, logvar: torch.Tensor, u: torch.Tensor):
    """The component that u (...) in [0, 1] picks by the weights (inverse CDF): its mean and
    log-variance (..., Z). The model draws u as Phi(n) of standard-normal noise n, which, like
    every other draw of the model, stays normal under `api.interpolate`'s variance-preserving blends."""
    cdf = logw.exp().cumsum(-1)
    k = torch.searchsorted(cdf, u[..., None].contiguous()).clamp(max=cdf.shape[-1] - 1)
    k = k[..., None].expand(*k.shape, mu.shape[-1])  # (..., 1, Z)
    return mu.gather(-2, k).squeeze(-2), logvar.gather(-2, k).squeeze(-2)


class MixtureGRU(nn.Module):
    """GaussianGRU with a mixture head: per step the log-weights (B, T, K), means and log-variances
    (B, T, K, Z) of K diagonal Gaussians (`_mixture_params`)."""

    def __init__(self, input_size: int, hidden: int, latent: int, components: int):
        super().__init__()
        self.K, self.Z = components, latent
        self.embed = nn.Linear(input_size, hidden)
        self.gru = nn.GRU(hidden, hidden, 1, batch_first=True)
        self.out = nn.Linear(hidden, components * (1 + 2 * latent))

    def forward(self, x: torch.Tensor, h: torch.Tensor | None = None):
        y, h = self.gru(self.embed(x), h)
        return _mixture_params(self.out(y), self.K, self.Z), h


def _masked_mean(v: torch.Tensor, m: torch.Tensor) -> torch.Tensor:
    m = m.to(v.dtype)
    return (v * m).sum() / m.sum().clamp(min=1.0)


TEMPERATURE_HELP = "scale of the latent noise std, GloGen's and LocGen's (1: the learned prior; <1: less diverse); default: the config's"


@register_model("glocal")
class GlocalNet(MotionGenerator):
    config_class = GlocalConfig
    train_step = "supervised"
    sample_options = (
        SampleOption("temperature", float, TEMPERATURE_HELP, check_nonnegative),
        SampleOption("local_temperature", float, "scale of LocGen's latent noise std alone (the detail between "
                     "keys); default: the config's, else --temperature", check_nonnegative),
        SampleOption("context_keys", int, "every C keys GloGen's recurrent state is recomputed from zero over the "
                     "last C keys, so it is never older than 2C keys (0: never; training windows have 16)",
                     check_nonnegative),
    )  # fmt: skip

    @classmethod
    def from_config(cls, cfg: GlocalConfig, facts: dict) -> GlocalNet:
        return cls(cfg, facts["num_joints"], facts["num_classes"], Skeleton.from_dict(facts["skeleton"]))

    def __init__(self, cfg: GlocalConfig, num_joints: int, num_classes: int, skeleton: Skeleton):
        super().__init__()
        if cfg.key_every < 1:
            raise MotionGenError(f"model.key_every must be >= 1, not {cfg.key_every}")
        check_nonnegative(cfg.temperature, "model.temperature")
        if cfg.local_kl_weight is not None:
            check_nonnegative(cfg.local_kl_weight, "model.local_kl_weight")
        self.config, self.num_joints, self.num_classes, self.root = cfg, num_joints, num_classes, skeleton.root
        J3, C, H, Z, k = num_joints * 3, num_classes, cfg.hidden, cfg.latent, cfg.key_every
        self.pose_dim, self.key_dim = J3, J3 + 3
        D = self.key_dim
        # GloGen
        self.post_embed = nn.Linear(D + C, H)
        both = cfg.posterior == "bidirectional"
        self.post_gru = nn.GRU(H, H, 1, batch_first=True, bidirectional=both)
        self.post_out = nn.Linear((2 if both else 1) * H, 2 * Z)
        Kp, Dp = cfg.prior_components, D + C + (Z if cfg.prior_latent_input else 0)
        self.prior = MixtureGRU(Dp, H, Z, Kp) if Kp else GaussianGRU(Dp, H, Z, 1)
        self.dec_embed = nn.Linear(D + Z + C, H)
        self.dec_gru = nn.GRU(H, H, 2, batch_first=True)
        self.dec_out = nn.Linear(H, D)
        self.init_encoder = mlp(J3 + C, H, 2 * Z)
        self.init_decoder = mlp(Z + C, H, J3)
        Ki = cfg.init_components
        self.init_prior = nn.Linear(C, Ki * (1 + 2 * Z)) if Ki else None  # per class: weights, means, log-variances
        # LocGen: keys j-1..j+2 (pose + root relative to key j) and the action -> k-1 frames
        Zl = cfg.local_latent if k > 1 else 0
        self.local = mlp(4 * D + C + Zl, cfg.local_hidden, max(k - 1, 1) * D) if k > 1 else None
        self.local_post = mlp(4 * D + C + (k - 1) * D, cfg.local_hidden, 2 * Zl) if Zl else None
        self.local_prior = mlp(4 * D + C, cfg.local_hidden, 2 * Zl) if Zl and cfg.local_prior else None

    # ---- representation ------------------------------------------------------------------------
    def _split(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """positions (..., J, 3) -> root-centred pose (..., J*3), root (..., 3)."""
        root = x[..., self.root, :]
        return (x - root[..., None, :]).flatten(-2), root

    def _keys(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Key features y (B, N, D) = [P_j, dR_j] of frames 0, k, 2k, ..., with P (B, N, J*3), root (B, N, 3)."""
        P, root = self._split(x[:, :: self.config.key_every])
        dR = torch.cat([torch.zeros_like(root[:, :1]), root.diff(dim=1)], 1)
        return torch.cat([P, dR], -1), P, root

    # ---- the initial-pose generator ----------------------------------------------------------------
    def _init_mixture(self, a: torch.Tensor):
        """The first key's latent prior p(z_0 | a), a mixture of K diagonal Gaussians per class:
        log-weights (B, K), means and log-variances (B, K, Z). Linear in `a`, so blends of classes
        blend their parameters."""
        return _mixture_params(self.init_prior(a), self.config.init_components, self.config.latent)

    def _init_terms(self, P0: torch.Tensor, a: torch.Tensor) -> dict[str, torch.Tensor]:
        """The initial-pose generator's loss on real first poses P0 (B, J*3): reconstruction and KL
        (to N(0, I), or to the learned mixture, estimated with the posterior's sample)."""
        cfg = self.config
        mu0, lv0 = self.init_encoder(torch.cat([P0, a], -1)).chunk(2, -1)
        z0 = mu0 + torch.randn_like(mu0) * (0.5 * lv0).exp()
        rec = self.init_decoder(torch.cat([z0, a], -1))
        if self.init_prior is None:
            kl0 = gaussian_kl(mu0, lv0, torch.zeros_like(mu0), torch.zeros_like(lv0))
        else:
            kl0 = _log_normal(z0, mu0, lv0) - _mixture_log_prob(z0, *self._init_mixture(a))
        return {"init_joint": cfg.joint_weight * _norm(rec - P0).mean(),
                "init_kl": cfg.initial_kl_weight * kl0.mean(), "_init_kl_raw": kl0.mean().detach()}  # fmt: skip

    def _init_pose(self, a: torch.Tensor, eps0: torch.Tensor, u0: torch.Tensor | None) -> torch.Tensor:
        """A first pose (B, J*3) from the noise: eps0 (B, Z) already scaled by the temperature, and
        with a mixture prior u0 (B,) in [0, 1], which picks the component by its weights."""
        if self.init_prior is None:
            return self.init_decoder(torch.cat([eps0, a], -1))
        mu_k, lv_k = _mixture_pick(*self._init_mixture(a), u0)
        return self.init_decoder(torch.cat([mu_k + eps0 * (0.5 * lv_k).exp(), a], -1))

    # ---- GloGen ----------------------------------------------------------------------------------
    def _prior(self, prev: torch.Tensor, zprev: torch.Tensor, a: torch.Tensor, h=None):
        """GloGen's prior over the previous keys (B, T, D), their latents (B, T, Z; read only with
        `prior_latent_input`) and the action (B, C): its parameters per step, (mu, logvar) or with
        `prior_components` (log-weights, mu, logvar), and the hidden state."""
        parts = [prev, zprev] if self.config.prior_latent_input else [prev]
        x = torch.cat([*parts, a[:, None].expand(-1, prev.shape[1], -1)], -1)
        if self.config.prior_components:
            return self.prior(x, h)
        mu, lv, h = self.prior(x, h)
        return (mu, lv), h

    def _prior_kl(self, z, mu, lv, prior) -> torch.Tensor:
        """KL(q || p) per key: exact for one Gaussian, else estimated with the posterior's sample z."""
        if not self.config.prior_components:
            return gaussian_kl(mu, lv, *prior)
        return _log_normal(z, mu, lv) - _mixture_log_prob(z, *prior)

    def _step(self, prev: torch.Tensor, zprev: torch.Tensor, a: torch.Tensor, hp, hd, eps, z=None, u=None):
        """One key from the previous one (B, D) and its latent (B, Z): the prior's parameters, key,
        new hidden states, and the latent it used (`z`, or mu + eps * std of the component `u` picks)."""
        prior, hp = self._prior(prev[:, None], zprev[:, None], a, hp)
        prior = tuple(p[:, 0] for p in prior)
        if z is None:
            mu_p, lv_p = _mixture_pick(*prior, u) if self.config.prior_components else prior
            z = mu_p + eps * (0.5 * lv_p).exp()
        y, hd = self.dec_gru(self.dec_embed(torch.cat([prev, z, a], -1))[:, None], hd)
        out = self.dec_out(y[:, 0])
        key = torch.cat([prev[:, : self.pose_dim] + out[:, : self.pose_dim], out[:, self.pose_dim :]], -1)
        return prior, key, hp, hd, z

    def _posterior(self, y: torch.Tensor, a: torch.Tensor):
        """q(z_j | keys, a) for keys y (B, N, D): mu, logvar and a sample z (B, N, Z), and the
        previous key's latents z_{j-1} for keys 1..N-1 (zeros before key 1)."""
        c = a[:, None].expand(-1, y.shape[1], -1)
        h, _ = self.post_gru(self.post_embed(torch.cat([y, c], -1)))
        mu, lv = self.post_out(h).chunk(2, -1)
        z = mu + torch.randn_like(mu) * (0.5 * lv).exp()
        return mu, lv, z, torch.cat([torch.zeros_like(z[:, :1]), z[:, 1:-1]], 1)

    def _glogen_train(self, y: torch.Tensor, a: torch.Tensor, own: bool) -> tuple[torch.Tensor, torch.Tensor]:
        """Reconstructed keys 1..N-1 (B, N-1, D) given the real keys, and the KL per key (B, N-1)."""
        N = y.shape[1]
        mu, lv, z, zprev = self._posterior(y, a)
        prev, hp, hd, keys, kls = y[:, 0], None, None, [], []
        for j in range(1, N):
            prior, key, hp, hd, _ = self._step(prev, zprev[:, j - 1], a, hp, hd, None, z[:, j])
            kls.append(self._prior_kl(z[:, j], mu[:, j], lv[:, j], prior))
            keys.append(key)
            prev = key if own else y[:, j]
        return torch.stack(keys, 1), torch.stack(kls, 1)

    def _prior_terms(self, y: torch.Tensor, a: torch.Tensor, kmask: torch.Tensor) -> dict[str, torch.Tensor]:
        """stage prior: GloGen's prior alone, fitted to its frozen posterior's latents on real keys
        (fed the real previous keys, so the whole sequence is one call)."""
        with torch.no_grad():
            mu, lv, z, zprev = self._posterior(y, a)
        prior, _ = self._prior(y[:, :-1], zprev, a)
        kl = _masked_mean(self._prior_kl(z[:, 1:], mu[:, 1:], lv[:, 1:], prior), kmask[:, 1:])
        return {"kl": kl, "_kl_raw": kl.detach()}

    # ---- LocGen ----------------------------------------------------------------------------------
    def _segment_inputs(self, P: torch.Tensor, root: torch.Tensor, a: torch.Tensor):
        """LocGen's condition per segment j: keys j-1..j+2 (poses, roots relative to key j) and the
        action (B, N-1, 4D + C), and the neighbours Pn, Rn (B, N-1, 4, .)."""
        N = P.shape[1]
        idx = torch.arange(N - 1, device=P.device)
        nb = torch.stack([(idx - 1).clamp(min=0), idx, idx + 1, (idx + 2).clamp(max=N - 1)], -1)  # (N-1, 4)
        Pn, Rn = P[:, nb], root[:, nb] - root[:, :-1, None]
        cond = torch.cat([torch.cat([Pn, Rn], -1).flatten(-2), a[:, None].expand(-1, N - 1, -1)], -1)
        return cond, Pn, Rn

    def _local_posterior(self, x: torch.Tensor, P: torch.Tensor, root: torch.Tensor, a: torch.Tensor):
        """q(z_j | the true frames between keys j and j+1, LocGen's condition): mu, logvar (B, N-1, Zl)."""
        k, N = self.config.key_every, P.shape[1]
        pose, r = self._split(x[:, : (N - 1) * k].unflatten(1, (N - 1, k))[:, :, 1:])  # (B, N-1, k-1, .)
        mids = torch.cat([pose, r - root[:, :-1, None]], -1).flatten(-2)  # roots relative to key j
        cond, _, _ = self._segment_inputs(P, root, a)
        return self.local_post(torch.cat([cond, mids], -1)).chunk(2, -1)

    def _local_prior(self, P: torch.Tensor, root: torch.Tensor, a: torch.Tensor, like: torch.Tensor):
        """p(z_j | LocGen's condition): mu, logvar (B, N-1, Zl) from the keys it decodes between, or
        N(0, I) (zeros shaped `like`) without `model.local_prior`. The learned log-variance is at
        most `local_max_logvar`: never wider than N(0, I), the scale the decoder's latents come at;
        keys far from the data (a long sample drifting) would otherwise make it huge."""
        if self.local_prior is None:
            return torch.zeros_like(like), torch.zeros_like(like)
        cond, _, _ = self._segment_inputs(P, root, a)
        mu, lv = self.local_prior(cond).chunk(2, -1)
        bound = self.config.local_max_logvar
        return mu, lv if bound is None else lv.clamp(max=bound)

    def _dense(self, P: torch.Tensor, root: torch.Tensor, a: torch.Tensor, z: torch.Tensor | None = None):
        """Keys' poses P (B, N, J*3) and roots (B, N, 3), LocGen's latents z (B, N-1, Zl) if it has
        them -> positions (B, (N-1)k+1, J, 3)."""
        B, N, _ = P.shape
        k = self.config.key_every
        if N == 1 or k == 1:
            x = P.unflatten(-1, (self.num_joints, 3)) + root[..., None, :]
            return x
        cond, Pn, Rn = self._segment_inputs(P, root, a)
        out = self.local(cond if z is None else torch.cat([cond, z], -1))
        out = out.unflatten(-1, (k - 1, self.key_dim))  # (B, N-1, k-1, D)
        w = torch.arange(1, k, device=P.device, dtype=P.dtype)[:, None] / k  # (k-1, 1)
        lerp_P = Pn[:, :, 1:2] * (1 - w) + Pn[:, :, 2:3] * w  # (B, N-1, k-1, J*3)
        lerp_R = Rn[:, :, 2:3] * w
        mid_P = lerp_P + out[..., : self.pose_dim]
        mid_R = lerp_R + out[..., self.pose_dim :] + root[:, :-1, None]
        seg_P = torch.cat([P[:, :-1, None], mid_P], 2).flatten(1, 2)  # (B, (N-1)k, J*3)
        seg_R = torch.cat([root[:, :-1, None], mid_R], 2).flatten(1, 2)
        Pall, Rall = torch.cat([seg_P, P[:, -1:]], 1), torch.cat([seg_R, root[:, -1:]], 1)
        return Pall.unflatten(-1, (self.num_joints, 3)) + Rall[..., None, :]

    # ---- training ------------------------------------------------------------------------------
    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Loss terms for motion (B, T, J, 3) root-offset, action (B,), optional mask (B, T) of real frames."""
        cfg, k = self.config, self.config.key_every
        x = batch["motion"]
        T = (x.shape[1] - 1) // k * k + 1  # whole segments only
        if T < k + 1:
            raise MotionGenError(f"glocal: training windows need at least {k + 1} frames (data.length)")
        x = x[:, :T]
        mask = batch.get("mask", torch.ones(x.shape[:2], dtype=torch.bool, device=x.device))[:, :T]
        last = x[torch.arange(len(x)), (mask.sum(1) - 1).clamp(min=0)]  # (B, J, 3): each clip's last real frame
        x = torch.where(mask[..., None, None], x, last[:, None])  # padding is its last pose, whatever was there
        a = nn.functional.one_hot(batch["action"], self.num_classes).float()
        y, P, root = self._keys(x)
        kmask = mask[:, ::k]
        terms: dict[str, torch.Tensor] = {}
        if cfg.stage == "init":  # the initial-pose generator alone
            return self._init_terms(P[:, 0], a)
        if cfg.stage == "prior":  # GloGen's prior alone
            return self._prior_terms(y, a, kmask)
        init = self._init_terms(P[:, 0], a)  # the first key: the initial-pose generator (a CVAE on P_0)
        if cfg.stage in ("global", "joint"):
            own = bool(torch.rand(()) < cfg.own_prediction_ratio)
            keys, kl = self._glogen_train(y, a, own)
            m = kmask[:, 1:]
            l_j = _masked_mean(_norm(keys[..., : self.pose_dim] - y[:, 1:, : self.pose_dim]), m)
            l_j = l_j + _masked_mean(_norm(keys[..., self.pose_dim :] - y[:, 1:, self.pose_dim :]), m)
            full = torch.cat([y[:, :1], keys], 1)
            l_mf = _masked_mean(_norm(full.diff(dim=1) - y.diff(dim=1)), m)
            terms["key_joint"] = cfg.joint_weight * l_j
            terms["key_flow"] = cfg.flow_weight * l_mf
            terms["kl"] = cfg.kl_weight * _masked_mean(kl, m)
            terms["init_joint"], terms["init_kl"] = init["init_joint"], init["init_kl"]
            terms["_kl_raw"] = _masked_mean(kl, m).detach()
        if cfg.stage in ("local", "joint"):
            if cfg.stage == "joint":  # LocGen on GloGen's keys: their roots integrate the predicted dR
                Pk = full[..., : self.pose_dim]
                Rk = full[..., self.pose_dim :].cumsum(1) + root[:, :1]
            else:
                Pk, Rk = P, root
            z_local = None
            if self.local_post is not None:  # the posterior sees the real keys and frames
                mu_l, lv_l = self._local_posterior(x, P, root, a)
                z_local = mu_l + torch.randn_like(mu_l) * (0.5 * lv_l).exp()
                mu_p, lv_p = self._local_prior(Pk, Rk, a, mu_l)
                kl_l = gaussian_kl(mu_l, lv_l, mu_p, lv_p)
                kl_l = _masked_mean(kl_l, kmask[:, 1:])
                w = cfg.kl_weight if cfg.local_kl_weight is None else cfg.local_kl_weight
                terms["local_kl"] = w * kl_l
                terms["_local_kl_raw"] = kl_l.detach()
            dense = self._dense(Pk, Rk, a, z_local)  # (B, T, J, 3)
            d_pose, d_root = self._split(dense)
            t_pose, t_root = self._split(x)
            l_j = _masked_mean(_norm(d_pose - t_pose), mask) + _masked_mean(_norm(d_root - t_root), mask)
            both = mask[:, 1:] & mask[:, :-1]
            l_mf = _masked_mean(_norm(dense.diff(dim=1).flatten(-2) - x.diff(dim=1).flatten(-2)), both)
            terms["joint"] = cfg.joint_weight * l_j
            terms["flow"] = cfg.flow_weight * l_mf
        return terms

    # ---- generation ----------------------------------------------------------------------------
    def _num_keys(self, length: int) -> int:
        return (length - 1 + self.config.key_every - 1) // self.config.key_every + 1

    def make_noise(self, batch: int, length: int, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """All the randomness of `sample`: GloGen's per-key noise, the first key's, and LocGen's per
        segment (if it has a latent)."""
        Z, N = self.config.latent, self._num_keys(length)
        noise = {
            "eps": torch.randn(batch, N, Z, generator=generator),
            "eps0": torch.randn(batch, Z, generator=generator),
        }
        if self.local_post is not None:
            noise["eps_local"] = torch.randn(batch, N - 1, self.config.local_latent, generator=generator)
        if self.init_prior is not None:
            noise["u0"] = torch.randn(batch, generator=generator)
        if self.config.prior_components:
            noise["u"] = torch.randn(batch, N, generator=generator)
        return noise

    def _refreshed_states(self, prevs: list[torch.Tensor], zs: list[torch.Tensor], a: torch.Tensor):
        """GloGen's prior and decoder states after running from zero over the given keys' inputs:
        previous keys (B, D) and, one longer, the latents (B, Z) from the one before the first key
        to the last key's own; in one call per network."""
        prev, zprev, z = torch.stack(prevs, 1), torch.stack(zs[:-1], 1), torch.stack(zs[1:], 1)
        c = a[:, None].expand(-1, prev.shape[1], -1)
        _, hp = self._prior(prev, zprev, a)
        _, hd = self.dec_gru(self.dec_embed(torch.cat([prev, z, c], -1)))
        return hp, hd

    def _sample(self, action, length, noise, generator, initial_pose, action_weights, temperature,
                local_temperature, context_keys):  # fmt: skip
        B = len(action)
        dev = next(self.parameters()).device
        N = self._num_keys(length)
        noise = noise or self.make_noise(B, length, generator)
        if tuple(noise["eps"].shape[:2]) != (B, N) or len(noise["eps0"]) != B:
            raise MotionGenError(f"noise is for {tuple(noise['eps'].shape[:2])} (batch, keys), not {(B, N)}")
        if self.local_post is not None and tuple(noise.get("eps_local", torch.empty(0)).shape[:2]) != (B, N - 1):
            raise MotionGenError(f"noise needs eps_local of (batch, segments) {(B, N - 1)}")
        if self.config.prior_components and tuple(noise.get("u", torch.empty(0)).shape) != (B, N):
            raise MotionGenError(f"noise needs u of (batch, keys) {(B, N)}: GloGen's mixture components")
        if self.init_prior is not None and tuple(noise.get("u0", torch.empty(0)).shape) != (B,):
            raise MotionGenError(f"noise needs u0 of (batch,) {(B,)}: the initial pose's mixture component")
        eps, eps0 = temperature * noise["eps"].to(dev), temperature * noise["eps0"].to(dev)
        # the mixtures' component choices, uniform: Phi of their normal noise, for every key at once
        u = torch.special.ndtr(noise["u"].to(dev)) if self.config.prior_components else None
        a = nn.functional.one_hot(action.to(dev), self.num_classes).float()
        given_keys = 0
        if initial_pose is not None:
            g = initial_pose.to(dev).float()
            gy, gP, groot = self._keys(g)
            given_keys = gy.shape[1]
            P0, root0 = gP[:, 0], groot[:, 0]
        else:
            u0 = torch.special.ndtr(noise["u0"].to(dev)) if self.init_prior is not None else None
            P0, root0 = self._init_pose(a, eps0, u0), torch.zeros(B, 3, device=dev)
        prev = torch.cat([P0, torch.zeros(B, 3, device=dev)], -1)
        zprev = torch.zeros(B, self.config.latent, device=dev)  # the latent before key 1
        keys, hp, hd, prevs, zs = [prev], None, None, [], [zprev]
        for j in range(1, N):
            if context_keys and j > context_keys and (j - 1) % context_keys == 0:
                hp, hd = self._refreshed_states(prevs[-context_keys:], zs[-context_keys - 1 :], a)
            _, key, hp, hd, zprev = self._step(prev, zprev, a, hp, hd, eps[:, j], u=None if u is None else u[:, j])
            if context_keys:
                prevs.append(prev)
                zs.append(zprev)
            if j < given_keys:
                key = gy[:, j]
            keys.append(key)
            prev = key
        y = torch.stack(keys, 1)
        Pk, Rk = y[..., : self.pose_dim], y[..., self.pose_dim :].cumsum(1) + root0[:, None]
        t_local = temperature if local_temperature is None else local_temperature
        z_local = None
        if self.local_post is not None:
            eps_local = noise["eps_local"].to(dev)
            mu_p, lv_p = self._local_prior(Pk, Rk, a, eps_local)
            z_local = mu_p + t_local * eps_local * (0.5 * lv_p).exp()
        x = self._dense(Pk, Rk, a, z_local)[:, :length]
        if initial_pose is not None:
            x[:, : initial_pose.shape[1]] = initial_pose.to(dev).float()
        return x
