"""Long-motion evaluation beside the protocol: consecutive windows of long samples, each scored as
the protocol scores a generated set (PROTOCOL §3, §5, §6), so decay over time shows as a curve.

    rows = evaluate_windows(dataset, evaluator, [("glocal", draw)], length=240, window=60)
    plot_windows(rows, "windows.png")

Per replication r (seed + r): the Real data row is computed exactly as the protocol's (its
windows of real clips, twice independently), then each source draws one set of long motions
(length frames, the real set's class counts) and window w is frames [w*window, (w+1)*window),
prepared like any clip (scale, root offset of its first frame; cropped or padded to the
evaluator's L if the window differs from it). Every window gets FID, accuracy, diversity,
multimodality, MMD_avg / MMD_seq, the physical measures and the mean joint speed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from motiongen.data.dataset import MotionDataset
from motiongen.data.motionfile import atomic_write, with_extension
from motiongen.data.transforms import prepare_batch
from motiongen.errors import MotionGenError
from motiongen.metrics import core
from motiongen.metrics.evaluator import LoadedEvaluator
from motiongen.metrics.protocol import COLUMNS, SPEED_COLUMN, RealSide, RowResult, score_set

Sampler = Callable[[np.ndarray, int, int], np.ndarray]  # (labels, length, seed) -> (N, length, J, 3)


@dataclass
class WindowedRows:
    real: RowResult
    rows: dict[str, list[RowResult]] = field(default_factory=dict)  # source name -> one row per window
    window: int = 60
    length: int = 240
    fps: float = 20.0


def _window_metrics(seg, labels, real: RealSide, ev, C, rng, ds, with_mmd):
    """The protocol's measures of one window (`score_set`), and the mean joint speed in cm/frame."""
    m, conf = score_set(seg, labels, real, ev, C, ds.skeleton, ds.fps, rng, with_mmd)
    m["speed_cm"] = 100 * core.joint_speed(seg / ev.scale * ds.skeleton.metres_per_unit)
    return m, conf


def evaluate_windows(
    ds: MotionDataset,
    ev: LoadedEvaluator,
    sources: list[tuple[str, Sampler]],
    length: int,
    window: int | None = None,
    reps: int = 20,
    seed: int = 0,
    with_mmd: bool = True,
    progress: bool = True,
) -> WindowedRows:
    """Rows per source and window of `window` frames (default: the evaluator's L) over `length`-frame samples."""
    from tqdm.auto import tqdm

    window = window or ev.length
    if reps < 1 or window < 2 or length < window:
        raise MotionGenError(
            f"windows: need reps >= 1, window >= 2 and length >= window (got {reps}, {window}, {length})"
        )
    n_win = length // window
    C, L, root = ds.num_classes, ev.length, ds.skeleton.root
    counts = ds.class_counts()
    out = WindowedRows(RowResult("Real data"), {n: [RowResult(f"{n} {w}") for w in range(n_win)] for n, _ in sources},
                       window, length, ds.fps)  # fmt: skip
    bar = tqdm(total=reps * (1 + len(sources)), desc="evaluate windows", disable=not progress, dynamic_ncols=True)
    for r in range(reps):
        rng = np.random.default_rng(seed + r)
        motion = prepare_batch(ds.clips, L, rng, ev.scale, root)
        real = RealSide(motion, ds.actions, ev.net.embed(motion)[0])
        gt = prepare_batch(ds.clips, L, rng, ev.scale, root)
        m, conf = _window_metrics(gt, ds.actions, real, ev, C, rng, ds, with_mmd)
        out.real.add(m, conf)
        bar.update(1)
        labels = np.repeat(np.arange(C), counts)
        for name, draw in sources:
            motion = draw(labels, length, int(rng.integers(0, 2**31 - 1)))
            if motion.shape[1] < length or not np.isfinite(motion).all():
                raise MotionGenError(f"{name}: long samples must have {length} finite frames")
            for w in range(n_win):
                segs = list(motion[:, w * window : (w + 1) * window])
                seg = prepare_batch(segs, L, rng, ev.scale, root)
                m, conf = _window_metrics(seg, labels, real, ev, C, rng, ds, with_mmd)
                out.rows[name][w].add(m, conf)
            bar.update(1)
    bar.close()
    return out


WINDOW_COLUMNS = COLUMNS + [SPEED_COLUMN]


def format_windows(res: WindowedRows, title: str = "") -> str:
    present = [(k, h) for k, h in WINDOW_COLUMNS if k in res.real.values]
    lines = [f"### {title}", ""] if title else []
    lines.append("| Method | frames | " + " | ".join(h for _, h in present) + " |")
    lines.append("|---|---|" + "---|" * len(present))

    def line(name, frames, row):
        s = row.summary()
        return f"| {name} | {frames} | " + " | ".join(f"{s[k][0]:.3f} ± {s[k][1]:.3f}" for k, _ in present) + " |"

    lines.append(line("Real data", f"{res.window}", res.real))
    for name, rows in res.rows.items():
        for w, row in enumerate(rows):
            lines.append(line(name, f"{w * res.window}–{(w + 1) * res.window}", row))
    return "\n".join(lines) + "\n"


def plot_windows(res: WindowedRows, path: str | Path, title: str = "") -> Path:
    """One panel per measure against time (window start, seconds); the Real row as a dashed line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [(k, h) for k, h in WINDOW_COLUMNS if k in res.real.values]
    cols = 4
    rows = (len(keys) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False)
    t = (np.arange(len(next(iter(res.rows.values())))) * res.window + res.window / 2) / res.fps
    for ax, (k, head) in zip(axes.flat, keys):
        mean, half = res.real.summary()[k]
        ax.axhline(mean, color="k", ls="--", lw=1, label="Real data")
        ax.axhspan(mean - half, mean + half, color="k", alpha=0.08)
        for name, wrows in res.rows.items():
            s = [r.summary()[k] for r in wrows]
            m, h = np.array([v[0] for v in s]), np.array([v[1] for v in s])
            ax.errorbar(t, m, yerr=h, marker="o", ms=3, capsize=2, label=name)
        ax.set_title(head, fontsize=9)
        ax.set_xlabel("time (s, window centre)", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(keys) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=90, format="png"))
    plt.close(fig)
    return path


def write_windows(res: WindowedRows, out_prefix: str | Path, info: dict) -> tuple[Path, Path, Path]:
    """OUT.json (every replication), OUT.md (the table) and OUT.png (the plot)."""
    out_prefix = Path(out_prefix)

    def rec(row: RowResult) -> dict:
        return {"name": row.name, "summary": row.summary(), "replications": row.values}

    data = {**info, "window": res.window, "length": res.length, "real": rec(res.real),
            "rows": {n: [rec(r) for r in rows] for n, rows in res.rows.items()}}  # fmt: skip
    js, md, png = (with_extension(out_prefix, e, (".json", ".md", ".png")) for e in (".json", ".md", ".png"))
    atomic_write(js, lambda tmp: Path(tmp).write_text(json.dumps(data, indent=1)))
    atomic_write(md, lambda tmp: Path(tmp).write_text(format_windows(res, info.get("title", ""))))
    plot_windows(res, png, info.get("title", ""))
    return js, md, png
