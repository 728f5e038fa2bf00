"""The 2D GPDM on Weizmann's held-out persons: held-out log-likelihood per point per action, and
samples started from each held-out clip's first pose against the real clip (joint speed, jitter),
with a GIF of real | sampled for the docs.

    MOTIONGEN_DATA=... python bench/gpdm_weizmann.py [--checkpoint gpdm_weizmann] [--gif docs/images/gpdm_weizmann.gif]
    MOTIONGEN_DATA=... python bench/gpdm_weizmann.py --validate   # the start latent, chosen on training persons
    MOTIONGEN_DATA=... python bench/gpdm_weizmann.py --validate --set model.root_smooth=2 --name root2
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from common import data_root, write

from motiongen.api import load_pretrained
from motiongen.data import load_dataset


def speed_jitter(x: np.ndarray, fps: float, root: int = 0) -> tuple[float, float, float]:
    """Mean joint speed (px/frame), mean jerk magnitude (px/s^3) and the root's own mean speed
    (px/frame) of one clip (T, J, 3)."""
    v = np.linalg.norm(np.diff(x, axis=0), axis=-1)
    jerk = np.linalg.norm(np.diff(x, n=3, axis=0), axis=-1).mean() * fps**3
    return float(v.mean()), float(jerk), float(v[:, root].mean())


def measure(gen, ds, seed: int, start_latent: str) -> tuple[dict, np.ndarray, np.ndarray, list, list]:
    """Per action of `ds` (a poses dataset of persons the GPDM never saw): log-likelihood per point
    and samples from each clip's first pose against the clip. Returns the rows, per-clip (speed,
    jitter) of real and sampled clips, and the motions with their titles."""
    rows, real_stats, fake_stats, motions, titles = {}, [], [], [], []
    for a, name in enumerate(ds.action_names):
        idx = [i for i in range(len(ds)) if ds.actions[i] == a]
        if not idx:
            continue
        lls = []
        for i in idx:
            clip = ds.clips[i]
            x = torch.tensor(clip[None] * gen.scale)
            lls.append(float(gen.model.log_likelihood(x, torch.tensor([a]))[0]))
            init = (clip[:1] - clip[:1, :1]).astype(np.float32)
            fake = gen.sample_labels(np.array([a]), len(clip), seed + i, initial_pose=init,
                                     start_latent=start_latent)[0] + clip[:1, :1]  # fmt: skip
            real_stats.append(speed_jitter(clip, ds.fps, gen.skeleton.root))
            fake_stats.append(speed_jitter(fake, ds.fps, gen.skeleton.root))
            motions += [clip, fake]
            titles += [f"{ds.names[i]} real", f"{name} GPDM"]
        rs, fs = np.array(real_stats[-len(idx) :]), np.array(fake_stats[-len(idx) :])
        rows[name] = {"held_out_log_likelihood_per_point": round(float(np.mean(lls)), 3), "clips": len(idx),
                      "real_speed": round(float(rs[:, 0].mean()), 3), "sample_speed": round(float(fs[:, 0].mean()), 3),
                      "speed_ratio": round(float(fs[:, 0].mean() / rs[:, 0].mean()), 3)}  # fmt: skip
    return rows, np.array(real_stats), np.array(fake_stats), motions, titles


def ratios(r: np.ndarray, f: np.ndarray) -> dict:
    return {"real_speed_px_per_frame": round(float(r[:, 0].mean()), 3),
            "sample_speed_px_per_frame": round(float(f[:, 0].mean()), 3),
            "speed_ratio": round(float(f[:, 0].mean() / r[:, 0].mean()), 3),
            "real_jitter_px_per_s3": round(float(r[:, 1].mean()), 1),
            "sample_jitter_px_per_s3": round(float(f[:, 1].mean()), 1),
            "jitter_ratio": round(float(f[:, 1].mean() / r[:, 1].mean()), 3),
            "real_root_speed_px_per_frame": round(float(r[:, 2].mean()), 3),
            "sample_root_speed_px_per_frame": round(float(f[:, 2].mean()), 3)}  # fmt: skip


def validate(seed: int, overrides: list[str], name: str) -> None:
    """Two folds inside the training persons: the recipe (with `overrides`) fitted on every other one
    of them, measured on the rest, for each start-latent choice. Touches no held-out person."""
    import tempfile
    from pathlib import Path

    from motiongen.data.video import load_video_dataset
    from motiongen.training.run import resolve_config
    from motiongen.training.run import train as fit_recipe

    recipe = Path(__file__).resolve().parents[1] / "configs" / "gpdm_weizmann.yaml"
    train = load_video_dataset(data_root() / "weizmann").split("train").with_poses(progress=False)
    out = {}
    for k in range(2):  # the folds of data/video.py's SPLITS
        fit, val = train.split(f"train-fold{k}"), train.split(f"val-fold{k}")
        with tempfile.TemporaryDirectory() as tmp:
            cfg = resolve_config(str(recipe), [*overrides, f"train.out_dir={tmp}"], None)
            fit_recipe(cfg, dataset=fit.pose_dataset(), quiet=True)
            gen = load_pretrained(Path(tmp) / "checkpoint")
        ds = val.pose_dataset()
        for choice in ("project", "nearest"):
            rows, r, f, _, _ = measure(gen, ds, seed, choice)
            out[f"fold{k}_{choice}"] = {"fit_persons": fit.person_names, "validation_persons": val.person_names,
                                        **ratios(r, f), "per_action": rows}  # fmt: skip
    score = {c: round(sum(abs(np.log(out[f"fold{k}_{c}"]["speed_ratio"])) for k in range(2)), 4)
             for c in ("project", "nearest")}  # fmt: skip
    ok = {c: all(out[f"fold{k}_{c}"]["jitter_ratio"] <= 1.5 for k in range(2)) for c in score}
    chosen = "nearest" if ok["nearest"] and (score["nearest"] < score["project"] or not ok["project"]) else "project"
    write(f"gpdm_weizmann_validation_{name}" if name else "gpdm_weizmann_start_validation",
          {"overrides": overrides, "folds": out, "sum_abs_log_speed_ratio": score,
           "jitter_within_1_5x": ok, "chosen": chosen})  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="gpdm_weizmann")
    ap.add_argument("--gif", default=None, help="also write real | sampled poses of the held-out clips")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--start-latent", default=None, help="project or nearest (default: the checkpoint's)")
    ap.add_argument("--validate", action="store_true", help="choose the start latent on folds of the training persons")
    ap.add_argument("--set", action="append", default=[], help="with --validate: a recipe override (KEY=VALUE)")
    ap.add_argument("--name", default="", help="with --validate: the results file's suffix")
    args = ap.parse_args()
    if args.validate:
        return validate(args.seed, args.set, args.name)
    gen = load_pretrained(args.checkpoint)
    start_latent = args.start_latent or gen.options["start_latent"]
    test = load_dataset(data_root() / "weizmann", "video_poses", split="test")
    train = load_dataset(data_root() / "weizmann", "video_poses", split="train")
    train_speed = np.array([speed_jitter(c, train.fps)[0] for c in train.clips])  # what the GPDM was fitted to
    rows, r, f, motions, titles = measure(gen, test, args.seed, start_latent)
    for a, name in enumerate(test.action_names):
        if name in rows:
            rows[name]["training_persons_speed"] = round(float(train_speed[train.actions == a].mean()), 3)
    figures = {
        "checkpoint": args.checkpoint,
        "start_latent": start_latent,
        "held_out_persons": sorted(set(test.names)),
        "per_action": rows,
        **ratios(r, f),
        # the training persons' own clips, the speed the GPDM was fitted to, over the held-out persons'
        "training_persons_speed_px_per_frame": round(float(train_speed.mean()), 3),
        "training_over_held_out_speed": round(float(train_speed.mean() / r[:, 0].mean()), 3),
    }
    default = start_latent == gen.options["start_latent"]  # the checkpoint's own setting: the main file
    write("gpdm_weizmann" if default else f"gpdm_weizmann_{start_latent}", figures)
    if args.gif:
        from motiongen.render import render_file

        n = min(len(motions), 16)
        T = min(len(m) for m in motions[:n])
        print(
            f"wrote {render_file([m[:T] for m in motions[:n]], gen.skeleton, args.gif, test.fps, titles[:n], cols=8)}"
        )


if __name__ == "__main__":
    main()
