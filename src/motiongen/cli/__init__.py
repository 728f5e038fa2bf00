"""The `motiongen` command line: subcommands that parse arguments and call library functions."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from motiongen.errors import MotionGenError
from motiongen.paths import Outputs, safe_name


def _data_path(arg: str | None, hint: str | None = None) -> str:
    """--data, or MOTIONGEN_DATA: the folder holding the datasets (humanact12/, cmu_a2m/), from
    which `hint` (a checkpoint's training set) picks one, or a dataset folder itself."""
    if arg:
        return arg
    root = os.environ.get("MOTIONGEN_DATA")
    if not root:
        raise MotionGenError("no dataset given: pass --data PATH or set MOTIONGEN_DATA")
    from motiongen.data import detect_format

    try:
        detect_format(root)
        return root  # MOTIONGEN_DATA is itself a dataset
    except MotionGenError:
        pass
    subs = sorted(d.name for d in Path(root).iterdir() if d.is_dir()) if Path(root).is_dir() else []
    if hint and hint in subs:
        return str(Path(root) / hint)
    if len(subs) == 1:
        return str(Path(root) / subs[0])
    raise MotionGenError(f"MOTIONGEN_DATA={root} holds {', '.join(subs) or 'no datasets'}: pass --data {root}/NAME")


class _Parser(argparse.ArgumentParser):
    """Every parser of the CLI: a usage mistake is one line (exit code 1, like every other
    mistake), not a usage block."""

    def error(self, message: str):
        raise MotionGenError(f"{message} (see {self.prog} --help)")


def ranged(kind: type, lo=None, hi=None):
    """An argparse type: a number of `kind` within [lo, hi], checked where the option is declared."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if kind is int else 'a number'}") from None
        if value != value or (lo is not None and value < lo) or (hi is not None and value > hi):
            span = f"{lo}..{hi}" if hi is not None else f"at least {lo}"
            raise argparse.ArgumentTypeError(f"{text} is outside {span}")
        return value

    parse.__name__ = kind.__name__
    return parse


SEED = ranged(int, 0, 2**32 - 1)


def _fmt(value) -> str:
    """A sampling option's value for a row name: numbers as %g, anything else as written."""
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def _positive(name: str, value, minimum=1) -> None:
    if value is not None and not value >= minimum:
        raise MotionGenError(f"{name} must be at least {minimum}, not {value}")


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


# ---- evaluation ----------------------------------------------------------------------------------
def cmd_evaluator_train(args: argparse.Namespace) -> None:
    from motiongen.data import detect_format, load_dataset
    from motiongen.metrics.evaluator import dataset_protocol
    from motiongen.training.run import resolve_config, train

    data = _data_path(args.data, "humanact12")
    ds = load_dataset(data)
    proto = dataset_protocol(ds.skeleton.name)
    length, scale = proto.length, proto.scale
    base = Path(__file__).resolve().parent.parent / "configs" / "evaluator.yaml"
    overrides = [f"data.path={data}", f"data.format={detect_format(data)}", f"data.length={length}",
                 f"data.scale={scale}", f"train.out_dir={args.out}", *args.overrides]  # fmt: skip
    cfg = resolve_config(str(base), overrides, None)
    train(cfg, dataset=ds)
    print(f"evaluator checkpoint in {Path(args.out) / 'checkpoint'}")


def _load_eval_data(args: argparse.Namespace, hint: str | None = None):
    from motiongen.data import load_dataset
    from motiongen.metrics.protocol import evaluator_for

    ds = load_dataset(_data_path(args.data, hint))
    ev = evaluator_for(ds, args.evaluator)
    # FID needs a full-rank covariance of the real features, multimodality two clips of a class
    need = ev.net.linear1.out_features + 1
    if len(ds.clips) < need:
        raise MotionGenError(f"{ds.source}: {len(ds.clips)} clips cannot be the real set: FID in the evaluator's "
                             f"{need - 1} features needs at least {need}")  # fmt: skip
    return ds, ev


def _row_names(paths: list[str]) -> list[str]:
    """A table row name per samples file or checkpoint: its stem (a run's name for runs/X/checkpoint),
    or the path as given where two would share a name."""

    def short(p: str) -> str:
        path = Path(p)
        if path.name == "checkpoint":
            return path.parent.name
        return path.stem if path.suffix == ".npz" else path.name

    stems = [short(p) for p in paths]
    return [s if stems.count(s) == 1 else p for s, p in zip(stems, paths)]


def cmd_evaluate(args: argparse.Namespace) -> None:
    from motiongen.api import load_pretrained
    from motiongen.data import load_motions
    from motiongen.data.motionfile import with_extension
    from motiongen.metrics.protocol import ModelSource, check_file_source, evaluate, format_markdown, write_results

    if args.reps < 1:
        raise MotionGenError(f"--reps must be at least 1, not {args.reps}")
    if args.out:  # OUT.json, OUT.md (and OUT.png with --windows): names made from the prefix
        plan = Outputs(inputs=[*(args.samples or []), *(args.checkpoint or []), args.data, args.evaluator])
        for ext, what in ((".json", "results file"), (".md", "results table"), (".png", "plot")):
            plan.file(with_extension(args.out, ext, (".json", ".md", ".png")), what, named=False)
        args.out_plan = plan
    samples, checkpoints = args.samples or [], args.checkpoint or []
    names = _row_names([*samples, *checkpoints])
    gens = [load_pretrained(c) for c in checkpoints]
    given = _model_options(gens, args.model_options, "evaluate")
    # each model's options, checked before any data is loaded (a bad value costs no waiting)
    resolved = [g.model.resolve_options({k: v for k, v in given.items() if k in g.model.option_names()}) for g in gens]
    hint = gens[0].meta["data"].get("source") if gens else None
    ds, ev = _load_eval_data(args, hint)
    sources = []
    for f, name in zip(samples, names[: len(samples)]):
        sources.append(check_file_source(ds, load_motions(f, skeleton=ds.skeleton), name, f))
    row_options = {}
    for c, name, gen, opts in zip(checkpoints, names[len(samples) :], gens, resolved):
        if gen.action_names != ds.action_names or gen.skeleton.num_joints != ds.skeleton.num_joints:
            raise MotionGenError(f"{c}: the model was trained on other classes or joints than {ds.source}")

        def draw(labels, length, seed, g=gen, opts=opts):
            return g.sample_labels(labels, length, seed, **opts)

        # a row is named by the options at which it samples, where they differ from the config's defaults
        plain = type(gen.model.config)()
        changed = {k: v for k, v in opts.items() if v != getattr(plain, k)}
        row = name + (" (" + ", ".join(f"{k} {_fmt(v)}" for k, v in changed.items()) + ")" if changed else "")
        row_options[row] = opts
        sources.append(ModelSource(row, draw))
    if args.windows is not None:
        _evaluate_windows(args, ds, ev, sources, given, row_options)
        return
    rows = evaluate(ds, ev, sources, args.reps, args.seed, with_mmd=not args.no_mmd, progress=not args.quiet)
    title = f"{Path(ds.source).name}, evaluator {Path(ev.source).name}, {args.reps} replications"
    print(format_markdown(rows, title))
    if args.out:
        info = {"title": title, "data": ds.source, "evaluator": ev.source, "reps": args.reps, "seed": args.seed,
                "action_names": list(ds.action_names)}  # fmt: skip
        for opt in sorted({k for o in row_options.values() for k in o} | set(given)):
            # per option: the value given on the command line, and each model row's ("temperature", "temperatures")
            info[opt] = given.get(opt)
            info[opt + "s"] = {r: o[opt] for r, o in row_options.items() if opt in o}
        js, md = write_results(rows, args.out, info)
        args.out_plan.done()
        print(f"wrote {js} and {md}")


def _evaluate_windows(args, ds, ev, sources, given, row_options) -> None:
    """`evaluate --windows W --length T`: consecutive W-frame windows of T-frame samples."""
    import numpy as np

    from motiongen.metrics.windows import evaluate_windows, format_windows, write_windows

    window = args.windows or ev.length
    length = args.length or 4 * window
    draws = []
    for src in sources:
        if hasattr(src, "sample"):  # a model, sampled afresh at the long length
            draws.append((src.name, src.sample))
        else:  # a samples file: its motions must be long enough
            if src.mf.motion.shape[1] < length or src.mf.lengths.min() < length:
                raise MotionGenError(f"{src.name}: --windows needs motions of at least {length} frames in the file")

            def draw(labels, n, seed, mf=src.mf):
                rng = np.random.default_rng(seed)
                pick = [rng.choice(np.flatnonzero(mf.action == c)) for c in labels]
                return mf.motion[pick, :n]

            draws.append((src.name, draw))
    res = evaluate_windows(ds, ev, draws, length, window, args.reps, args.seed, not args.no_mmd, not args.quiet)
    title = (f"{Path(ds.source).name}, evaluator {Path(ev.source).name}, {length}-frame samples in "
             f"{window}-frame windows, {args.reps} replications")  # fmt: skip
    print(format_windows(res, title))
    if args.out:
        info = {"title": title, "data": ds.source, "evaluator": ev.source, "reps": args.reps, "seed": args.seed,
                "options": given, "row_options": row_options, "action_names": list(ds.action_names)}  # fmt: skip
        for f in write_windows(res, args.out, info):
            print(f"wrote {f}")
        args.out_plan.done()


def _load_results(path: str) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise MotionGenError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise MotionGenError(f"{path}: not a results file of `motiongen evaluate --out` ({e})") from None
    if not isinstance(data, dict) or not isinstance(data.get("rows"), (list, dict)) or not data["rows"]:
        raise MotionGenError(f"{path}: not a results file of `motiongen evaluate --out` (no rows)")
    return data


def _pick_row(data: dict, name: str | None, path: str, window: int | None = None) -> dict:
    rows = data["rows"]
    if isinstance(rows, dict):  # `evaluate --windows`: source name -> one row per window
        wrows = rows[list(rows)[-1]] if name is None else rows.get(name)
        if wrows is None:
            raise MotionGenError(f"{path}: no source {name!r} (sources: {', '.join(map(repr, rows))})")
        if not isinstance(wrows, list):
            raise MotionGenError(f"{path}: source {name!r} holds no list of windows")
        if not 0 <= window < len(wrows):
            raise MotionGenError(f"{path}: no window {window} (it has {len(wrows)})")
        rows, name = [wrows[window]], None
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise MotionGenError(f"{path}: not a results file of `motiongen evaluate --out` (rows are not tables)")
    row = rows[-1] if name is None else next((r for r in rows if r.get("name") == name), None)  # default: the model
    if row is None:
        raise MotionGenError(f"{path}: no row {name!r} (rows: {', '.join(repr(r.get('name')) for r in rows)})")
    reps = row.get("replications")
    if not isinstance(reps, dict) or not reps:
        raise MotionGenError(f"{path}: row {row.get('name')!r} has no per-replication values")
    for metric, values in reps.items():  # each metric: a list of finite numbers, one per replication
        ok = isinstance(values, list) and values and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values)
        if not ok:
            raise MotionGenError(f"{path}: row {row.get('name')!r}: {metric} is not a list of finite numbers "
                                 "(one per replication)")  # fmt: skip
    return row


def cmd_compare(args: argparse.Namespace) -> None:
    from motiongen.metrics.protocol import format_paired, paired_differences

    base, other = _load_results(args.base), _load_results(args.other)
    windowed = isinstance(base["rows"], dict)
    if windowed != isinstance(other["rows"], dict):
        raise MotionGenError(f"{args.other}: one file is from `evaluate --windows` and the other is not")
    for key in ("data", "evaluator", "reps", "seed") + (("window", "length") if windowed else ()):
        a, b = base.get(key), other.get(key)
        if key in ("data", "evaluator") and a and b:
            a, b = Path(a).name, Path(b).name  # the same folder, wherever each run kept it
        if a != b:
            raise MotionGenError(
                f"{args.other}: {key} {b!r} differs from {args.base}'s {a!r}; the rows do not share replications"
            )
    if not windowed:
        windows = [None]
    elif args.window is None:
        windows = list(range(len(next(iter(base["rows"].values())))))
    else:
        windows = [args.window]
    for w in windows:
        rb, ro = _pick_row(base, args.base_row, args.base, w), _pick_row(other, args.row, args.other, w)
        diffs = paired_differences(rb["replications"], ro["replications"])
        if not diffs:
            raise MotionGenError(f"{args.other}: no metric in common with {args.base}")
        at = "" if w is None else f", frames {w * base['window']}-{(w + 1) * base['window']}"
        print(f"{ro['name']} minus {rb['name']}{at}, paired over {base.get('reps')} replications "
              "(*: 95% interval excludes 0)\n")  # fmt: skip
        print(format_paired(diffs, rb["name"], ro["name"]))


# ---- generation ----------------------------------------------------------------------------------
def _initial_pose(path: str | None, skeleton, frames: int = 1):
    """The first `frames` poses (K, J, 3) of a clip (.npy) or motion file (.npz, its first motion),
    root-offset by the first frame's root; None without a path."""
    if not path:
        return None
    import numpy as np

    from motiongen.data import load_motions, load_npy_clip

    _positive("--initial-frames", frames)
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
    options = _model_options([gen], args.model_options, "sample")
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
    options = _model_options([gen], args.model_options, "interpolate")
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

    options = _model_options([load_pretrained(args.checkpoint)], args.model_options, "demo")
    index = make_demo(args.out, args.checkpoint, args.seed, **options)
    print(f"demo written to {index.parent.resolve()}/ (open {index.resolve()})")


MAX_FRAMES = 100_000  # frames per sampled motion (83 min at 20 fps)
MAX_STEPS = 1_000  # motions of one interpolation
MAX_BYTES = 4 * 2**30  # the sampled array's size


# ---- model options -------------------------------------------------------------------------------
class _OptionParser(argparse.ArgumentParser):
    def error(self, message: str):
        raise MotionGenError(message)


def _model_options(gens: list, argv: list[str], command: str) -> dict:
    """`--NAME VALUE` sampling options the loaded models declare (`sample_options`), as a dict of
    those given; the CLI knows none of them itself."""
    declared = {}
    for g in gens:
        for o in g.model.sample_options:
            declared.setdefault(o.name, o)
    parser = _OptionParser(prog=f"motiongen {command}", add_help=False)
    for o in declared.values():
        parser.add_argument(f"--{o.name.replace('_', '-')}", dest=o.name, type=o.type, help=o.help)
    ns, rest = parser.parse_known_args(argv)
    if rest:
        have = ", ".join(f"--{n.replace('_', '-')}" for n in declared) or "none"
        raise MotionGenError(f"unrecognized arguments: {' '.join(rest)} (the model's sampling options: {have})")
    return {k: v for k, v in vars(ns).items() if v is not None}


MODEL_OPTIONS_HELP = (
    "Any other --NAME VALUE is a sampling option of the model, declared by it "
    "(a2m: --temperature T, the scale of its latent noise; default: the model's own, from its config.json)."
)


# ---- parser --------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    from motiongen import __version__

    p = _Parser(prog="motiongen", description="Action-conditioned 3D human motion generation.")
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

    evp = sub.add_parser("evaluator", help="the protocol's action-recognition evaluator")
    evs = evp.add_subparsers(dest="evaluator_command", required=True)
    evt = evs.add_parser("train", help="train an evaluator on a dataset's real clips")
    evt.add_argument("--data", help="dataset folder (default: $MOTIONGEN_DATA)")
    evt.add_argument("--out", default="runs/evaluator", help="run folder (the checkpoint goes in OUT/checkpoint)")
    evt.add_argument("overrides", nargs="*", help="section.key=value, e.g. train.steps=500")
    evt.set_defaults(func=cmd_evaluator_train)

    ev = sub.add_parser("evaluate", help="the protocol's table (FID, accuracy, diversity, multimodality, MMD, physics)",
                        epilog=MODEL_OPTIONS_HELP)  # fmt: skip
    ev.add_argument("--data", help="the real dataset folder (default: $MOTIONGEN_DATA)")
    ev.add_argument("--samples", nargs="+", action="extend", help="motion files (.npz) to evaluate (repeatable)")
    ev.add_argument(
        "--checkpoint", nargs="+", action="extend", help="models to sample from (folders or shipped names; repeatable)"
    )
    ev.add_argument("--evaluator", help="evaluator: humanact12|cmu, a checkpoint folder, or a published legacy file")
    ev.add_argument("--reps", type=ranged(int, 1, 1000), default=20, help="replications (PROTOCOL §4: 20)")
    ev.add_argument("--seed", type=SEED, default=0, help="replication r uses seed + r")
    ev.add_argument("--out", help="write OUT.json and OUT.md")
    ev.add_argument("--no-mmd", action="store_true", help="skip MMD_avg/MMD_seq")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    ev.add_argument(
        "--windows",
        type=ranged(int, 0, MAX_FRAMES),
        nargs="?",
        const=0,
        default=None,
        metavar="W",
        help="long-motion evaluation: score consecutive W-frame windows of long samples "
        "(default W: the evaluator's clip length) and plot each measure against time (OUT.png)",
    )
    ev.add_argument("--length", type=ranged(int, 0, MAX_FRAMES), default=0,
                    help="with --windows: frames per long sample (default: 4 windows)")  # fmt: skip
    ev.set_defaults(func=cmd_evaluate)

    cp = sub.add_parser("compare", help="paired differences between two rows of `evaluate --out` results files")
    cp.add_argument("base", help="the results file (.json) of the row to compare against")
    cp.add_argument("other", help="the results file (.json) of the row to compare")
    cp.add_argument("--base-row", help="the row of BASE by name (default: its last row)")
    cp.add_argument("--row", help="the row of OTHER by name (default: its last row)")
    cp.add_argument("--window", type=ranged(int, 0), help="files from `evaluate --windows`: this window only (0: the first; "
                    "default: each window in turn)")  # fmt: skip
    cp.set_defaults(func=cmd_compare)

    sm = sub.add_parser("sample", help="generate motions from a trained model", epilog=MODEL_OPTIONS_HELP)
    sm.add_argument("--checkpoint", default="humanact12", help="a checkpoint/run folder or a shipped name")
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
    ip.add_argument("--checkpoint", default="humanact12", help="a checkpoint/run folder or a shipped name")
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
    dm.add_argument("--checkpoint", default="humanact12", help="the generator of the one-motion-per-action part")
    dm.add_argument("--seed", type=SEED, default=0, help="sampling seed")
    dm.set_defaults(func=cmd_demo)

    tr = sub.add_parser(
        "train", help="train a model from a recipe (configs/*.yaml: one or more phases); works under torchrun"
    )
    tr.add_argument("--config", help="a recipe or config (YAML; see configs/); a rerun skips its finished phases")
    tr.add_argument("--resume", help="the folder of a killed run (or recipe run) to continue")
    tr.add_argument("--until", help="stop after this phase of the recipe")
    tr.add_argument("overrides", nargs="*", help="section.key=value, e.g. train.steps=100 model.decoder=gcn")
    tr.set_defaults(func=cmd_train)

    from motiongen.cli import video

    video.add_parsers(sub)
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


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    parser = build_parser()
    args = None
    try:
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
