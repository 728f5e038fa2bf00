"""Gaussian Process Dynamical Model (Wang, Fleet & Hertzmann, PAMI 2008), one per action class.

A class's poses y_t (D) live on a low-dimensional latent trajectory x_t (d = 3) with two GPs:

    dynamics     x_t = f(x_{t-1}) + noise,  k_X(x, x') = a1 exp(-a2/2 |x - x'|^2) + a3 x.x' + 1/a4 delta
    observation  y_t = g(x_t) + noise,      k_Y(x, x') = exp(-b1/2 |x - x'|^2) + 1/b2 delta, scales W

Both maps are integrated out. Several clips per class each have their own trajectory, with an
isotropic Gaussian on its first point; the dynamics GP is shared by all pairs (x_{t-1}, x_t) of
all clips. MAP learning minimises (the paper's Eq. 8)

    L = D/2 ln|K_Y| + 1/2 tr(K_Y^-1 Y W^2 Y^T) - N ln|W|                 (observation)
      + lambda [d/2 ln|K_X| + 1/2 tr(K_X^-1 X_out X_out^T) + 1/2 sum |x_1|^2]   (dynamics)
      + sum ln a_i + sum ln b_i + 1/(2 kappa^2) sum w_k^2                 (priors 1/a, 1/b, N(0, kappa^2))

with lambda = 1, or D/d for the balanced GPDM. Algorithm 1: X from PCA, a = (0.9, 1, 0.1, e),
b = (1, e), W = 1 (the paper's b = (1, 1, e) carries a kernel amplitude that W makes redundant:
scaling W by c is scaling K_Y by 1/c^2, so it is fixed at 1 here, as in the PAMI paper's Eq. 7);
then, for I rounds: W in closed form, w_k^2 = N / (y_k^T K_Y^-1 y_k + 1/kappa^2); the
hyperparameters by L-BFGS for J iterations; the latents by L-BFGS for J iterations. float64 and
Cholesky solves throughout.

A pose vector y is one frame every `frame_step` frames: the root-centred body (the root joint
dropped, it is always 0) and the root's displacement since the point before, so a class's model
says how the body moves, not where it is. Exact GPs cost O(N^3) in points: a class keeps at most
`max_frames` points, `max_sequence_frames` from any one clip (bench/gpdm_scale.py measures fit
time and held-out likelihood against N).

Sampling: a start latent (a training clip's first point, or the latent of a given pose, found by
maximising p(y0 | x), the paper's Eq. 18), the dynamics rolled forward with the GP's mean and
`noise_scale` times its predictive std (or, `sampler=hmc`, Hamiltonian Monte Carlo over the whole
new path under the joint GP with the training pairs), latents between points by Catmull-Rom, poses
by the observation GP's mean (Eq. 19). `log_likelihood(motion, action)` scores a pose sequence
under its class's model (latents at their MAP, Eq. 13), differentiably, as a smoothness term.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch
from scipy.ndimage import gaussian_filter1d
from torch import nn

from motiongen.errors import MotionGenError
from motiongen.models.base import MotionGenerator, SampleOption
from motiongen.models.layers import check_nonnegative
from motiongen.models.registry import register_model

F64 = torch.float64
JITTER = 1e-6  # added to every kernel diagonal: keeps Cholesky well clear of round-off
LOG_BOUND = 15.0  # |ln a_i|, |ln b_i| < this: a line search cannot push a kernel to 0 or infinity


def _bounded(raw: torch.Tensor) -> torch.Tensor:
    """ln a from the optimiser's unbounded variable: smooth, the identity near 0, within +-LOG_BOUND."""
    return LOG_BOUND * torch.tanh(raw / LOG_BOUND)


def _unbounded(log_value: torch.Tensor) -> torch.Tensor:
    return LOG_BOUND * torch.atanh((log_value / LOG_BOUND).clamp(-1 + 1e-12, 1 - 1e-12))


@dataclass
class GPDMConfig:
    name: str = "gpdm"
    latent_dim: int = 3  # d
    frame_step: int = 2  # one pose vector every this many frames (the dynamics' time step)
    max_frames: int = 400  # N: points per class (after frame_step); exact GPs cost O(N^3)
    max_sequence_frames: int = 60  # at most this many points from one clip, so a class sees many clips
    iterations: int = 10  # Algorithm 1's I: rounds of (W, hyperparameters, latents)
    lbfgs_steps: int = 25  # Algorithm 1's J: L-BFGS iterations per block and round
    balanced: bool = False  # balanced GPDM: the dynamics term weighted by D/d
    # fixed dynamics hyperparameters (a1, a2, a3, a4): not learned, so the MAP cannot switch the RBF
    # part off or explain motion as noise (the PAMI paper's remedy for rough trajectories); None: learned
    fixed_alpha: tuple[float, float, float, float] | None = None
    # sampling from a given pose: 0 starts the model's path at its reconstruction of that pose, on
    # its floor (bones stay rigid; a pose the class never showed jumps at the next frame); N > 0
    # keeps the root's offset and fades the rest of the difference out over N frames (no jump)
    start_blend: int = 0
    # sampling from a given pose, its start latent: "project" minimises -ln p(pose | x) (Eq. 18),
    # which can land off the class's trajectories for an unseen person's pose (the path then travels
    # back to them, fast); "nearest" takes the latent of the nearest training pose, on a trajectory
    start_latent: Literal["project", "nearest"] = "project"
    # fitting only: the root's track low-passed by a Gaussian of this std (frames) before the pose
    # vectors are taken, the body about it untouched; a pose detector's frame-to-frame jitter of the
    # pelvis is not motion, and the observation GP otherwise learns it as root steps. 0: as recorded
    root_smooth: float = 0.0
    kappa: float = 1e3  # std of the Gaussian prior on each w_k
    subset_seed: int = 0  # which clips of a class go in when they hold more than max_frames points
    noise_scale: float = 1.0  # sampling: latent noise, times the dynamics GP's predictive std
    sampler: Literal["mean", "hmc"] = "mean"  # mean + noise step by step, or HMC over the whole path
    hmc_steps: int = 20  # sampler=hmc: HMC iterations (10 leapfrog steps each)


def _sqdist(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """(..., n, d), (..., m, d) -> (..., n, m) squared distances (a difference, not |a|^2 + |b|^2 - 2ab:
    exact for the small d here, and its gradient is exact at a == b)."""
    return (a.unsqueeze(-2) - b.unsqueeze(-3)).pow(2).sum(-1)


def dynamics_kernel(a: torch.Tensor, b: torch.Tensor, alpha: torch.Tensor) -> torch.Tensor:
    """k_X without its noise term: a1 exp(-a2/2 |a - b|^2) + a3 a.b."""
    return alpha[0] * torch.exp(-0.5 * alpha[1] * _sqdist(a, b)) + alpha[2] * (a @ b.transpose(-1, -2))


def observation_kernel(a: torch.Tensor, b: torch.Tensor, beta: torch.Tensor) -> torch.Tensor:
    """k_Y without its noise term: exp(-b1/2 |a - b|^2)."""
    return torch.exp(-0.5 * beta[0] * _sqdist(a, b))


def _eye(n: int) -> torch.Tensor:
    return torch.eye(n, dtype=F64)


def _chol(K: torch.Tensor, where: str) -> torch.Tensor:
    L, info = torch.linalg.cholesky_ex(K)
    if (info != 0).any():
        raise MotionGenError(f"{where}: kernel matrix is not positive definite (degenerate latents)")
    return L


def pose_features(motion: torch.Tensor, root: int, step: int, up: torch.Tensor) -> torch.Tensor:
    """(..., T, J, 3) root-offset positions -> (..., n, 3(J-1) + 3) pose vectors, one every `step`
    frames: the root-centred body (root joint dropped), then the root's horizontal displacement
    since the point before (the first point repeats the second's) plus its height over the first
    frame's along `up`. Height, not vertical speed: summed speeds would drift through the floor."""
    p = motion[..., ::step, :, :]
    r = p[..., root, :]
    local = p - r.unsqueeze(-2)
    local = torch.cat([local[..., :root, :], local[..., root + 1 :, :]], -2).flatten(-2)
    up = up.to(r.dtype)
    if p.shape[-3] > 1:
        v = r.diff(dim=-2)
        v = torch.cat([v[..., :1, :], v], -2)
    else:
        v = torch.zeros_like(r)
    v = v - (v @ up)[..., None] * up
    height = (r - motion[..., :1, root, :]) @ up
    return torch.cat([local, v + height[..., None] * up], -1)


def _lbfgs(params: list[torch.Tensor], loss_fn, steps: int, **tolerances) -> None:
    """Minimise loss_fn() over `params` in place: up to `steps` L-BFGS iterations, strong Wolfe
    line search (autograd on, also inside a no-grad sampling call)."""
    with torch.enable_grad():
        opt = torch.optim.LBFGS(params, max_iter=steps, line_search_fn="strong_wolfe", **tolerances)

        def closure():
            opt.zero_grad()
            loss = loss_fn()
            loss.backward()
            return loss

        opt.step(closure)


def catmull_rom(points: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """Points (B, n, d) at times 0..n-1 -> (B, len(u), d) at times u, through every point (ends clamped)."""
    n = points.shape[1]
    if n == 1:
        return points[:, :1].expand(-1, len(u), -1)
    i = u.floor().long().clamp(0, n - 2)
    t = (u - i).to(points.dtype)[None, :, None]
    p0, p1 = points[:, (i - 1).clamp(min=0)], points[:, i]
    p2, p3 = points[:, i + 1], points[:, (i + 2).clamp(max=n - 1)]
    return 0.5 * (2 * p1 + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2 + (3 * p1 - p0 - 3 * p2 + p3) * t**3)


class ClassGPDM(nn.Module):
    """One class's GPDM: its training pose vectors, their latents and the GPs' parameters.

    Fitted attributes end in `_` (scikit-learn style) and are buffers, so a checkpoint holds them;
    their sizes come from the fit, and loading a checkpoint takes the sizes it finds."""

    def __init__(self, dim: int, latent_dim: int):
        super().__init__()
        self.dim, self.latent_dim = dim, latent_dim
        self.register_buffer("Y_", torch.zeros(0, dim))  # (N, D) pose vectors, float32 as the data
        self.register_buffer("mean_", torch.zeros(dim, dtype=F64))
        self.register_buffer("spread_", torch.ones((), dtype=F64))  # the data's std: Y is fitted as (Y - mean) / spread
        self.register_buffer("X_", torch.zeros(0, latent_dim, dtype=F64))  # (N, d) latents
        self.register_buffer("starts_", torch.zeros(0, dtype=torch.long))  # first point of each clip
        self.register_buffer("log_alpha_", torch.zeros(4, dtype=F64))
        self.register_buffer("log_beta_", torch.zeros(2, dtype=F64))
        self.register_buffer("w_", torch.ones(dim, dtype=F64))
        self._cache: dict | None = None

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        for name in list(self._buffers):  # the fit decided the sizes: take the checkpoint's
            key = prefix + name
            if key in state_dict and state_dict[key].shape != self._buffers[name].shape:
                self._buffers[name] = torch.empty_like(state_dict[key])
        self._cache = None
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    @property
    def fitted(self) -> bool:
        return len(self.X_) > 0

    # ---- the objective ---------------------------------------------------------------------------
    def _pairs(self, n: int, starts: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Indices of (x_{t-1}, x_t) pairs inside each clip."""
        first = torch.zeros(n, dtype=torch.bool)
        first[starts] = True
        out = torch.nonzero(~first).squeeze(1)
        return out - 1, out

    def neg_log_posterior(
        self, X, log_alpha, log_beta, w, Yc, starts, balanced: bool = False, kappa: float = 1e3
    ) -> torch.Tensor:
        """The paper's Eq. 8 up to constants, for latents X (N, d), normalised pose vectors Yc (N, D),
        ln a (4,) and ln b (2,)."""
        N, D = Yc.shape
        d = X.shape[1]
        LY = self._observation_factor(X, log_beta.exp())
        l_y = D * LY.diagonal().log().sum() + 0.5 * (w**2 * Yc * torch.cholesky_solve(Yc, LY)).sum()
        l_y = l_y - N * w.log().sum()
        LX, _, Xout = self._dynamics_factor(X, log_alpha.exp(), starts)
        l_x = d * LX.diagonal().log().sum() + 0.5 * (Xout * torch.cholesky_solve(Xout, LX)).sum()
        l_x = l_x + 0.5 * (X[starts] ** 2).sum()
        prior = log_alpha.sum() + log_beta.sum() + (w**2).sum() / (2 * kappa**2)
        return l_y + (D / d if balanced else 1.0) * l_x + prior

    def _observation_factor(self, X: torch.Tensor, beta: torch.Tensor) -> torch.Tensor:
        """Cholesky factor of K_Y over the latents X (N, d), noise and jitter included."""
        return _chol(observation_kernel(X, X, beta) + (1 / beta[1] + JITTER) * _eye(len(X)), "gpdm")

    def _dynamics_factor(self, X: torch.Tensor, alpha: torch.Tensor, starts: torch.Tensor):
        """Cholesky factor of K_X over the pairs' inputs, with those inputs and outputs (Xin, Xout)."""
        i_in, i_out = self._pairs(len(X), starts)
        Xin, Xout = X[i_in], X[i_out]
        return _chol(dynamics_kernel(Xin, Xin, alpha) + (1 / alpha[3] + JITTER) * _eye(len(Xin)), "gpdm"), Xin, Xout

    def _closed_form_w(self, X, log_beta, Yc, kappa) -> torch.Tensor:
        LY = self._observation_factor(X, log_beta.exp())
        return torch.sqrt(len(X) / ((Yc * torch.cholesky_solve(Yc, LY)).sum(0) + 1 / kappa**2))

    def fit(self, sequences: list[np.ndarray], cfg: GPDMConfig, log: list | None = None) -> ClassGPDM:
        """Algorithm 1 on pose-vector sequences [(n_i, D)]; `log` gets the objective per round."""
        if not sequences or sum(len(s) for s in sequences) < 3:
            raise MotionGenError("gpdm fit: a class needs at least 3 pose points")
        Y = torch.tensor(np.concatenate(sequences), dtype=F64)
        starts = torch.tensor(np.cumsum([0] + [len(s) for s in sequences[:-1]]), dtype=torch.long)
        mean = Y.mean(0)
        spread = (Y - mean).std().clamp(min=1e-12)  # one number: the fit sees unit-variance data
        Yc = (Y - mean) / spread
        d = self.latent_dim
        V = torch.linalg.svd(Yc, full_matrices=False)[2][:d]  # PCA
        X = Yc @ V.T
        X = X / X[:, 0].std().clamp(min=1e-12)  # unit spread along the first component
        if X.shape[1] < d:  # fewer points than latent dimensions
            X = torch.cat([X, torch.zeros(len(X), d - X.shape[1], dtype=F64)], 1)
        X = X.clone().requires_grad_(True)
        alpha0 = cfg.fixed_alpha or (0.9, 1.0, 0.1, math.e)
        raw_alpha = _unbounded(torch.tensor(alpha0, dtype=F64).log()).requires_grad_(cfg.fixed_alpha is None)
        raw_beta = _unbounded(torch.tensor([1.0, math.e], dtype=F64).log()).requires_grad_(True)
        w = torch.ones(Y.shape[1], dtype=F64)

        def objective():
            return self.neg_log_posterior(X, _bounded(raw_alpha), _bounded(raw_beta), w, Yc, starts, cfg.balanced,
                                          cfg.kappa)  # fmt: skip

        for _ in range(cfg.iterations):
            with torch.no_grad():
                w = self._closed_form_w(X, _bounded(raw_beta), Yc, cfg.kappa)
            hyper = [raw_beta] if cfg.fixed_alpha else [raw_alpha, raw_beta]
            for params in (hyper, [X]):  # the hyperparameters, then the latents
                _lbfgs(params, objective, cfg.lbfgs_steps, tolerance_grad=1e-9, tolerance_change=1e-12)
            if log is not None:
                with torch.no_grad():
                    log.append(float(objective()))
        with torch.no_grad():
            w = self._closed_form_w(X, _bounded(raw_beta), Yc, cfg.kappa)
        self.Y_ = Y.float()
        self.mean_, self.spread_, self.X_, self.starts_ = mean, spread, X.detach().clone(), starts
        self.log_alpha_ = _bounded(raw_alpha).detach().clone()
        self.log_beta_ = _bounded(raw_beta).detach().clone()
        self.w_ = w.clone()
        self._cache = None
        return self

    # ---- prediction --------------------------------------------------------------------------------
    def _prepared(self) -> dict:
        """Cholesky factors and solves the predictions reuse (rebuilt after a fit or a load)."""
        if self._cache is None:
            alpha, beta = self.log_alpha_.exp(), self.log_beta_.exp()
            Yc = (self.Y_.to(F64) - self.mean_) / self.spread_
            LY = self._observation_factor(self.X_, beta)
            LX, Xin, Xout = self._dynamics_factor(self.X_, alpha, self.starts_)
            self._cache = {
                "alpha": alpha, "beta": beta, "LY": LY, "AY": torch.cholesky_solve(Yc, LY),
                "Xin": Xin, "Xout": Xout, "LX": LX, "AX": torch.cholesky_solve(Xout, LX),
            }  # fmt: skip
        return self._cache

    def predict_pose(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Observation GP at latents (M, d): mean pose vectors (M, D) and the variance (M,) of the
        normalised pose ((y - mean) / spread); per dim it is that over w_k^2."""
        c = self._prepared()
        k = observation_kernel(x, self.X_, c["beta"])
        v = torch.linalg.solve_triangular(c["LY"], k.T, upper=False)
        var = 1 + 1 / c["beta"][1] - (v**2).sum(0)
        return (k @ c["AY"]) * self.spread_ + self.mean_, var.clamp(min=JITTER)

    def predict_next(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Dynamics GP at latents (M, d): mean next latents (M, d) and variance (M,)."""
        c = self._prepared()
        a = c["alpha"]
        k = dynamics_kernel(x, c["Xin"], a)
        v = torch.linalg.solve_triangular(c["LX"], k.T, upper=False)
        var = a[0] + a[2] * (x**2).sum(-1) + 1 / a[3] - (v**2).sum(0)
        return k @ c["AX"], var.clamp(min=JITTER)

    def _pose_nll(self, y: torch.Tensor, x: torch.Tensor, dims: torch.Tensor) -> torch.Tensor:
        """-ln p(y | x) per row over the pose dims `dims` (bool (D,)): (M, D), (M, d) -> (M,)."""
        mu, var = self.predict_pose(x)
        w2 = (self.w_[dims] / self.spread_) ** 2  # per-dim precision in pose units, times var
        r2 = ((y[:, dims] - mu[:, dims]) ** 2 * w2).sum(-1)
        n = int(dims.sum())
        return 0.5 * r2 / var + 0.5 * n * var.log() - 0.5 * w2.log().sum() + 0.5 * n * math.log(2 * math.pi)

    def project(self, y: torch.Tensor, dims: torch.Tensor | None = None, steps: int = 30) -> torch.Tensor:
        """Latents (M, d) of pose vectors (M, D): argmin_x -ln p(y | x) (the paper's Eq. 18) over the
        dims known (`dims`, bool (D,); all by default), from the nearest training pose's latent
        (`steps` L-BFGS iterations; 0 returns that latent)."""
        y = y.to(F64)
        dims = torch.ones(self.dim, dtype=torch.bool) if dims is None else dims
        Y = self.Y_.to(F64)
        d2 = (((y[:, None, dims] - Y[None, :, dims]) * self.w_[dims]) ** 2).sum(-1)
        x = self.X_[d2.argmin(1)].clone().requires_grad_(True)
        if steps:  # 0: the nearest training pose's latent itself
            _lbfgs([x], lambda: self._pose_nll(y, x, dims).sum(), steps)
        return x.detach()

    def path_log_likelihood(self, y: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """ln p(Y, X | model) of pose vectors (B, n, D) on latents (B, n, d), factorised over steps
        (each point's GP prediction from the training data): observation + dynamics + ln N(x_1; 0, I)."""
        B, n, D = y.shape
        d = x.shape[-1]
        all_dims = torch.ones(D, dtype=torch.bool)
        ll = -self._pose_nll(y.reshape(B * n, D), x.reshape(B * n, d), all_dims).view(B, n).sum(1)
        if n > 1:
            mu, var = self.predict_next(x[:, :-1].reshape(-1, d))
            r2 = ((x[:, 1:].reshape(-1, d) - mu) ** 2).sum(-1)
            dyn = -0.5 * (r2 / var + d * var.log() + d * math.log(2 * math.pi))
            ll = ll + dyn.view(B, n - 1).sum(1)
        return ll - 0.5 * (x[:, 0] ** 2).sum(-1) - 0.5 * d * math.log(2 * math.pi)

    def map_latents(self, y: torch.Tensor, steps: int = 300) -> torch.Tensor:
        """The latent path (B, n, d) maximising ln p(Y, X | model) for pose vectors (B, n, D)."""
        y = y.detach().to(F64)
        B, n, D = y.shape
        x = self.project(y.reshape(B * n, D)).view(B, n, -1).requires_grad_(True)
        _lbfgs([x], lambda: -self.path_log_likelihood(y, x).sum(), steps, tolerance_grad=1e-10, tolerance_change=1e-14)
        return x.detach()

    def path_energy(self, x0: torch.Tensor, path: torch.Tensor) -> torch.Tensor:
        """-ln p(path | x0, training pairs) under the joint dynamics GP (the new pairs coupled with
        each other, not step by step): x0 (B, d), path (B, n, d) -> (B,). What HMC samples from."""
        c = self._prepared()
        a, d = c["alpha"], path.shape[-1]
        xin = torch.cat([x0[:, None], path[:, :-1]], 1)  # (B, n, d)
        k_c = dynamics_kernel(c["Xin"].expand(len(x0), -1, -1), xin, a)  # (B, Nin, n)
        v = torch.linalg.solve_triangular(c["LX"].expand(len(x0), -1, -1), k_c, upper=False)
        mean = k_c.transpose(1, 2) @ c["AX"]  # (B, n, d)
        S = dynamics_kernel(xin, xin, a) - v.transpose(1, 2) @ v + (1 / a[3] + JITTER) * _eye(xin.shape[1])
        L = torch.linalg.cholesky(S)
        r = path - mean
        return d * L.diagonal(dim1=1, dim2=2).log().sum(-1) + 0.5 * (r * torch.cholesky_solve(r, L)).sum((1, 2))


@register_model("gpdm")
class GPDM(MotionGenerator):
    """One GPDM per action class behind the generator interface; fitted by `fit(dataset)`."""

    config_class = GPDMConfig
    modalities = ("joints3d", "joints2d")  # 2D poses are (x, y, 0): the same model on the image plane
    train_step = None  # fitted by fit(dataset) (Algorithm 1), not trained by steps
    sampling_needs_autograd = True  # L-BFGS for a given pose's latent, HMC's gradients
    sample_options = (
        SampleOption("noise_scale", float, "latent noise, times the dynamics GP's predictive std",
                     check_nonnegative),
        SampleOption("sampler", str, "mean (mean + noise, step by step) or hmc (the whole path)",
                     lambda v, n: _check_choice(v, n, ("mean", "hmc"))),
        SampleOption("start_latent", str, "from a given pose: project (Eq. 18) or nearest (the nearest training "
                     "pose's latent, on a trajectory)", lambda v, n: _check_choice(v, n, ("project", "nearest"))),
    )  # fmt: skip

    @classmethod
    def from_config(cls, cfg: GPDMConfig, facts: dict) -> GPDM:
        from motiongen.skeleton import Skeleton

        skeleton = Skeleton.from_dict(facts["skeleton"])
        return cls(cfg, facts["num_joints"], facts["num_classes"], skeleton.root, skeleton.up,
                   float(facts.get("scale", 1.0)))  # fmt: skip

    def __init__(
        self, cfg: GPDMConfig, num_joints: int, num_classes: int, root: int = 0, up=(0.0, 1.0, 0.0), scale: float = 1.0
    ):
        super().__init__()
        for key, value, ok in [
            ("latent_dim", cfg.latent_dim, cfg.latent_dim >= 1),
            ("frame_step", cfg.frame_step, cfg.frame_step >= 1),
            ("max_frames", cfg.max_frames, cfg.max_frames >= 3),
            ("max_sequence_frames", cfg.max_sequence_frames, cfg.max_sequence_frames >= 2),
            ("iterations", cfg.iterations, cfg.iterations >= 1),
            ("lbfgs_steps", cfg.lbfgs_steps, cfg.lbfgs_steps >= 1),
            ("kappa", cfg.kappa, cfg.kappa > 0),
            ("hmc_steps", cfg.hmc_steps, cfg.hmc_steps >= 0),
            ("root_smooth", cfg.root_smooth, math.isfinite(cfg.root_smooth) and cfg.root_smooth >= 0),
        ]:
            if not ok:
                raise MotionGenError(f"model.{key}={value} is out of range")
        self.config, self.num_joints, self.num_classes, self.root, self.scale = (
            cfg,
            num_joints,
            num_classes,
            root,
            scale,
        )
        self.up = torch.tensor(up, dtype=F64) / float(np.linalg.norm(up))
        self.dim = 3 * (num_joints - 1) + 3
        self.classes = nn.ModuleList(ClassGPDM(self.dim, cfg.latent_dim) for _ in range(num_classes))
        self.fit_log_: dict[int, list[float]] = {}

    # ---- fitting -------------------------------------------------------------------------------------
    def class_sequences(self, clips: list[np.ndarray], rng: np.random.Generator) -> list[np.ndarray]:
        """Pose-vector sequences of one class's clips (dataset units), in a random order, at most
        `max_sequence_frames` points from each and `max_frames` in all."""
        cfg, out, total = self.config, [], 0
        for i in rng.permutation(len(clips)):
            x = np.asarray(clips[i], dtype=np.float32) * self.scale
            if cfg.root_smooth > 0:
                r = x[:, self.root]
                x = x + (gaussian_filter1d(r, cfg.root_smooth, axis=0, mode="nearest") - r)[:, None]
            x = torch.as_tensor(x)
            y = pose_features(x, self.root, cfg.frame_step, self.up)[: cfg.max_sequence_frames]
            y = y[: cfg.max_frames - total]
            if len(y) >= 2:
                out.append(y.numpy())
                total += len(y)
            if total >= cfg.max_frames:
                break
        return out

    def fit(self, ds) -> GPDM:
        """Algorithm 1 for each class on its clips' points (seconds per class here). A class without
        clips of 2+ points keeps no model: sampling it is refused."""
        from tqdm.auto import tqdm

        for c in tqdm(range(self.num_classes), desc="gpdm fit", unit="class", leave=False, disable=None):
            clips = [x for x, a in zip(ds.clips, ds.actions) if a == c]
            seqs = self.class_sequences(clips, np.random.default_rng([self.config.subset_seed, c]))
            if not seqs:
                continue
            self.fit_log_[c] = []
            try:
                self.classes[c].fit(seqs, self.config, self.fit_log_[c])
            except MotionGenError as e:
                raise MotionGenError(f"{ds.source}: class {ds.action_names[c]!r}: {e}") from None
        if not self.fit_log_:
            raise MotionGenError(f"{ds.source}: no class has a clip of 2+ points to fit a GPDM to")
        return self

    def _check_fitted(self, action: torch.Tensor) -> None:
        unfitted = [c for c in action.unique().tolist() if not self.classes[c].fitted]
        if unfitted:
            raise MotionGenError(f"gpdm: no model of class {', '.join(map(str, unfitted))} (the data it was fitted "
                                 "to had no clip of it)")  # fmt: skip

    # ---- generation ----------------------------------------------------------------------------------
    def _num_points(self, length: int, first: int = 0) -> int:
        s = self.config.frame_step
        return (length - 1 - first + s - 1) // s + 1

    def make_noise(self, batch: int, length: int, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """All the randomness of a `sampler=mean` call: the start clip (uniform) and each step's noise."""
        return {
            "start": torch.rand(batch, generator=generator, dtype=F64),
            "eps": torch.randn(batch, self._num_points(length), self.config.latent_dim, generator=generator,
                               dtype=F64),
        }  # fmt: skip

    def _sample(
        self, action, length, noise, generator, initial_pose, action_weights, noise_scale, sampler, start_latent
    ):
        self._check_fitted(action)
        B, J, s = len(action), self.num_joints, self.config.frame_step
        noise = noise or self.make_noise(B, length, generator)
        if len(noise["start"]) != B or noise["eps"].shape[1] < self._num_points(length):
            raise MotionGenError(f"noise is for batch {len(noise['start'])} and {noise['eps'].shape[1]} points")
        K = 0 if initial_pose is None else initial_pose.shape[1]
        first = max(K - 1, 0)  # the frame the latent path starts at
        n = self._num_points(length, first)
        u = torch.arange(length - first, dtype=F64) / s  # dense frames on the path's time axis
        out = torch.zeros(B, length, J, 3, dtype=F64)
        for c in action.unique().tolist():
            rows = torch.nonzero(action == c).squeeze(1)
            m = self.classes[c]
            if initial_pose is None:
                x0 = m.X_[m.starts_[(noise["start"][rows] * len(m.starts_)).long().clamp(max=len(m.starts_) - 1)]]
                root0 = torch.zeros(len(rows), 3, dtype=F64)
            else:
                g = initial_pose[rows].to(F64)
                feats = pose_features(g[:, max(K - 1 - s, 0) :: s] if K > s else g[:, K - 1 :], self.root, s, self.up)
                dims = torch.ones(self.dim, dtype=torch.bool)
                dims[-3:] = False  # the root's height over some clip's start, and (one pose) its speed: unknown
                if K > s:
                    dims[-3:] = self.up.abs() < 0.5  # the horizontal speed is known
                x0 = m.project(feats[:, -1], dims, steps=0 if start_latent == "nearest" else 30)
                root0 = g[:, K - 1, self.root]
            path = [x0]
            for i in range(1, n):
                mu, var = m.predict_next(path[-1])
                path.append(mu + noise_scale * var.sqrt()[:, None] * noise["eps"][rows, i])
            P = torch.stack(path, 1)
            if sampler == "hmc" and n > 1:
                P = torch.cat([x0[:, None], self._hmc(m, x0, P[:, 1:], generator)], 1)
            x = catmull_rom(P, u)
            y = m.predict_pose(x.reshape(-1, x.shape[-1]))[0].view(len(rows), len(u), self.dim)
            local = y[..., :-3].reshape(len(rows), len(u), J - 1, 3)
            local = torch.cat([local[..., : self.root, :], torch.zeros_like(local[..., :1, :]),
                               local[..., self.root :, :]], -2)  # fmt: skip
            height = y[..., -3:] @ self.up  # over the training clip's first frame
            step = (y[:, 1:, -3:] - height[:, 1:, None] * self.up) / s  # horizontal, per frame
            root = torch.cat([torch.zeros_like(root0[:, None]), step.cumsum(1)], 1)
            root = root + root0[:, None] + (height - height[:, :1])[..., None] * self.up
            out[rows, first:] = local + root[:, :, None]
            if initial_pose is not None and self.config.start_blend > 0:
                # the residual between the given pose and its reconstruction (another body, a pose
                # the class never showed) kept for the root and faded out over `start_blend` frames
                # for the rest of the body: nothing jumps, though bones bend while it fades
                r = g[:, K - 1] - out[rows, first]
                root_r = r[:, self.root : self.root + 1]
                fade = (1 - torch.arange(length - first, dtype=F64) / self.config.start_blend).clamp(min=0)
                out[rows, first:] += root_r[:, None] + (r - root_r)[:, None] * fade.view(1, -1, 1, 1)
            elif initial_pose is not None:  # on the given pose's floor: its reconstruction's lowest joint there
                lift = (g[:, K - 1] @ self.up).min(-1).values - (out[rows, first] @ self.up).min(-1).values
                out[rows, first:] += lift[:, None, None, None] * self.up
        if initial_pose is not None:
            out[:, :K] = initial_pose.to(F64)
        return out.float()

    def _hmc(self, m: ClassGPDM, x0: torch.Tensor, path: torch.Tensor, generator, leapfrog: int = 10):
        """HMC over the new latent path under the joint dynamics GP (Wang et al. §3.2), from `path`.
        Step size: a fifth of the dynamics noise std; a Metropolis test per motion."""
        eps = 0.2 * float(m.log_alpha_[3].mul(-0.5).exp())

        def energy_grad(p):
            with torch.enable_grad():
                p = p.detach().requires_grad_(True)
                e = m.path_energy(x0, p)
                (g,) = torch.autograd.grad(e.sum(), p)
            return e.detach(), g

        e, g = energy_grad(path)
        for _ in range(self.config.hmc_steps):
            mom = torch.randn(path.shape, generator=generator, dtype=F64)
            h0 = e + 0.5 * (mom**2).sum((1, 2))
            p, q, gq = path.clone(), mom.clone(), g
            q = q - 0.5 * eps * gq
            for i in range(leapfrog):
                p = p + eps * q
                e_new, gq = energy_grad(p)
                if i < leapfrog - 1:
                    q = q - eps * gq
            q = q - 0.5 * eps * gq
            h1 = e_new + 0.5 * (q**2).sum((1, 2))
            accept = torch.rand(len(p), generator=generator, dtype=F64).log() < (h0 - h1)
            accept &= torch.isfinite(h1)
            path = torch.where(accept[:, None, None], p, path)
            e = torch.where(accept, e_new, e)
            g = torch.where(accept[:, None, None], gq, g)
        return path

    # ---- the likelihood as a loss --------------------------------------------------------------------
    def log_likelihood(self, motion: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """ln p(Y, X* | class model) per pose point, for motions (B, T, J, 3) in model units: X* the
        MAP latent path (the paper's Eq. 13). Differentiable in `motion` (float64 out, (B,)): at
        the MAP the latents' own dependence on the poses drops out of the gradient (envelope
        theorem), so the gradient is that of the likelihood with X* held fixed. A smoothness
        term for other models: higher is more like the class's recorded motion."""
        action = torch.as_tensor(action)
        self._check_fitted(action)
        y = pose_features(motion.to(F64), self.root, self.config.frame_step, self.up)
        out = torch.zeros(len(motion), dtype=F64)
        for c in action.unique().tolist():
            rows = torch.nonzero(action == c).squeeze(1)
            m = self.classes[c]
            x = m.map_latents(y[rows])
            out = out.index_put((rows,), m.path_log_likelihood(y[rows], x) / y.shape[1])
        return out

    def latent_trajectories(self, c: int) -> list[np.ndarray]:
        """Class c's fitted latent trajectories, one (n_i, d) array per training clip."""
        m = self.classes[c]
        ends = m.starts_.tolist()[1:] + [len(m.X_)]
        return [m.X_[a:b].numpy() for a, b in zip(m.starts_.tolist(), ends)]


def _check_choice(v: str, name: str, choices: tuple[str, ...]) -> None:
    if v not in choices:
        raise MotionGenError(f"{name} must be one of {', '.join(choices)}, not {v!r}")
