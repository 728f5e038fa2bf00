"""Each metric once, as a pure function of arrays (PROTOCOL §3, §5, §6)."""

from __future__ import annotations

import math

import numpy as np
import torch
from scipy import linalg

from motiongen.models.layers import ssim_index


def confusion_matrix(logits: np.ndarray, labels: np.ndarray, num_classes: int) -> np.ndarray:
    """Counts (C, C): row = the label asked for, column = the evaluator's argmax class."""
    conf = np.zeros((num_classes, num_classes), dtype=np.int64)
    np.add.at(conf, (labels, logits.argmax(-1)), 1)
    return conf


def accuracy(conf: np.ndarray) -> float:
    """Confusion-matrix trace over its sum: the fraction of argmax(logits) == label."""
    return float(np.trace(conf) / conf.sum())


def class_accuracy(conf: np.ndarray) -> np.ndarray:
    """Per-class accuracy (recall) from a confusion matrix; NaN for a class never asked for."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.diag(conf) / conf.sum(1)


def fid(feats_a: np.ndarray, feats_b: np.ndarray) -> float:
    """Frechet distance between Gaussians fitted to two feature sets (N, D):
    |mu_a - mu_b|^2 + Tr(S_a + S_b - 2 sqrtm(S_a S_b))."""
    mu_a, mu_b = feats_a.mean(0), feats_b.mean(0)
    s_a, s_b = np.cov(feats_a, rowvar=False), np.cov(feats_b, rowvar=False)
    return frechet_distance(mu_a, s_a, mu_b, s_b)


def frechet_distance(mu_a: np.ndarray, s_a: np.ndarray, mu_b: np.ndarray, s_b: np.ndarray) -> float:
    covmean = linalg.sqrtm(s_a @ s_b)
    if not np.isfinite(covmean).all():
        eps = np.eye(len(s_a)) * 1e-6
        covmean = linalg.sqrtm((s_a + eps) @ (s_b + eps))
    covmean = np.real(covmean)
    diff = mu_a - mu_b
    return float(diff @ diff + np.trace(s_a) + np.trace(s_b) - 2 * np.trace(covmean))


def diversity(feats: np.ndarray, rng: np.random.Generator, pairs: int = 200) -> float:
    """Mean feature distance of `pairs` index pairs drawn uniformly with replacement."""
    i = rng.integers(0, len(feats), pairs)
    j = rng.integers(0, len(feats), pairs)
    return float(np.linalg.norm(feats[i] - feats[j], axis=1).mean())


def multimodality(
    feats: np.ndarray, labels: np.ndarray, num_classes: int, rng: np.random.Generator, pairs: int = 20
) -> float:
    """Mean feature distance of `pairs` same-class pairs per class (PROTOCOL §3).

    The first index is drawn uniformly from the whole set and kept while its class still needs
    pairs; the second is drawn uniformly among motions of the same class.
    """
    by_class = [np.flatnonzero(labels == c) for c in range(num_classes)]
    need = np.full(num_classes, pairs)
    need[[len(ix) == 0 for ix in by_class]] = 0  # classes absent from the set contribute nothing
    dists = []
    while need.sum() > 0:
        i = int(rng.integers(0, len(feats)))
        c = labels[i]
        if need[c] == 0:
            continue
        j = by_class[c][rng.integers(0, len(by_class[c]))]
        dists.append(np.linalg.norm(feats[i] - feats[j]))
        need[c] -= 1
    return float(np.mean(dists))


MMD_BANDWIDTHS = tuple(10.0**k for k in range(-4, 10))  # PROTOCOL §5: 14 values


def mmd(
    x: np.ndarray, y: np.ndarray, bandwidths: tuple[float, ...] = MMD_BANDWIDTHS, kxx: np.ndarray | None = None
) -> np.ndarray:
    """Unbiased MMD for a batch of set pairs: x, y (..., m, D) -> (..., len(bandwidths)).

    MMD^2 = sum_{i != j} [k(x_i,x_j) + k(y_i,y_j) - 2 k(x_i,y_j)] / (m (m - 1)), k = exp(-|x-y|^2/b).
    `kxx`, x's own sums (`offdiag_kernel_sums(x, x)`), can be passed when x is reused.
    """
    m = x.shape[-2]
    kxx = offdiag_kernel_sums(x, x, bandwidths) if kxx is None else kxx
    k = kxx + offdiag_kernel_sums(y, y, bandwidths) - 2 * offdiag_kernel_sums(x, y, bandwidths)
    return np.sqrt(np.maximum(k / (m * (m - 1)), 0))


def offdiag_kernel_sums(x: np.ndarray, y: np.ndarray, bandwidths: tuple[float, ...] = MMD_BANDWIDTHS) -> np.ndarray:
    """sum_{i != j} exp(-|x_i - y_j|^2 / b) per set pair and bandwidth: x, y (..., m, D) -> (..., len(bandwidths)), float64."""
    x = torch.as_tensor(x, dtype=torch.float64)
    y = torch.as_tensor(y, dtype=torch.float64)
    batch, m = x.shape[:-2], x.shape[-2]
    x, y = x.reshape(-1, m, x.shape[-1]), y.reshape(-1, m, y.shape[-1])
    out = torch.empty(len(x), len(bandwidths), dtype=torch.float64)
    step = max(1, (1 << 18) // (m * m))  # set pairs per chunk: 2^18 kernels (2 MB) stay in cache (fastest here)
    for i in range(0, len(x), step):
        out[i : i + step] = _offdiag_sums_chunk(x[i : i + step], y[i : i + step], bandwidths)
    return out.reshape(*batch, len(bandwidths)).numpy()


def _offdiag_sums_chunk(x: torch.Tensor, y: torch.Tensor, bandwidths: tuple[float, ...]) -> torch.Tensor:
    """(n, len(bandwidths)) off-diagonal kernel sums for n set pairs x, y (n, m, D), in float64.

    Where every d/b < 1e-2, the whole matrix's sum by a 4th-order Taylor series in exact moments
    of d (relative error < 1e-10), less its exact diagonal: all such bandwidths in one product;
    where every off-diagonal d/b > 80 the off-diagonal terms are below 1e-34 and taken as 0;
    elsewhere the kernels go into one reused buffer, the diagonal zeroed, and summed. Exp over
    m^2 pairs per frame is the protocol's hot spot.
    """
    m = x.shape[-2]
    d = _sq_dist(x, y)  # (n, m, m)
    diag = torch.diagonal(d, dim1=-2, dim2=-1)  # (n, m)
    d_min, d_max = float(d.masked_fill(torch.eye(m, dtype=torch.bool), math.inf).amin()), float(d.amax())
    out = torch.zeros(len(d), len(bandwidths), dtype=torch.float64)
    taylor = [i for i, b in enumerate(bandwidths) if d_max / b < 1e-2]
    if taylor:
        d2 = d * d
        moments = torch.stack([t.sum((-1, -2)) for t in (d, d2, d2 * d, d2 * d2)], -1)  # sum of d^p, p = 1..4: (n, 4)
        bw = torch.tensor([bandwidths[i] for i in taylor], dtype=torch.float64)
        p = torch.arange(1, 5, dtype=torch.float64)
        coef = (-1.0) ** p / (torch.tensor([1.0, 2.0, 6.0, 24.0]) * bw[:, None] ** p)  # (-1)^p / (p! b^p): (nt, 4)
        out[:, taylor] = m * m + moments @ coef.T - torch.exp(-diag[:, :, None] / bw).sum(1)
    buf = None
    for i, b in enumerate(bandwidths):
        if d_min / b > 80 or i in taylor:
            continue
        buf = torch.empty_like(d) if buf is None else buf
        # exponents clamped at -700: exp takes a slow path (50x here) wherever its result is below
        # the normal range; such a kernel, < 1e-304, changes no MMD that can be the largest
        torch.mul(d, -1.0 / b, out=buf).clamp_(min=-700.0).exp_()
        buf.diagonal(dim1=-2, dim2=-1).zero_()
        out[:, i] = buf.sum((-1, -2))
    return out


def _sq_dist(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return (
        a.square().sum(-1)[..., :, None] + b.square().sum(-1)[..., None, :] - 2 * a @ b.transpose(-1, -2)
    ).clamp_min(0)


def mmd_per_class(
    real: np.ndarray, gen: np.ndarray, real_labels: np.ndarray, gen_labels: np.ndarray, num_classes: int,
    real_sums: dict | None = None,
) -> tuple[float, float]:  # fmt: skip
    """(MMD_avg, MMD_seq) of PROTOCOL §5 for motions (N, T, J, 3) grouped by class: per class the
    largest over the bandwidth sweep, then the mean over classes. Per class both sets are cut to
    the smaller size. `real_sums`, a dict kept with one real set, holds the real side's kernel
    sums per (class, size) across calls (it is filled as they are computed): a third of the work."""
    real_sums = {} if real_sums is None else real_sums
    avg, seq = [], []
    for c in range(num_classes):
        xr, xg = real[real_labels == c], gen[gen_labels == c]
        m = min(len(xr), len(xg))
        if m < 2:
            continue
        xr, xg = xr[:m].reshape(m, xr.shape[1], -1), xg[:m].reshape(m, xg.shape[1], -1)
        frames_r, frames_g = xr.transpose(1, 0, 2), xg.transpose(1, 0, 2)  # (T, m, D): the sets of frame-t poses
        key = f"{c}_{m}"
        if f"frames_{key}" not in real_sums:
            real_sums[f"frames_{key}"] = offdiag_kernel_sums(frames_r, frames_r)
            real_sums[f"seq_{key}"] = offdiag_kernel_sums(xr.reshape(1, m, -1), xr.reshape(1, m, -1))[0]
        avg.append(mmd(frames_r, frames_g, kxx=real_sums[f"frames_{key}"]).mean(0).max())
        seq.append(mmd(xr.reshape(m, -1), xg.reshape(m, -1), kxx=real_sums[f"seq_{key}"]).max())
    return float(np.mean(avg)), float(np.mean(seq))


# ---- physical plausibility (PROTOCOL §6), positions in metres with z up ---------------------------


def _blocks(n: int, size: int = 64):
    """Slices of at most `size` motions: a measure's temporaries per block stay in cache and below
    the allocator's mmap threshold (one pass over a whole 40 MB set costs 2-5x more)."""
    return (slice(i, i + size) for i in range(0, n, size))


def bone_length_std(motion: np.ndarray, parents: list[int] | tuple[int, ...]) -> float:
    """Per bone, the std of its length over each motion, averaged over bones and motions. (N, T, J, 3)."""
    child = [j for j, p in enumerate(parents) if p >= 0]
    par = [parents[j] for j in child]
    total = 0.0
    for b in _blocks(len(motion)):
        v = motion[b][:, :, child] - motion[b][:, :, par]
        total += np.sqrt(np.einsum("ntbi,ntbi->nbt", v, v)).std(axis=-1).sum()  # (n, B) stds
    return float(total / max(len(motion) * len(child), 1))


def joint_speed(motion: np.ndarray) -> float:
    """Mean distance a joint moves from one frame to the next, over joints, frames and motions. (N, T, J, 3)."""
    if motion.shape[1] < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(motion, axis=1), axis=-1).mean())


def jitter(motion: np.ndarray, fps: float) -> float:
    """Mean norm of the third finite difference of positions (m/s^3). (N, T, J, 3)."""
    N, T, J = motion.shape[:3]
    if T < 4:
        return 0.0
    total = 0.0
    for b in _blocks(N):
        d3 = np.diff(motion[b], n=3, axis=1)
        total += np.sqrt(np.einsum("ntji,ntji->ntj", d3, d3)).sum()
    return float(total / max(N * (T - 3) * J, 1) * fps**3)


def foot_skating(motion: np.ndarray, feet: list[int] | tuple[int, ...], fps: float, contact: float = 0.05) -> float:
    """Mean horizontal speed (m/s) of foot joints over the frames where they are within `contact`
    metres of the ground (each motion's lowest point). (N, T, J, 3), z up."""
    if not feet or motion.shape[1] < 2:
        return 0.0
    f = motion[:, :, list(feet)]  # (N, T, F, 3)
    ground = motion[..., 2].min(axis=(1, 2))[:, None, None]
    height = f[:, :-1, :, 2] - ground
    speed = np.linalg.norm(np.diff(f[..., :2], axis=1), axis=-1) * fps
    mask = height < contact
    return float((speed * mask).sum() / max(mask.sum(), 1))


def ground_penetration(motion: np.ndarray) -> float:
    """Mean depth (m) of the lowest joint below the ground, per frame; the ground of each motion is
    its first frame's lowest joint (motions carry no floor of their own). (N, T, J, 3), z up."""
    ground = motion[:, 0, :, 2].min(-1)[:, None]
    return float(np.clip(ground - motion[..., 2].min(-1), 0, None).mean())


# ---- images (the video model's table) -------------------------------------------------------------
def image_l1(a: np.ndarray, b: np.ndarray) -> float:
    """Mean |a - b| over frames (..., H, W, 3) uint8, on the [0, 1] scale."""
    return float(np.abs(a.astype(np.float64) - b.astype(np.float64)).mean() / 255)


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """Peak signal-to-noise ratio in dB, 10 log10(255^2 / MSE), per frame then averaged."""
    err = ((a.astype(np.float64) - b.astype(np.float64)) ** 2).reshape(-1, *a.shape[-3:]).mean((1, 2, 3))
    return float(np.mean(10 * np.log10(255.0**2 / np.maximum(err, 1e-10))))


def ssim(a: np.ndarray, b: np.ndarray, sigma: float = 1.5, size: int = 11) -> float:
    """Structural similarity (Wang et al. 2004) of frames (..., H, W, 3) uint8 (`ssim_index`: a
    Gaussian window, size 11, std 1.5, L = 255, per channel, valid region), averaged over pixels,
    channels and frames."""
    x = torch.tensor(a.reshape(-1, *a.shape[-3:]), dtype=torch.float64).permute(0, 3, 1, 2)
    y = torch.tensor(b.reshape(-1, *b.shape[-3:]), dtype=torch.float64).permute(0, 3, 1, 2)
    return float(ssim_index(x, y, 255.0, sigma, size).mean())


def inception_score(probs: np.ndarray) -> float:
    """exp(E_x KL(p(y|x) || p(y))) of class probabilities (N, classes): 1 for one blurred answer,
    the number of classes for confident answers spread evenly (Salimans et al. 2016)."""
    p = np.clip(np.asarray(probs, dtype=np.float64), 1e-12, 1)
    marginal = p.mean(0, keepdims=True)
    return float(np.exp((p * (np.log(p) - np.log(marginal))).sum(1).mean()))
