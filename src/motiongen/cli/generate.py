"""`motiongen sample`, `interpolate` and `demo`: motions from a model."""

from __future__ import annotations

import argparse
from pathlib import Path

from motiongen import DEFAULT_GENERATOR
from motiongen.cli.common import (
    MAX_BYTES,
    MAX_FRAMES,
    MAX_STEPS,
    MODEL_OPTIONS_HELP,
    SEED,
    check_positive,
    model_options,
    ranged,
)
from motiongen.errors import MotionGenError


def _initial_pose(path: str | None, skeleton, frames: int = 1):
    """The first `frames` poses (K, J, 3) of a clip (.npy) or motion file (.npz, its first motion),
    root-offset by the first frame's root; None without a path."""
    if not path:
        return None
    import numpy as np

    from motiongen.data import load_motions, load_npy_clip

    check_positive("--initial-frames", frames)
    # both loaders validate shape, joint count and finiteness
    if path.endswith(".npz"):
        mf = load_motions(path, skeleton=skeleton)
        clip = mf.motion[0, : mf.lengths[0]]
    else:
        clip = load_npy_clip(path, skeleton.num_joints)
    if len(clip) < frames:
        raise MotionGenError(f"{path}: has {len(clip)} frames, --initial-frames asks for {frames}")
    x = clip[:frames]
    # units: bones ~1000x or ~1/1000 the skeleton's are a millimetre/metre mix-up, not a pose
    from motiongen.skeleton.skeleton import unit_mixup

    ratio = skeleton.bone_scale(x) / max(skeleton.nominal_bone_scale(), 1e-12)
    likely = unit_mixup(ratio)
    if likely:
        raise MotionGenError(f"{path}: its bones are {ratio:.3g}x the skeleton's; the pose is in other units "
                             f"({likely} where the data is in {skeleton.units}?)")  # fmt: skip
    return (x - x[:1, skeleton.root : skeleton.root + 1]).astype(np.float32)


def cmd_sample(args: argparse.Namespace) -> None:
    import numpy as np

    from motiongen.api import load_pretrained, plan_samples, write_samples

    if Path(args.out).suffix.lower() != ".npz":
        raise MotionGenError(f"{args.out}: --out is the motion file (.npz); --gif, --mp4 and --png add renderings")
    gen = load_pretrained(args.checkpoint)
    options = model_options([gen], args.model_options, "sample")
    n = args.num * (len(gen.action_names) if args.action == "all" else len(args.action.split(",")))
    need = n * args.length * gen.skeleton.num_joints * 3 * 4
    if need > MAX_BYTES:
        raise MotionGenError(f"{n:,} motions of {args.length:,} frames need {need / 2**30:.1f} GiB; "
                             f"at most {MAX_BYTES / 2**30:.0f} GiB per call: sample fewer or shorter ones")  # fmt: skip
    labels = np.repeat(
        gen.action_indices([a.strip() for a in args.action.split(",")] if args.action != "all" else "all"), args.num
    )
    outs = (args.out, args.gif, args.mp4, args.png, args.bvh)
    inputs = (args.checkpoint, args.initial_pose)
    plan = plan_samples(gen, labels, *outs, inputs=inputs)  # refused before any work, not after sampling
    init = _initial_pose(args.initial_pose, gen.skeleton, args.initial_frames)
    motion = gen.sample_labels(labels, args.length, args.seed, initial_pose=init, **options)
    for f in write_samples(gen, motion, labels, *outs, plan=plan):
        print(f"wrote {f}")


def cmd_interpolate(args: argparse.Namespace) -> None:
    from motiongen.api import interpolate, load_pretrained, plan_samples, write_samples
    from motiongen.data.motionfile import with_extension

    gen = load_pretrained(args.checkpoint)
    options = model_options([gen], args.model_options, "interpolate")
    labels = gen.action_indices([args.start] * args.steps)
    gen.action_indices([args.end or args.start])
    # PREFIX.npz, .gif, .png: names made from the prefix, so none may replace a file motiongen did not write
    out = [with_extension(args.out, ext, (".npz", ".gif", ".png")) for ext in (".npz", ".gif", ".png")]
    plan = plan_samples(gen, labels, out[0], gif=out[1], png=out[2], inputs=(args.checkpoint,), named=False)
    motion, titles = interpolate(gen, args.start, args.end, args.steps, args.length, args.seed, **options)
    files = write_samples(gen, motion, labels, out[0], gif=out[1], png=out[2], titles=titles, plan=plan)
    for f in files:
        print(f"wrote {f}")


def cmd_demo(args: argparse.Namespace) -> None:
    from motiongen.api import load_pretrained
    from motiongen.demo import make_demo

    options = model_options([load_pretrained(args.checkpoint)], args.model_options, "demo")
    index = make_demo(args.out, args.checkpoint, args.seed, **options)
    print(f"demo written to {index.parent.resolve()}/ (open {index.resolve()})")


def add_parsers(sub) -> None:
    """The subcommands of this group, added to the main parser's."""
    sm = sub.add_parser("sample", help="generate motions from a trained model", epilog=MODEL_OPTIONS_HELP)
    sm.add_argument("--checkpoint", default=DEFAULT_GENERATOR, help="a checkpoint/run folder or a shipped name")
    sm.add_argument("--action", default="all", help="an action name, a comma-separated list, or all")
    sm.add_argument("--num", type=ranged(int, 1, 100_000), default=1, help="motions per action")
    sm.add_argument("--length", type=ranged(int, 1, MAX_FRAMES), default=60, help="frames per motion")
    sm.add_argument("--seed", type=SEED, default=0)
    sm.add_argument("--out", required=True, help="the motion file (.npz) to write")
    sm.add_argument("--gif", help="also a grid animation (.gif)")
    sm.add_argument("--mp4", help="also a grid video (.mp4)")
    sm.add_argument("--png", help="also a filmstrip (.png)")
    sm.add_argument("--bvh", help="also one BVH file per motion in this folder")
    sm.add_argument("--initial-pose", help="start from the first pose(s) of a clip (.npy) or motion file (.npz)")
    sm.add_argument(
        "--initial-frames",
        type=ranged(int, 1, MAX_FRAMES),
        default=1,
        help="with --initial-pose: how many of its first frames",
    )
    sm.set_defaults(func=cmd_sample)

    ip = sub.add_parser("interpolate", help="morph between two noise samples of a class, or across classes",
                        epilog=MODEL_OPTIONS_HELP)  # fmt: skip
    ip.add_argument("--checkpoint", default=DEFAULT_GENERATOR, help="a checkpoint/run folder or a shipped name")
    ip.add_argument("--from", dest="start", required=True, help="action to start from")
    ip.add_argument("--to", dest="end", help="action to end at (omit: two samples of --from)")
    ip.add_argument("--steps", type=ranged(int, 1, MAX_STEPS), default=6, help="motions from start to end")
    ip.add_argument("--length", type=ranged(int, 1, MAX_FRAMES), default=60, help="frames per motion")
    ip.add_argument("--seed", type=SEED, default=0, help="seed of the two noise draws")
    ip.add_argument("--out", required=True, help="prefix: writes PREFIX.npz, PREFIX.gif, PREFIX.png")
    ip.set_defaults(func=cmd_interpolate)

    dm = sub.add_parser("demo", help="one motion per HumanAct12 action from the shipped model, as a web page",
                        epilog=MODEL_OPTIONS_HELP)  # fmt: skip
    dm.add_argument("--out", default="demo", help="the folder to write the page and its files to")
    dm.add_argument("--checkpoint", default=DEFAULT_GENERATOR, help="the generator of the one-motion-per-action part")
    dm.add_argument("--seed", type=SEED, default=0, help="sampling seed")
    dm.set_defaults(func=cmd_demo)
