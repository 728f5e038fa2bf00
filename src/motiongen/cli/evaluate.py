"""`motiongen evaluator train`, `evaluate` and `compare`: the protocol's tables and paired differences."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from motiongen.cli.common import (
    MAX_FRAMES,
    MODEL_OPTIONS_HELP,
    SEED,
    data_path,
    fmt_value,
    model_options,
    ranged,
)
from motiongen.errors import MotionGenError
from motiongen.paths import Outputs


def cmd_evaluator_train(args: argparse.Namespace) -> None:
    from motiongen.data import detect_format, load_dataset
    from motiongen.metrics.evaluator import dataset_protocol
    from motiongen.training.run import resolve_config, train

    data = data_path(args.data, "humanact12")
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

    ds = load_dataset(data_path(args.data, hint))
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
    given = model_options(gens, args.model_options, "evaluate")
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
        row = name + (" (" + ", ".join(f"{k} {fmt_value(v)}" for k, v in changed.items()) + ")" if changed else "")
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
        ok = (
            isinstance(values, list)
            and values
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values)
        )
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


def add_parsers(sub) -> None:
    """The subcommands of this group, added to the main parser's."""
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
