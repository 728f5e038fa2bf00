"""`motiongen video ...`: the commands of video data (2D poses read off real video)."""

from __future__ import annotations

import argparse
from pathlib import Path

from motiongen import DEFAULT_VIDEO_MODEL
from motiongen.errors import MotionGenError
from motiongen.paths import Outputs


def cmd_video_poses(args: argparse.Namespace) -> None:
    """A video, a folder of frames or an image -> its 2D poses as a motion file (mediapipe15)."""
    import numpy as np

    from motiongen.data import save_motions
    from motiongen.data.poses2d import clip_poses
    from motiongen.data.video import read_frames
    from motiongen.skeleton import builtin_skeleton

    src = Path(args.input)
    if Path(args.out).suffix.lower() != ".npz":
        raise MotionGenError(f"{args.out}: the poses are written as a motion file (.npz)")
    if not args.action.strip():
        raise MotionGenError("--action must not be empty")
    plan = Outputs(inputs=[src])
    plan.file(args.out, "poses file")
    frames, fps = read_frames(src)
    poses, detected = clip_poses(frames, where=str(src))
    h, w = frames.shape[1:3]
    save_motions(args.out, poses[None], [0], [args.action.strip()], builtin_skeleton("mediapipe15"), fps,
                 extra={"detected": detected[None], "frame_size": np.array([h, w])})  # fmt: skip
    missed = np.flatnonzero(~detected)
    print(f"{src}: {len(frames)} frames of {w}x{h}, a person found in {int(detected.sum())} "
          f"({100 * detected.mean():.1f}%)" + (f"; {len(missed)} filled between neighbours (flagged in "
          f"'detected'), first at frame {missed[0]}" if len(missed) else ""))  # fmt: skip
    print(f"wrote {args.out}")


def cmd_video_project(args: argparse.Namespace) -> None:
    """A 3D motion file -> its 2D poses through the stated camera (skeleton/projection.py)."""
    from motiongen.data import load_motions, save_motions
    from motiongen.skeleton import builtin_skeleton
    from motiongen.skeleton.projection import project_to_2d

    if Path(args.out).suffix.lower() != ".npz":
        raise MotionGenError(f"{args.out}: the poses are written as a motion file (.npz)")
    Outputs(inputs=[args.file]).file(args.out, "poses file")
    mf = load_motions(args.file)
    if args.size < 16 or args.size > 4096:
        raise MotionGenError(f"--size must be 16..4096 pixels, not {args.size}")
    import numpy as np

    try:
        poses = np.stack([project_to_2d(m, mf.skeleton, args.size) for m in mf.motion])
    except MotionGenError as e:
        raise MotionGenError(f"{args.file}: {e}") from None
    save_motions(args.out, poses, mf.action, mf.action_names, builtin_skeleton("mediapipe15"), mf.fps, mf.lengths,
                 extra={"frame_size": np.array([args.size, args.size])})  # fmt: skip
    print(f"wrote {args.out}: {len(poses)} motions projected onto {args.size}x{args.size} frames")


def cmd_video(args: argparse.Namespace) -> None:
    """`motiongen video --image P.png --action A --out v.mp4`: the person in the image acting A."""
    import numpy as np

    from motiongen.data import save_motions
    from motiongen.data.motionfile import with_extension
    from motiongen.pipeline import make_video, side_by_side
    from motiongen.render.stick import save_animation
    from motiongen.skeleton import builtin_skeleton

    if args.image is None:
        raise MotionGenError(
            "give --image PERSON.png (and --action, --poses or --motion), or a subcommand: poses, project"
        )
    if args.action is None and args.poses is None and args.motion is None:
        raise MotionGenError("give --action NAME (or --poses FILE, or --motion FILE) to say what the person does")
    for path, what in ((args.out, "--out"), (args.gif, "--gif")):
        if path and Path(path).suffix.lower() not in (".mp4", ".gif"):
            raise MotionGenError(f"{path}: {what} must be a .mp4 or .gif file")
    poses_out = with_extension(args.out, "_poses.npz", (".mp4", ".gif"))
    plan = Outputs(inputs=[args.image, args.poses, args.motion, args.checkpoint, args.motion_checkpoint])
    plan.file(args.out, "video")
    plan.file(args.gif, "GIF")
    plan.file(poses_out, "poses file", named=False)
    v = make_video(args.image, args.action, args.length, args.seed, args.poses, args.motion, args.checkpoint,
                   args.motion_checkpoint, args.mirror_average)  # fmt: skip
    print(f"{args.image}: {v.crop.describe()}; poses from {v.source}")
    frames = side_by_side(v).repeat(4, 1).repeat(4, 2)  # 64x64 is small on a screen: 4x, nearest
    fps = 25.0
    for path in (args.out, args.gif):
        if path:
            print(f"wrote {save_animation(list(frames), path, fps)}")
    save_motions(poses_out, v.poses[None], [0], [args.action or "unknown"], builtin_skeleton("mediapipe15"), fps,
                 extra={"frame_size": np.array(v.frames.shape[1:3])})  # fmt: skip
    plan.done()
    print(f"wrote {poses_out} (the driving poses, pixels of the {v.frames.shape[2]}x{v.frames.shape[1]} frame)")


def cmd_video_evaluate(args: argparse.Namespace) -> None:
    """The video model on the held-out persons, in the paper's style (`metrics/video.py`)."""
    import json

    from motiongen.cli.common import data_path
    from motiongen.data.motionfile import with_extension
    from motiongen.data.video import load_video_dataset
    from motiongen.metrics.video import evaluate_video, format_video_table
    from motiongen.models.registry import load_checkpoint

    if not 1 <= args.frames <= 1000:
        raise MotionGenError(f"--frames must be 1..1000, not {args.frames}")
    plan = Outputs(inputs=[args.checkpoint, args.data, args.action_net, args.identity_net])
    outs = [with_extension(args.out, ext, (".json", ".md")) for ext in (".json", ".md")] if args.out else []
    for path, what in zip(outs, ("results file", "results table")):
        plan.file(path, what, named=False)
    model, meta = load_checkpoint(args.checkpoint)
    if not hasattr(model, "render"):
        raise MotionGenError(f"{args.checkpoint}: a {type(model).__name__}, not a video model")
    nets = {}
    for name, path in (("action", args.action_net), ("identity", args.identity_net)):
        nets[name] = load_checkpoint(path) if path else (None, {})
    persons = nets["identity"][1].get("data", {}).get("persons")
    ds = load_video_dataset(data_path(args.data, "weizmann")).with_poses(progress=False)
    res = evaluate_video(model.eval(), ds.split("test"), ds.split("train"), nets["action"][0], nets["identity"][0],
                         persons, start=10, frames=args.frames, read_poses=not args.no_poses,
                         mirror_average=args.mirror_average)  # fmt: skip
    table = format_video_table(res["rows"])
    print(f"{args.checkpoint} on {len(res['clips'])} held-out clips (reference: the 10th frame, {args.frames} frames "
          "made from the real poses; mean ± 95% interval over clips)\n" + table)  # fmt: skip
    if outs:
        info = {"checkpoint": str(args.checkpoint), "step": meta.get("step"), "clips": res["clips"],
                "frames": args.frames, "action_net": args.action_net, "identity_net": args.identity_net}  # fmt: skip
        record = {
            **info,
            "rows": res["rows"],
            "paired_against_copy": res["paired_against_copy"],
            "per_clip": res["per_clip"],
        }
        outs[0].write_text(json.dumps(record, indent=1))
        outs[1].write_text(table + "\n")
        plan.done()
        print(f"wrote {outs[0]} and {outs[1]}")


def add_parsers(sub) -> None:
    vp0 = sub.add_parser("video", help="a video of the person in one image acting an action; video data and 2D poses")
    vp0.add_argument("--image", help="the person: an image of any size and background")
    vp0.add_argument("--action", help="what they do (an action of the motion checkpoint: bend, jack, wave1, wave2)")
    vp0.add_argument("--length", type=int, default=None, help="frames (default: 60, or the whole --poses/--motion)")
    vp0.add_argument("--seed", type=int, default=0)
    vp0.add_argument("--poses", help="drive it with these 2D poses (a motion file on mediapipe15)")
    vp0.add_argument("--motion", help="drive it with this 3D motion file, projected onto the 2D joints")
    vp0.add_argument("--out", default="video.mp4", help="the side-by-side video (pose | generated), .mp4 or .gif")
    vp0.add_argument("--gif", help="also a GIF of it")
    vp0.add_argument("--checkpoint", default=DEFAULT_VIDEO_MODEL, help="the video model")
    vp0.add_argument("--motion-checkpoint", default="gpdm_weizmann", help="the 2D motion model (for --action)")
    vp0.add_argument("--mirror-average", action="store_true",
                     help="also make each frame mirrored and average the two: better images, half the speed")  # fmt: skip
    vp0.set_defaults(func=cmd_video)
    vid = vp0.add_subparsers(dest="video_command", required=False)
    vp = vid.add_parser("poses", help="read the 2D poses (MediaPipe, offline) of a video, frames folder or image")
    vp.add_argument("input", help="a video (.mp4, .avi, ...), a folder of frames, an image or a Weizmann strip")
    vp.add_argument("--out", required=True, help="the motion file (.npz) of the poses (skeleton mediapipe15, pixels)")
    vp.add_argument("--action", default="unknown", help="the action label to record in the file")
    vp.set_defaults(func=cmd_video_poses)
    pj = vid.add_parser("project", help="project a 3D motion file onto the 2D joints (a front camera, stated in docs)")
    pj.add_argument("file", help="a 3D motion file (.npz: smpl24 or cmu20)")
    pj.add_argument("--out", required=True, help="the 2D motion file (.npz, skeleton mediapipe15)")
    pj.add_argument("--size", type=int, default=64, help="the square frame's side in pixels")
    pj.set_defaults(func=cmd_video_project)
    ve = vid.add_parser(
        "evaluate", help="the video model on the held-out persons (DrNet's setup, the paper's measures)"
    )
    ve.add_argument("--checkpoint", default=DEFAULT_VIDEO_MODEL, help="the video model")
    ve.add_argument("--data", help="the Weizmann folder (default: MOTIONGEN_DATA/weizmann)")
    ve.add_argument("--frames", type=int, default=30, help="frames made after the reference (the 10th)")
    ve.add_argument("--action-net", default="videoaction_weizmann", help="the video action classifier ('' for none)")
    ve.add_argument("--identity-net", default="posenet_weizmann_all", help="a posenet over every person ('' for none)")
    ve.add_argument("--no-poses", action="store_true", help="skip MediaPipe's pose error (the slowest part)")
    ve.add_argument("--mirror-average", action="store_true", help="the model's frames made with test-time mirroring")
    ve.add_argument("--out", help="OUT.json and OUT.md: the table and the per-clip values")
    ve.set_defaults(func=cmd_video_evaluate)
