"""Where GlocalNet's 60-frame gap comes from: the protocol's row for sets that swap one part of
the shipped model for real data (no training, no choice made on it; a diagnosis).

    real keys + lerp      every 5th frame of a real window, straight lines between (no model)
    real keys + LocGen    the same keys, LocGen's frames between (latents from its prior)
    GloGen from its posterior  GloGen fed its own keys from a real first key, its latents from its
                          posterior on the real keys (what GloGen reconstructs), LocGen between
    real start + GloGen   GloGen and LocGen from a real window's first pose (no initial-pose generator)
    GloGen + lerp         the shipped model's keys, straight lines between
    shipped               the shipped model as sampled
    shipped, bones fixed  each bone of its samples set to its mean length over the motion
    fitted start + GloGen the initial-pose generator's latent from a Gaussian per class fitted to
                          its encoder's means on real frames (not N(0, I))

Real windows are the protocol's (random 61-frame crops of the clips, padded with the last pose).
Writes bench/results/glocal_first_window_NAME.{json,md}.

    python bench/glocal_first_window.py [--checkpoint glocal_humanact12] [--reps 10] [--seed 500]
"""

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import RESULTS, data_root  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="glocal_humanact12")
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--seed", type=int, default=500)
    ap.add_argument("--mmd", action="store_true")
    args = ap.parse_args()

    from motiongen import api
    from motiongen.data import load_dataset
    from motiongen.data.transforms import crop_or_pad, root_offset
    from motiongen.metrics.protocol import ModelSource, evaluate, evaluator_for, format_markdown, write_results

    gen = api.load_pretrained(args.checkpoint)
    m = gen.model.eval()
    ds = load_dataset(data_root() / Path(gen.meta["run"]["data"]["path"]).name)
    ev = evaluator_for(ds)
    k, L = m.config.key_every, ev.length
    by_class = [np.flatnonzero(ds.actions == c) for c in range(ds.num_classes)]

    def real_windows(labels, seed):
        rng = np.random.default_rng(seed)
        pick = [rng.choice(by_class[c]) for c in labels]
        x = np.stack([root_offset(crop_or_pad(ds.clips[i], L + k, rng), ds.skeleton.root) for i in pick])
        return torch.tensor(x * gen.scale, dtype=torch.float32)

    def lerp(x):  # (B, T, J, 3), keys every k frames kept, straight lines between
        keys = x[:, ::k]
        w = torch.arange(k, dtype=x.dtype)[:, None, None] / k
        seg = keys[:, :-1, None] * (1 - w) + keys[:, 1:, None] * w  # (B, N-1, k, J, 3)
        return torch.cat([seg.flatten(1, 2), keys[:, -1:]], 1)

    def onehot(labels):
        return torch.nn.functional.one_hot(torch.as_tensor(labels), m.num_classes).float()

    @torch.no_grad()
    def real_keys_lerp(labels, length, seed):
        return (lerp(real_windows(labels, seed)) / gen.scale).numpy()[:, :length]

    def locgen(P, root, a, length, generator=None):  # LocGen between keys, its latents from its prior
        z = None
        if m.local_post is not None:
            eps = torch.randn(len(P), P.shape[1] - 1, m.config.local_latent, generator=generator)
            mu, lv = m._local_prior(P, root, a, eps)
            z = mu + eps * (0.5 * lv).exp()
        return (m._dense(P, root, a, z) / gen.scale).numpy()[:, :length]

    @torch.no_grad()
    def real_keys_locgen(labels, length, seed):
        _, P, root = m._keys(real_windows(labels, seed))
        return locgen(P, root, onehot(labels), length, torch.Generator().manual_seed(seed))

    @torch.no_grad()
    def posterior_keys(labels, length, seed):  # GloGen fed its own keys, latents from its posterior
        x = real_windows(labels, seed)
        y, _, root = m._keys(x)
        a = onehot(labels)
        torch.manual_seed(seed)
        keys, _ = m._glogen_train(y, a, own=True)
        full = torch.cat([y[:, :1], keys], 1)
        Pk, Rk = full[..., : m.pose_dim], full[..., m.pose_dim :].cumsum(1) + root[:, :1]
        return locgen(Pk, Rk, a, length)  # (the global generator, seeded above)

    def real_start(labels, length, seed):
        init = real_windows(labels, seed)[:, :1]
        return (m.sample(torch.as_tensor(labels), length, seed=seed, initial_pose=init) / gen.scale).numpy()

    def glogen_lerp(labels, length, seed):
        x = torch.tensor(gen.sample_labels(labels, length + k, seed))
        return lerp(x).numpy()[:, :length]

    def shipped(labels, length, seed):
        return gen.sample_labels(labels, length, seed)

    parents, order = ds.skeleton.parents, [j for j in ds.skeleton.order if ds.skeleton.parents[j] >= 0]

    def fixed_bones(x):  # each bone at its mean length over the motion, directions kept
        out = x.copy()
        for j in order:
            d = x[:, :, j] - x[:, :, parents[j]]
            n = np.linalg.norm(d, axis=-1, keepdims=True)
            out[:, :, j] = out[:, :, parents[j]] + d / np.maximum(n, 1e-9) * n.mean(1, keepdims=True)
        return out

    def shipped_fixed(labels, length, seed):
        return fixed_bones(gen.sample_labels(labels, length, seed))

    # the initial-pose generator's latent drawn from a Gaussian per class fitted to its encoder's
    # means over every 5th frame of the real clips, instead of from N(0, I)
    with torch.no_grad():
        frames = [(c[::5] - c[::5, ds.skeleton.root : ds.skeleton.root + 1]) * gen.scale for c in ds.clips]
        lab = np.concatenate([np.full(len(f), a) for f, a in zip(frames, ds.actions)])
        P = torch.tensor(np.concatenate(frames), dtype=torch.float32).flatten(1)
        mu0 = m.init_encoder(torch.cat([P, onehot(lab)], -1)).chunk(2, -1)[0].numpy().astype(np.float64)
    fits = [(mu0[lab == c].mean(0), np.linalg.cholesky(np.cov(mu0[lab == c].T) + 1e-6 * np.eye(mu0.shape[1])))
            for c in range(ds.num_classes)]  # fmt: skip

    def expost_start(labels, length, seed):
        rng = np.random.default_rng(seed)
        z = np.stack([fits[c][0] + fits[c][1] @ rng.standard_normal(mu0.shape[1]) for c in labels])
        with torch.no_grad():
            P0 = m.init_decoder(torch.cat([torch.tensor(z, dtype=torch.float32), onehot(labels)], -1))
        init = P0.unflatten(-1, (m.num_joints, 3))[:, None]
        return (m.sample(torch.as_tensor(labels), length, seed=seed, initial_pose=init) / gen.scale).numpy()

    sources = [ModelSource(n, f) for n, f in [("real keys + lerp", real_keys_lerp),
               ("real keys + LocGen", real_keys_locgen), ("GloGen from its posterior", posterior_keys),
               ("real start + GloGen", real_start),
               ("GloGen + lerp", glogen_lerp), ("shipped", shipped), ("shipped, bones fixed", shipped_fixed),
               ("fitted start + GloGen", expost_start)]]  # fmt: skip
    rows = evaluate(ds, ev, sources, args.reps, args.seed, with_mmd=args.mmd)
    title = f"{args.checkpoint}: one part swapped for real data, {L}-frame protocol, {args.reps} reps, seed {args.seed}"
    print(format_markdown(rows, title))
    name = Path(args.checkpoint).name
    info = {"title": title, "checkpoint": args.checkpoint, "reps": args.reps, "seed": args.seed}
    for f in write_results(rows, RESULTS / f"glocal_first_window_{name}", info):
        print("wrote", f)


if __name__ == "__main__":
    main()
