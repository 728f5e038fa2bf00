"""The `motiongen` command line: subcommands that parse arguments and call library functions."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from motiongen.errors import MotionGenError


def _data_path(arg: str | None) -> str:
    path = arg or os.environ.get("MOTIONGEN_DATA")
    if not path:
        raise MotionGenError("no dataset given: pass --data PATH or set MOTIONGEN_DATA")
    return path


# ---- data ----------------------------------------------------------------------------------------
def cmd_data_info(args: argparse.Namespace) -> None:
    from motiongen.data import load_dataset

    ds = load_dataset(args.path, args.format, skip_bad=args.skip_bad)
    s = ds.summary()
    if args.json:
        print(json.dumps(s, indent=1))
        return
    print(f"{s['source']}")
    print(f"  clips: {s['clips']:,}   frames: {s['frames']:,}   fps: {s['fps']:g}")
    print(f"  skeleton: {s['skeleton']} ({s['joints']} joints)")
    print(f"  clip length: {s['length_min']}..{s['length_max']} frames")
    print(f"  classes ({len(s['classes'])}):")
    for name, count in s["classes"].items():
        print(f"    {name:<24} {count:>6}")
    print("  length histogram (frames: clips):")
    for rng, count in s["length_histogram"].items():
        print(f"    {rng:>9}: {count:>5} {'#' * int(40 * count / max(1, s['clips']))}")
    if ds.skipped:
        print(f"  skipped {len(ds.skipped)} bad clips:")
        for _, why in ds.skipped[:20]:
            print(f"    {why}")


def cmd_data_convert(args: argparse.Namespace) -> None:
    """BVH -> npz, npz -> BVH (one file per motion), or any dataset folder -> npz."""
    import numpy as np

    from motiongen.data import load_dataset, load_motions, save_motions
    from motiongen.data.bvh import write_bvh
    from motiongen.data.transforms import crop_or_pad

    src, out = Path(args.input), Path(args.out)
    if out.suffix.lower() == ".bvh" or (src.suffix.lower() == ".npz" and out.suffix == ""):
        mf = load_motions(src)
        if len(mf) == 1 and out.suffix.lower() == ".bvh":
            targets = [out]
        else:
            base = out.with_suffix("") if out.suffix else out
            targets = [base / f"{i:04d}_{mf.action_names[a]}.bvh" for i, a in enumerate(mf.action)]
        for i, t in enumerate(targets):
            write_bvh(t, mf.motion[i, : mf.lengths[i]], mf.skeleton, mf.fps)
        print(f"wrote {len(targets)} BVH file(s) to {targets[0].parent if len(targets) > 1 else targets[0]}")
        return
    if out.suffix.lower() != ".npz":
        raise MotionGenError(f"{out}: output must be .npz, .bvh, or a folder for BVH files")
    ds = load_dataset(src, args.format, skip_bad=args.skip_bad)
    T = args.length or max(ds.lengths)
    rng = np.random.default_rng(args.seed)
    motion = np.stack([crop_or_pad(c, T, rng) for c in ds.clips])
    lengths = np.minimum(ds.lengths, T)
    save_motions(out, motion, ds.actions, ds.action_names, ds.skeleton, ds.fps, lengths)
    print(f"wrote {len(ds)} motions of {T} frames to {out}" + (f" (skipped {len(ds.skipped)})" if ds.skipped else ""))


# ---- render --------------------------------------------------------------------------------------
def cmd_render(args: argparse.Namespace) -> None:
    from motiongen.data import load_motions
    from motiongen.render import render_file

    mf = load_motions(args.file)
    index = list(range(len(mf)))[: args.max] if args.index is None else args.index
    for i in index:
        if not 0 <= i < len(mf):
            raise MotionGenError(f"{args.file}: no motion {i} (the file has {len(mf)})")
    motions = [mf.motion[i, : mf.lengths[i]] for i in index]
    titles = [mf.action_names[mf.action[i]] for i in index]
    out = render_file(motions, mf.skeleton, args.out, args.fps or mf.fps, titles, every=args.every, cols=args.cols)
    print(f"wrote {out}")


# ---- parser --------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    from motiongen import __version__

    p = argparse.ArgumentParser(prog="motiongen", description="Action-conditioned 3D human motion generation.")
    p.add_argument("--version", action="version", version=f"motiongen {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    data = sub.add_parser("data", help="inspect and convert motion data").add_subparsers(
        dest="data_command", required=True
    )
    info = data.add_parser("info", help="clips, frames, classes, lengths, fps and skeleton of a dataset")
    info.add_argument("path", help="dataset folder (HumanAct12, CMU, motion folder, BVH) or .npz/.bvh file")
    info.add_argument("--format", default="auto", help="auto|humanact12|cmu|folder|bvh|npz")
    info.add_argument("--skip-bad", action="store_true", help="skip unreadable clips and count them")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.set_defaults(func=cmd_data_info)

    conv = data.add_parser("convert", help="BVH/dataset -> npz, npz -> BVH")
    conv.add_argument("input", help="a .bvh file, a dataset folder, or a .npz motion file")
    conv.add_argument("--out", required=True, help="X.npz, X.bvh (one motion), or a folder for one BVH per motion")
    conv.add_argument("--format", default="auto", help="input dataset format (auto-detected)")
    conv.add_argument("--length", type=int, default=0, help="crop/pad every clip to this many frames (npz output)")
    conv.add_argument("--seed", type=int, default=0, help="seed of the random crop windows")
    conv.add_argument("--skip-bad", action="store_true", help="skip unreadable clips and count them")
    conv.set_defaults(func=cmd_data_convert)

    rend = sub.add_parser("render", help="stick-figure GIF/MP4 grid or PNG filmstrip of a motion file")
    rend.add_argument("file", help="a .npz motion file")
    rend.add_argument("--out", required=True, help="X.gif, X.mp4 (animated grid) or X.png (filmstrip)")
    rend.add_argument("--index", type=int, nargs="*", help="which motions (default: the first --max)")
    rend.add_argument("--max", type=int, default=8, help="at most this many motions")
    rend.add_argument("--every", type=int, default=10, help="filmstrip: every k-th frame")
    rend.add_argument("--cols", type=int, default=None, help="grid columns")
    rend.add_argument("--fps", type=float, default=None, help="playback rate (default: the file's)")
    rend.set_defaults(func=cmd_render)

    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except MotionGenError as e:
        print(f"motiongen: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("motiongen: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
