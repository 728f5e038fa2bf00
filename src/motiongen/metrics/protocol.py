"""The evaluation protocol (PROTOCOL §2-§4) as one library call: replications, the Real data row, the table.

    ev = evaluator_for(dataset)                       # the shipped one for its layout, or a name/path
    rows = evaluate(dataset, ev, [FileSource("samples", mf), ModelSource("model", draw)])
    print(format_markdown(rows)); write_results(rows, "table", info)

A "generated set" is anything that can give, for one replication, motions per class: a fixed
samples file (`FileSource`) or a model sampled afresh each replication (`ModelSource`). The CLI
and the trainer's periodic evaluation only build sources and call `evaluate`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Protocol

import numpy as np

from motiongen.data.dataset import MotionDataset
from motiongen.data.motionfile import MotionFile, atomic_write, with_extension
from motiongen.data.transforms import prepare_batch
from motiongen.errors import MotionGenError
from motiongen.metrics import core
from motiongen.metrics.evaluator import LoadedEvaluator, dataset_protocol, load_evaluator
from motiongen.skeleton import Skeleton, to_z_up
from motiongen.skeleton.skeleton import unit_mixup

COLUMNS = [
    ("fid", "FID ↓"),
    ("accuracy", "Accuracy ↑"),
    ("diversity", "Diversity →"),
    ("multimodality", "Multimodality →"),
    ("mmd_avg", "MMD_avg ↓"),
    ("mmd_seq", "MMD_seq ↓"),
    ("bone_std_cm", "Bone std (cm) ↓"),
    ("foot_skate", "Foot skate (m/s) ↓"),
    ("jitter", "Jitter (m/s³) ↓"),
    ("penetration_cm", "Penetration (cm) ↓"),
]
SPEED_COLUMN = ("speed_cm", "Speed (cm/frame) →")  # the windowed evaluation's extra column (metrics.windows)


class Source(Protocol):
    name: str

    def draw(self, counts: np.ndarray, length: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Motions (N, >=1, J, 3) in dataset units and their labels (N,): counts[c] of class c."""
        ...


@dataclass
class FileSource:
    """A samples file: per replication, each class's motions are drawn from the file's motions of
    that class (without replacement while enough, then with), cropped/padded like real clips."""

    name: str
    mf: MotionFile

    def check(self, counts: np.ndarray, where: str) -> None:
        have = np.bincount(self.mf.action, minlength=len(counts))
        short = [self.mf.action_names[c] for c in range(len(counts)) if counts[c] > 0 and have[c] < 2]
        if short:
            raise MotionGenError(
                f"{where}: fewer than 2 motions of class(es) {', '.join(short)} (multimodality needs pairs)"
            )

    def draw(self, counts, length, rng):
        motions, labels = [], []
        for c, n in enumerate(counts):
            idx = np.flatnonzero(self.mf.action == c)
            pick = rng.choice(idx, n, replace=n > len(idx))
            motions += [self.mf.motion[i, : self.mf.lengths[i]] for i in pick]
            labels += [c] * n
        return motions, np.array(labels)


@dataclass
class ModelSource:
    """A model sampled afresh each replication with a seed drawn from the replication's rng."""

    name: str
    sample: Callable[[np.ndarray, int, int], np.ndarray]  # (labels, length, seed) -> (N, L, J, 3)

    def draw(self, counts, length, rng):
        labels = np.repeat(np.arange(len(counts)), counts)
        seed = int(rng.integers(0, 2**31 - 1))
        return list(self.sample(labels, length, seed)), labels


@dataclass
class RowResult:
    name: str
    values: dict[str, list[float]] = field(default_factory=dict)
    confusion: np.ndarray | None = None  # (C, C) counts summed over replications

    def add(self, metrics: dict[str, float], confusion: np.ndarray | None = None) -> None:
        for k, v in metrics.items():
            self.values.setdefault(k, []).append(v)
        if confusion is not None:
            self.confusion = confusion if self.confusion is None else self.confusion + confusion

    def summary(self) -> dict[str, tuple[float, float]]:
        """mean and the 95% interval of each metric (PROTOCOL §4)."""
        return {k: mean_interval(v) for k, v in self.values.items()}


def mean_interval(values) -> tuple[float, float]:
    """The mean and the 95% interval 1.96 std / sqrt(reps) of per-replication values (PROTOCOL §4)."""
    a = np.asarray(values, dtype=np.float64)
    return float(a.mean()), float(1.96 * a.std() / np.sqrt(len(a)))


def paired_differences(base: dict[str, list[float]], other: dict[str, list[float]]) -> dict[str, dict]:
    """`other` minus `base`, metric by metric, replication by replication.

    Two rows evaluated with the same data, evaluator, seed and replications share every
    replication's real windows, so the per-replication differences cancel the noise both rows
    share: their interval is the honest one for "is B better than A", far narrower than the two
    rows' own intervals side by side.
    """
    out = {}
    for k in (k for k in base if k in other):
        a, b = np.asarray(base[k], dtype=np.float64), np.asarray(other[k], dtype=np.float64)
        if a.shape != b.shape:
            raise MotionGenError(f"{k}: {b.size} values against {a.size}; the rows are not paired")
        d = b - a
        mean, half = mean_interval(d)
        out[k] = {"base": float(a.mean()), "other": float(b.mean()), "diff": mean, "interval": half, "reps": len(d),
                  "lower": int((d < 0).sum()), "tied": int((d == 0).sum()), "higher": int((d > 0).sum())}  # fmt: skip
    return out


def format_paired(diffs: dict[str, dict], base_name: str, other_name: str) -> str:
    """The paired table; * marks a difference whose 95% interval excludes 0."""
    heads = dict(COLUMNS + [SPEED_COLUMN])
    head = f"| Metric | {base_name} | {other_name} | difference (95%) | lower / tied / higher in |"
    lines = [head, "|---|---|---|---|---|"]
    for k, d in diffs.items():
        star = " *" if abs(d["diff"]) > d["interval"] else ""
        counts = f"{d['lower']} / {d['tied']} / {d['higher']} of {d['reps']}"
        lines.append(f"| {heads.get(k, k)} | {d['base']:.4f} | {d['other']:.4f} | "
                     f"{d['diff']:+.4f} ± {d['interval']:.4f}{star} | {counts} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def physical_measures(motion: np.ndarray, skeleton: Skeleton, scale: float, fps: float) -> dict[str, float]:
    """PROTOCOL §6 on prepared motions (N, L, J, 3) in evaluator units: converted to metres, z up."""
    if scale != 1 or skeleton.metres_per_unit != 1:  # (skipped where it changes nothing: a pass over the set)
        motion = motion / scale * skeleton.metres_per_unit
    x = to_z_up(motion, skeleton)
    return {
        "bone_std_cm": 100 * core.bone_length_std(x, skeleton.parents),
        "foot_skate": core.foot_skating(x, skeleton.foot_joints, fps),
        "jitter": core.jitter(x, fps),
        "penetration_cm": 100 * core.ground_penetration(x),
    }


@dataclass
class RealSide:
    """One replication's real set, as every row of it is scored against: the prepared motions
    (N, L, J, 3), their labels and evaluator features, and the real set's own MMD kernel sums
    (`core.mmd_per_class`'s `real_sums`), filled by the first row that needs them."""

    motion: np.ndarray
    labels: np.ndarray
    feats: np.ndarray
    mmd_sums: dict = field(default_factory=dict)


def _set_metrics(
    feats: np.ndarray, conf: np.ndarray, labels: np.ndarray, motion: np.ndarray, real: RealSide, C: int,
    rng: np.random.Generator, with_mmd: bool,
) -> dict[str, float]:  # fmt: skip
    out = {
        "fid": core.fid(real.feats, feats),
        "accuracy": core.accuracy(conf),
        "diversity": core.diversity(feats, rng),
        "multimodality": core.multimodality(feats, labels, C, rng),
    }
    if with_mmd:
        out["mmd_avg"], out["mmd_seq"] = core.mmd_per_class(real.motion, motion, real.labels, labels, C, real.mmd_sums)
    return out


def score_set(
    motion: np.ndarray, labels: np.ndarray, real: RealSide, evaluator: LoadedEvaluator, num_classes: int,
    skeleton: Skeleton, fps: float, rng: np.random.Generator, with_mmd: bool,
) -> tuple[dict[str, float], np.ndarray]:  # fmt: skip
    """Every measure of one prepared set (N, L, J, 3) against one replication's real set, and its
    confusion matrix: the protocol's per-row work, shared by `run_protocol` and the windowed evaluation."""
    feats, logits = evaluator.net.embed(motion)
    conf = core.confusion_matrix(logits, labels, num_classes)
    m = _set_metrics(feats, conf, labels, motion, real, num_classes, rng, with_mmd)
    return {**m, **physical_measures(motion, skeleton, evaluator.scale, fps)}, conf


def run_protocol(
    clips: list[np.ndarray],
    labels: np.ndarray,
    num_classes: int,
    skeleton: Skeleton,
    fps: float,
    evaluator: LoadedEvaluator,
    sources: list[Source],
    reps: int = 20,
    seed: int = 0,
    with_mmd: bool = True,
    progress: bool = True,
    use_cache: bool = True,
) -> list[RowResult]:
    """All rows (Real data first, then each source) over `reps` replications seeded seed..seed+reps-1.
    The real side of each replication comes from the disk cache when an earlier run computed it
    (`metrics/cache.py`; same numbers)."""
    from tqdm.auto import tqdm

    from motiongen.metrics.cache import RealSideCache, real_side_key
    from motiongen.paths import cache_root

    counts = np.bincount(labels, minlength=num_classes)
    L, scale, root = evaluator.length, evaluator.scale, skeleton.root
    rows = [RowResult("Real data")] + [RowResult(s.name) for s in sources]
    cache = None
    if use_cache and cache_root() is not None:  # the real side of each replication, from an earlier run
        cache = RealSideCache(real_side_key(clips, labels, evaluator, skeleton, fps, seed, with_mmd))
    bar = tqdm(total=reps * (1 + len(sources)), desc="evaluate", disable=not progress, dynamic_ncols=True)
    for r in range(reps):
        rng = np.random.default_rng(seed + r)
        motion = prepare_batch(clips, L, rng, scale, root)
        hit = cache.get(r) if cache is not None else None
        if hit is not None:  # the same features, row, kernel sums and random state as computing them again
            real = RealSide(motion, labels, hit["real_feats"], hit["mmd_sums"])
            rows[0].add(hit["metrics"], hit["confusion"])
            rng.bit_generator.state = hit["rng_state"]
        else:
            real = RealSide(motion, labels, evaluator.net.embed(motion)[0])
            gt = prepare_batch(clips, L, rng, scale, root)  # the second, independently windowed pass
            metrics, conf = score_set(gt, labels, real, evaluator, num_classes, skeleton, fps, rng, with_mmd)
            rows[0].add(metrics, conf)
            if cache is not None:
                cache.put(r, real.feats, metrics, conf, rng, real.mmd_sums)
        bar.update(1)
        for src, row in zip(sources, rows[1:]):
            motions, gen_labels = src.draw(counts, L, rng)
            gen = prepare_batch(motions, L, rng, scale, root)
            if not np.isfinite(gen).all():
                raise MotionGenError(f"{src.name}: generated motions contain NaN or Inf")
            row.add(*score_set(gen, gen_labels, real, evaluator, num_classes, skeleton, fps, rng, with_mmd))
            bar.update(1)
    bar.close()
    return rows


def evaluator_for(ds: MotionDataset, name_or_path: str | None = None) -> LoadedEvaluator:
    """The evaluator for a dataset: `name_or_path`, or the shipped one for its skeleton layout;
    one whose classes are named must name the dataset's classes, in order."""
    name = name_or_path or dataset_protocol(ds.skeleton.name).evaluator
    if name is None:
        raise MotionGenError(f"no shipped evaluator for skeleton {ds.skeleton.name}: pass --evaluator")
    ev = load_evaluator(name, ds.skeleton.num_joints, ds.num_classes, ds.skeleton.name)
    if ev.action_names is not None and list(ev.action_names) != list(ds.action_names):
        raise MotionGenError(f"{ev.source}: evaluator classes {ev.action_names} differ from the data's")
    return ev


def check_file_source(ds: MotionDataset, mf: MotionFile, name: str, where: str) -> FileSource:
    """A samples file as a source for `ds`: same classes, at least 2 motions of every class."""
    if mf.action_names != ds.action_names:
        raise MotionGenError(f"{where}: action names {mf.action_names} differ from the data's {ds.action_names}")
    src = FileSource(name, mf)
    src.check(ds.class_counts(), where)
    check_units(ds, mf.motion, where)
    return src


def check_units(ds: MotionDataset, motion: np.ndarray, where: str) -> None:
    """Refuse motions whose bones are ~1000x, ~100x or ~1/1000 the real clips' (mm, cm or km for m)."""
    real = ds.skeleton.bone_scale(np.concatenate([c[:5] for c in ds.clips[:200]]))
    ratio = ds.skeleton.bone_scale(motion[:200, :5]) / max(real, 1e-12)
    likely = unit_mixup(ratio)
    if likely:
        raise MotionGenError(f"{where}: bones are {ratio:.3g}x the real clips' ({likely} where the data is in "
                             f"{ds.skeleton.units}?); convert the motions to the data's units")  # fmt: skip


def evaluate(
    ds: MotionDataset,
    evaluator: LoadedEvaluator,
    sources: list[Source],
    reps: int = 20,
    seed: int = 0,
    with_mmd: bool = True,
    progress: bool = True,
) -> list[RowResult]:
    """The protocol's table for a dataset: the Real data row, then one row per source."""
    if reps < 1:
        raise MotionGenError(f"reps must be at least 1, not {reps}")
    return run_protocol(ds.clips, ds.actions, ds.num_classes, ds.skeleton, ds.fps, evaluator, sources, reps, seed,
                        with_mmd=with_mmd, progress=progress)  # fmt: skip


def format_markdown(rows: list[RowResult], title: str = "") -> str:
    present = [(k, h) for k, h in COLUMNS if k in rows[0].values]
    lines = [f"### {title}", ""] if title else []
    lines.append("| Method | " + " | ".join(h for _, h in present) + " |")
    lines.append("|---|" + "---|" * len(present))
    for row in rows:
        s = row.summary()
        lines.append(f"| {row.name} | " + " | ".join(f"{s[k][0]:.3f} ± {s[k][1]:.3f}" for k, _ in present) + " |")
    return "\n".join(lines) + "\n"


def format_class_accuracy(rows: list[RowResult], action_names: list[str]) -> str:
    """Per-class accuracy over all replications pooled: which actions a model gets wrong."""
    lines = ["| Method | " + " | ".join(action_names) + " |", "|---|" + "---|" * len(action_names)]
    for row in rows:
        if row.confusion is not None:
            lines.append(f"| {row.name} | " + " | ".join(f"{a:.3f}" for a in core.class_accuracy(row.confusion)) + " |")
    return "\n".join(lines) + "\n"


def write_results(rows: list[RowResult], out_prefix: str | Path, info: dict) -> tuple[Path, Path]:
    out_prefix = Path(out_prefix)
    names = info.get("action_names")

    def row_record(r: RowResult) -> dict:
        out = {"name": r.name, "summary": r.summary(), "replications": r.values}
        if r.confusion is not None:
            acc = [None if np.isnan(a) else float(a) for a in core.class_accuracy(r.confusion)]
            out["class_accuracy"] = dict(zip(names, acc)) if names else acc
            out["confusion"] = r.confusion.tolist()
        return out

    data = {**info, "rows": [row_record(r) for r in rows]}
    text = format_markdown(rows, info.get("title", ""))
    if names and rows[0].confusion is not None:
        text += "\nPer-class accuracy, all replications pooled:\n\n" + format_class_accuracy(rows, names)
    js, md = (with_extension(out_prefix, ext, (".json", ".md")) for ext in (".json", ".md"))
    atomic_write(js, lambda tmp: Path(tmp).write_text(json.dumps(data, indent=1)))
    atomic_write(md, lambda tmp: Path(tmp).write_text(text))
    return js, md
