"""The `motiongen` command line: subcommands that parse arguments and call library functions."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from motiongen.cli.common import MAX_BYTES, MAX_FRAMES, SEED, ArgParser, ranged
from motiongen.errors import MotionGenError
from motiongen.paths import Outputs, safe_name


# ---- data ----------------------------------------------------------------------------------------
def cmd_data_info(args: argparse.Namespace) -> None:
    from motiongen.data import detect_format, load_dataset

    if args.format == "video" or (args.format == "auto" and detect_format(args.path) == "video_poses"):
        return _video_info(args)
    ds = load_dataset(args.path, args.format, skip_bad=args.skip_bad)
    s = ds.summary()
    if _print_json(args, s):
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


def _print_json(args: argparse.Namespace, summary: dict) -> bool:
    """`data info --json`: the summary as JSON (True: printed, nothing more to say)."""
    if args.json:
        print(json.dumps(summary, indent=1))
    return args.json


def _video_info(args: argparse.Namespace) -> None:
    from motiongen.data.video import WEIZMANN_TEST_PERSONS, load_video_dataset

    ds = load_video_dataset(args.path, skip_bad=args.skip_bad)
    if args.poses:
        ds.with_poses()
    s = ds.summary()
    if _print_json(args, s):
        return
    print(f"{s['source']}  (video)")
    print(f"  clips: {s['clips']:,}   frames: {s['frames']:,}   fps: {s['fps']:g}   frame size: {s['frame_size']}")
    print(f"  clip length: {s['length_min']}..{s['length_max']} frames")
    print(f"  classes ({len(s['classes'])}): " + ", ".join(f"{n} {c}" for n, c in s["classes"].items()))
    test = [p for p in s["persons"] if p in WEIZMANN_TEST_PERSONS]
    print(f"  persons ({len(s['persons'])}): " + ", ".join(f"{p} {c}" for p, c in s["persons"].items())
          + (f"   (held out of training: {', '.join(test)})" if test else ""))  # fmt: skip
    if "pose_detection_rate" in s:
        per = ", ".join(f"{n} {100 * r:.1f}%" for n, r in s["pose_detection_rate_per_class"].items())
        print(f"  2D poses (mediapipe15): a plausible pose in {100 * s['pose_detection_rate']:.1f}% of frames ({per})")
        for why in s["skipped"]:
            print(f"  left out: {why}")


def cmd_data_convert(args: argparse.Namespace) -> None:
    """BVH -> npz, npz -> BVH (one file per motion), or any dataset folder -> npz."""
    import numpy as np

    from motiongen.data import load_dataset, load_motions, save_motions
    from motiongen.data.bvh import write_bvh
    from motiongen.data.transforms import crop_or_pad

    src, out = Path(args.input), Path(args.out)
    if args.length < 0:
        raise MotionGenError(f"--length must be 0 (the longest clip) or a number of frames, not {args.length}")
    if out.suffix.lower() == ".bvh" and src.suffix.lower() == ".bvh":
        raise MotionGenError(f"{out}: BVH -> BVH is not a conversion; write a .npz (data convert {src} --out X.npz)")
    if out.suffix.lower() == ".bvh" or (src.suffix.lower() == ".npz" and out.suffix == ""):
        mf = load_motions(src)
        if len(mf) == 0:
            raise MotionGenError(f"{src}: holds no motions; nothing to convert")
        plan = Outputs(inputs=[src])
        if len(mf) == 1 and out.suffix.lower() == ".bvh":
            targets, labels = [plan.file(out, "BVH file")], None
        else:  # one file per motion, named by its index and action (never a path from the file)
            folder = plan.folder(out.with_suffix("") if out.suffix else out, "BVH folder")
            names = [f"{i:04d}_{safe_name(mf.action_names[a], 'action')}.bvh" for i, a in enumerate(mf.action)]
            targets = [plan.in_folder(folder, n) for n in names]
            labels = plan.in_folder(folder, "labels.csv")
        for i, t in enumerate(targets):
            write_bvh(t, mf.motion[i, : mf.lengths[i]], mf.skeleton, mf.fps)
        if labels is not None:  # the labels, so the folder reads back as a dataset
            import csv

            from motiongen.data.motionfile import atomic_write

            def write_labels(tmp: str) -> None:
                with open(tmp, "w", newline="") as fh:
                    w = csv.writer(fh, lineterminator="\n")
                    w.writerows(
                        [("file", "action"), *((t.name, mf.action_names[a]) for t, a in zip(targets, mf.action))]
                    )

            atomic_write(labels, write_labels)
        plan.done()
        print(f"wrote {len(targets)} BVH file(s) to {targets[0].parent if labels is not None else targets[0]}")
        return
    if out.suffix.lower() != ".npz":
        raise MotionGenError(f"{out}: output must be .npz, .bvh, or a folder for BVH files")
    Outputs(inputs=[src]).file(out, "motion file")
    ds = load_dataset(src, args.format, skip_bad=args.skip_bad)
    T = args.length or max(ds.lengths)
    need = len(ds) * T * ds.skeleton.num_joints * 3 * 4
    if need > MAX_BYTES:
        raise MotionGenError(f"{len(ds):,} clips of {T:,} frames need {need / 2**30:.1f} GiB; at most "
                             f"{MAX_BYTES / 2**30:.0f} GiB per file: give a smaller --length")  # fmt: skip
    rng = np.random.default_rng(args.seed)
    motion = np.stack([crop_or_pad(c, T, rng) for c in ds.clips])
    lengths = np.minimum(ds.lengths, T)
    save_motions(out, motion, ds.actions, ds.action_names, ds.skeleton, ds.fps, lengths)
    print(f"wrote {len(ds)} motions of {T} frames to {out}" + (f" (skipped {len(ds.skipped)})" if ds.skipped else ""))


# ---- render --------------------------------------------------------------------------------------
def cmd_render(args: argparse.Namespace) -> None:
    from motiongen.data import load_motions
    from motiongen.render import render_file

    Outputs(inputs=[args.file]).file(args.out, "rendering")
    mf = load_motions(args.file)
    index = list(range(len(mf)))[: args.max] if args.index is None else args.index
    if not index:
        raise MotionGenError(f"{args.file}: holds no motions to draw")
    for i in index:
        if not 0 <= i < len(mf):
            raise MotionGenError(f"{args.file}: no motion {i} (the file has {len(mf)})")
    motions = [mf.motion[i, : mf.lengths[i]] for i in index]
    titles = [mf.action_names[mf.action[i]] for i in index]
    if args.index is None and len(mf) > args.max:
        print(f"drawing the first {args.max} of the file's {len(mf)} motions (--max N or --index I J ... for others)")
    out = render_file(motions, mf.skeleton, args.out, args.fps or mf.fps, titles, every=args.every, cols=args.cols)
    print(f"wrote {out}")


def cmd_view(args: argparse.Namespace) -> None:
    import tempfile

    from motiongen.render.viewer import serve, write_viewer

    if len(args.files) > 2:
        raise MotionGenError("view compares at most two files side by side")
    out, temporary = args.out, None
    if out is None:
        if args.serve:  # a page only for this session: its folder goes when the server stops
            temporary = Path(tempfile.mkdtemp(prefix="motiongen-view-"))
            out = temporary / "index.html"
        else:
            out = Path(args.files[0]).stem + ".html"
    try:
        Outputs(inputs=args.files).file(out, "page", named=args.out is not None)
        page = write_viewer(args.files, out)
        if temporary is None:
            print(f"wrote {page} (open it in a browser; it works offline)")
        if args.serve:
            serve(page, args.port)
    finally:
        if temporary is not None:
            import shutil

            shutil.rmtree(temporary, ignore_errors=True)


def cmd_gpdm_plot(args: argparse.Namespace) -> None:
    from motiongen.models.gpdm import GPDM
    from motiongen.models.registry import load_checkpoint
    from motiongen.render.latents import plot_latent_trajectories

    if Path(args.out).suffix.lower() != ".png":
        raise MotionGenError(f"{args.out}: the plot is a PNG image; give a .png file name")
    Outputs(inputs=[args.checkpoint]).file(args.out, "plot")
    model, meta = load_checkpoint(args.checkpoint)
    if not isinstance(model, GPDM):
        raise MotionGenError(f"{args.checkpoint}: a {meta['run']['model']['name']!r} model, not a gpdm")
    names = meta["data"]["action_names"]
    paths = {names[c]: model.latent_trajectories(c) for c in range(len(names)) if model.classes[c].fitted}
    out = plot_latent_trajectories(paths, args.out, f"GPDM latent trajectories: {args.checkpoint}")
    print(f"wrote {out}")


# ---- training ------------------------------------------------------------------------------------
def cmd_train(args: argparse.Namespace) -> None:
    from motiongen.training.recipe import recipe_root
    from motiongen.training.run import resolve_phases, train, train_phases

    phases = resolve_phases(args.config, args.overrides, args.resume)
    if args.resume and len(phases) == 1 and recipe_root(phases) is None:  # a one-run folder: continue it
        cfg = phases[0].config
        result = train(cfg, resume=args.resume)
    else:
        result = train_phases(phases, args.config or args.resume, until=args.until)
        cfg = phases[-1].config if args.until is None else next(p.config for p in phases if p.name == args.until)
    if result is None:
        print(f"nothing to train: every phase is done; checkpoint in {cfg.train.out_dir}")
    elif getattr(result, "rank", 0) == 0:
        what = f"to step {result.step}" if hasattr(result, "step") else "(fitted)"
        print(f"trained {cfg.model.name} {what}; checkpoint in {cfg.train.out_dir}")


# ---- parser --------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    from motiongen import __version__

    p = ArgParser(prog="motiongen", description="Action-conditioned 3D human motion generation.")
    p.add_argument("--version", action="version", version=f"motiongen {__version__}")
    p.add_argument("--debug", action="store_true", help="show the full traceback of an internal error")
    sub = p.add_subparsers(dest="command", required=True)

    data = sub.add_parser("data", help="inspect and convert motion data").add_subparsers(
        dest="data_command", required=True
    )
    info = data.add_parser("info", help="clips, frames, classes, lengths, fps and skeleton of a dataset")
    info.add_argument("path", help="dataset folder (HumanAct12, CMU, motion folder, BVH) or .npz/.bvh file")
    info.add_argument("--format", default="auto", help="auto|humanact12|cmu|folder|bvh|npz|video|video_poses")
    info.add_argument("--skip-bad", action="store_true", help="skip unreadable clips and count them")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.add_argument("--poses", action="store_true", help="a video dataset: also read its 2D poses (cached)")
    info.set_defaults(func=cmd_data_info)

    conv = data.add_parser("convert", help="BVH/dataset -> npz, npz -> BVH")
    conv.add_argument("input", help="a .bvh file, a dataset folder, or a .npz motion file")
    conv.add_argument("--out", required=True, help="X.npz, X.bvh (one motion), or a folder for one BVH per motion")
    conv.add_argument("--format", default="auto", help="input dataset format (auto-detected)")
    conv.add_argument(
        "--length",
        type=ranged(int, 0, MAX_FRAMES),
        default=0,
        help="crop/pad every clip to this many frames (npz output)",
    )
    conv.add_argument("--seed", type=SEED, default=0, help="seed of the random crop windows")
    conv.add_argument("--skip-bad", action="store_true", help="skip unreadable clips and count them")
    conv.set_defaults(func=cmd_data_convert)

    rend = sub.add_parser("render", help="stick-figure GIF/MP4 grid or PNG filmstrip of a motion file")
    rend.add_argument("file", help="a .npz motion file")
    rend.add_argument("--out", required=True, help="X.gif, X.mp4 (animated grid) or X.png (filmstrip)")
    rend.add_argument("--index", type=ranged(int, 0), nargs="*", help="which motions (default: the first --max)")
    rend.add_argument("--max", type=ranged(int, 1, 1000), default=8, help="at most this many motions")
    rend.add_argument("--every", type=ranged(int, 1, MAX_FRAMES), default=10, help="filmstrip: every k-th frame")
    rend.add_argument("--cols", type=ranged(int, 1, 64), default=None, help="grid columns")
    rend.add_argument(
        "--fps", type=ranged(float, 0.1, 1000.0), default=None, help="playback rate (default: the file's)"
    )
    rend.set_defaults(func=cmd_render)

    vw = sub.add_parser("view", help="an interactive 3D viewer of motion files (.npz, .bvh) in the browser")
    vw.add_argument("files", nargs="+", help="one motion file, or two to compare side by side (same action, same time)")
    vw.add_argument("--out", help="the page to write (default: FIRST.html here; a temporary folder with --serve)")
    vw.add_argument("--serve", action="store_true", help="also serve the page on 127.0.0.1 and print its address")
    vw.add_argument("--port", type=ranged(int, 0, 65535), default=0, help="with --serve: the port (0: any free one)")
    vw.set_defaults(func=cmd_view)

    gp = sub.add_parser("gpdm", help="Gaussian Process Dynamical Model tools").add_subparsers(
        dest="gpdm_command", required=True
    )
    gpp = gp.add_parser("plot", help="a GPDM's fitted latent trajectories, one 3-D panel per class (PNG)")
    gpp.add_argument("checkpoint", help="a gpdm checkpoint folder or shipped name (gpdm_humanact12, gpdm_cmu)")
    gpp.add_argument("--out", default="gpdm_latents.png", help="the PNG to write")
    gpp.set_defaults(func=cmd_gpdm_plot)

    tr = sub.add_parser(
        "train", help="train a model from a recipe (configs/*.yaml: one or more phases); works under torchrun"
    )
    tr.add_argument("--config", help="a recipe or config (YAML; see configs/); a rerun skips its finished phases")
    tr.add_argument("--resume", help="the folder of a killed run (or recipe run) to continue")
    tr.add_argument("--until", help="stop after this phase of the recipe")
    tr.add_argument("overrides", nargs="*", help="section.key=value, e.g. train.steps=100 model.decoder=gcn")
    tr.set_defaults(func=cmd_train)

    from motiongen.cli import evaluate, generate, video

    for group in (evaluate, generate, video):
        group.add_parsers(sub)
    _show_defaults(p)
    return p


class _DefaultsFormatter(argparse.HelpFormatter):
    """Shows an option's default where it has one worth saying (not None or False)."""

    def _get_help_string(self, action):
        h = action.help or ""
        if action.default not in (None, False, argparse.SUPPRESS) and "%(default)" not in h and action.option_strings:
            h += " (default: %(default)s)"
        return h


def _show_defaults(parser: argparse.ArgumentParser) -> None:
    """Every subcommand's --help shows each option's default."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                sub.formatter_class = _DefaultsFormatter
                _show_defaults(sub)


def _terminate(signum, frame):
    raise KeyboardInterrupt  # SIGTERM ends like Ctrl-C: atomic writes remove their temporary files


def free_cores() -> int:
    """Cores this process may use that other work is not using now (the 1-minute load average).

    PyTorch's threads fight for a busy core: on 2 cores with another job running, 2 threads make
    an evaluation 10-30x slower than 1 does."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    try:
        busy = os.getloadavg()[0]
    except OSError:
        busy = 0.0
    return max(1, min(cores, int(cores - busy + 0.5)))


def _pick_threads() -> None:
    """PyTorch's thread count, before torch is imported: $MOTIONGEN_THREADS, else $OMP_NUM_THREADS, else the
    free cores (training sets its own from `train.threads`)."""
    if "torch" in sys.modules:  # the API or a test imported it already: its setting stands
        return
    want = os.environ.get("MOTIONGEN_THREADS")
    if want is not None:
        if not want.isdigit() or int(want) < 1:
            raise MotionGenError(f"MOTIONGEN_THREADS={want!r}: give a whole number of threads >= 1")
        os.environ["OMP_NUM_THREADS"] = want
    os.environ.setdefault("OMP_NUM_THREADS", str(free_cores()))


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    parser = build_parser()
    args = None
    try:
        _pick_threads()
        args, extra = parser.parse_known_args(argv)
        if extra and args.command not in ("sample", "evaluate", "interpolate", "demo"):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        args.model_options = extra
        args.func(args)
    except MotionGenError as e:
        print(f"motiongen: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("motiongen: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head`: not an error
        return 0
    except OSError as e:  # a path we could not read or write: say which, in one line
        where = f"{e.filename}: " if e.filename else ""
        print(f"motiongen: error: {where}{e.strerror or e}", file=sys.stderr)
        return 1
    except Exception as e:  # the last line of defence: a bug of ours, said in one line (tests fail on it)
        if args is not None and args.debug:
            raise
        what = str(e).splitlines()[0][:200] if str(e) else ""
        print(f"motiongen: internal error: {type(e).__name__}: {what} (run with --debug for the traceback)",
              file=sys.stderr)  # fmt: skip
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
