"""How the exact GPDM scales: fit time and held-out likelihood against the number of points N of
one class (HumanAct12 warm_up, its largest: 215 clips, about 12,400 frames), and sampling speed.

The class's clips are split 80/20 by a seeded permutation; a model is fitted to N points of the
training clips (the shipped recipe's settings otherwise) and scores the held-out clips' first
60 frames with `GPDM.log_likelihood` (per pose point, nats; higher is better)."""

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, write  # noqa: E402

SIZES = (50, 100, 200, 400, 800)


def main() -> None:
    from motiongen.data import load_dataset
    from motiongen.models.gpdm import GPDM, GPDMConfig
    from motiongen.training.config import load_yaml

    torch.set_num_threads(2)
    ds = load_dataset(data_root() / "humanact12")
    c = ds.action_index("warm_up")
    clips = [x for x, a in zip(ds.clips, ds.actions) if a == c]
    order = np.random.default_rng(0).permutation(len(clips))
    held = [clips[i] for i in order[: len(clips) // 5]]
    train = [clips[i] for i in order[len(clips) // 5 :]]
    test = torch.tensor(np.stack([x[:60] for x in held if len(x) >= 60]))
    recipe = load_yaml(Path(__file__).parent.parent / "configs" / "gpdm_humanact12.yaml")["model"]
    base = GPDMConfig(**{k: v for k, v in recipe.items() if k != "name"})
    out = {"class": "warm_up", "train_clips": len(train), "train_frames": int(sum(len(x) for x in train)),
           "heldout_clips": len(test), "rows": []}  # fmt: skip
    for n in SIZES:
        cfg = replace(base, max_frames=n)
        model = GPDM(cfg, ds.skeleton.num_joints, ds.num_classes, ds.skeleton.root)
        seqs = model.class_sequences(train, np.random.default_rng([0, c]))
        t = time.perf_counter()
        model.classes[c].fit(seqs, cfg)
        fit_s = time.perf_counter() - t
        t = time.perf_counter()
        ll = model.log_likelihood(test, torch.full((len(test),), c))
        ll_s = time.perf_counter() - t
        labels = torch.full((256,), c)
        model.sample(labels[:1], 60, seed=0)
        t = time.perf_counter()
        model.sample(labels[:1], 60, seed=1)
        b1 = time.perf_counter() - t
        t = time.perf_counter()
        model.sample(labels, 60, seed=2)
        b256 = time.perf_counter() - t
        row = {"points": n, "clips": len(seqs), "fit_s": round(fit_s, 2),
               "heldout_loglik_per_point": round(float(ll.mean()), 2),
               "heldout_loglik_sem": round(float(ll.std() / len(ll) ** 0.5), 2),
               "loglik_s": round(ll_s, 2), "sample60_batch1_ms": round(1e3 * b1, 1),
               "sample60_batch256_motions_per_s": round(256 / b256, 1)}  # fmt: skip
        print(row, flush=True)
        out["rows"].append(row)
    write("gpdm_scale", out)


if __name__ == "__main__":
    main()
