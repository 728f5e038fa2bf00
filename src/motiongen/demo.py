"""`make demo`: one motion per action from a shipped model, a long (20 s) one per action from the
shipped GlocalNet, and, where the Weizmann video is at hand (MOTIONGEN_DATA), a generated video
per action of a held-out person beside the real one, written as files and a web page."""

from __future__ import annotations

import html
import os
import time
from pathlib import Path

import numpy as np

from motiongen import DEFAULT_GENERATOR, DEFAULT_VIDEO_MODEL
from motiongen.api import bvh_file_names, load_pretrained, write_samples
from motiongen.errors import MotionGenError
from motiongen.paths import Outputs, child
from motiongen.render.viewer import write_viewer

PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>motiongen demo</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}}
img,video{{max-width:100%;border:1px solid #ddd}} td{{padding:2px 10px}}</style></head>
<body><h1>motiongen demo</h1>
<p>One motion per action, {n} actions, {length} frames at {fps:g} fps, sampled from the shipped
model <code>{model}</code> (seed {seed}{options}). Blue: left side, red: right side.</p>
<p><b><a href="viewer.html">Open the interactive 3D viewer</a></b> (orbit, scrub, step, grid, joint trails; works offline).</p>
<h2>Animation</h2><img src="grid.gif" alt="grid animation of the sampled motions">
<h2>Video</h2><video src="grid.mp4" controls loop muted></video>
<h2>Filmstrip</h2><img src="filmstrip.png" alt="every 10th frame of each motion">
<h2>Files</h2><p><a href="samples.npz">samples.npz</a> (the motion file format: motion (N, T, J, 3),
action, action_names, skeleton, fps)</p>
<table><tr><th>#</th><th>action</th><th>BVH</th></tr>{rows}</table>
{long}{video}</body></html>
"""

DEMO_FILES = ("index.html", "samples.npz", "grid.gif", "grid.mp4", "filmstrip.png", "bvh", "viewer.html",
              "long.npz", "long.gif", "long_bvh", "long_viewer.html", "video.gif")  # fmt: skip

LONG = """<h2>Long motion: {seconds:g} s per action</h2>
<p>{frames} frames per action ({seconds:g} s at {fps:g} fps) from the shipped GlocalNet <code>{model}</code>
(seed {seed}): key poses every few frames, then the frames between them. The animation shows every
{every}nd frame. Files: <a href="long.npz">long.npz</a>, one BVH per action in <a href="long_bvh/">long_bvh/</a>;
<a href="long_viewer.html">the long motions in the 3D viewer</a>.</p>
<img src="long.gif" alt="a long motion per action">
"""


def long_section(out: Path, checkpoint: str, seed: int, seconds: float, every: int = 2) -> str:
    """A long motion per action from a shipped long-term model, as files and a GIF; '' if it is not there."""
    from motiongen.data import save_motions
    from motiongen.data.bvh import write_bvh
    from motiongen.render import render_file

    try:
        gen = load_pretrained(checkpoint)
    except MotionGenError:
        return ""
    labels = np.arange(len(gen.action_names))
    frames = int(round(seconds * gen.fps))
    motion = gen.sample_labels(labels, frames, seed)
    save_motions(out / "long.npz", motion, labels, gen.action_names, gen.skeleton, gen.fps)
    titles = [gen.action_names[i] for i in labels]
    render_file([m[::every] for m in motion], gen.skeleton, out / "long.gif", gen.fps / every, titles, cols=6)
    for name, m in zip(bvh_file_names(gen, labels), motion):
        write_bvh(child(out / "long_bvh", name), m, gen.skeleton, gen.fps)
    write_viewer([out / "long.npz"], out / "long_viewer.html")
    return LONG.format(seconds=seconds, frames=frames, fps=gen.fps, model=html.escape(checkpoint), seed=seed,
                       every=every)  # fmt: skip


VIDEO = """<h2>Video of a person from one image</h2>
<p>Held-out person {person} (never seen in training), one clip per action: the clip's 10th frame is
the only image of them the shipped video model <code>{model}</code> gets, and it renders them in
the clip's next {frames} poses (read off the real frames by MediaPipe). Each row: real | generated.</p>
<img src="video.gif" alt="real beside generated video, one row per action">
"""

VIDEO_MISSING = """<h2>Video of a person from one image</h2><p>Not made here: {why}. With the
Weizmann set under MOTIONGEN_DATA (and <code>pip install 'motiongen[video]'</code>), the page shows a
generated video per action of a held-out person beside the real one.</p>
"""


def video_section(out: Path, checkpoint: str, frames: int = 60, start: int = 10) -> str:
    """Real | generated for one clip per action of the first held-out Weizmann person."""
    from motiongen.data.poses2d import clip_poses
    from motiongen.data.video import WEIZMANN_TEST_PERSONS, read_weizmann
    from motiongen.models.registry import load_checkpoint

    root = os.environ.get("MOTIONGEN_DATA")
    if not root or not (Path(root) / "weizmann").is_dir():
        return VIDEO_MISSING.format(why="MOTIONGEN_DATA does not name a folder holding weizmann/")
    try:
        model = load_checkpoint(checkpoint)[0].eval()
        ds = read_weizmann(Path(root) / "weizmann")
        person = next(p for p in WEIZMANN_TEST_PERSONS if p in ds.persons)
        rows = []
        for a in range(len(ds.action_names)):
            i = next((i for i, (p, c) in enumerate(zip(ds.persons, ds.actions)) if p == person and c == a), None)
            if i is None:
                continue
            clip = ds.clips[i]
            poses, _ = clip_poses(clip, where=ds.names[i])
            n = min(frames, len(clip) - start - 1)
            real = clip[start + 1 : start + 1 + n]
            made = model.render_frames(clip[start], poses[start], poses[start + 1 : start + 1 + n])
            rows.append(np.concatenate([real, made], 2))
    except (MotionGenError, StopIteration) as e:
        return VIDEO_MISSING.format(why=html.escape(str(e) or "no held-out person in the data"))
    import imageio.v3 as iio

    T = min(len(r) for r in rows)
    grid = np.concatenate([r[:T] for r in rows], 1).repeat(3, 1).repeat(3, 2)  # 3x larger
    iio.imwrite(out / "video.gif", grid, duration=80, loop=0)
    return VIDEO.format(person=person, model=html.escape(checkpoint), frames=T)


def make_demo(
    out: str | Path = "demo",
    checkpoint: str = DEFAULT_GENERATOR,
    seed: int = 0,
    length: int = 60,
    long_checkpoint: str | None = "glocal_humanact12",
    long_seconds: float = 20.0,
    video_checkpoint: str | None = DEFAULT_VIDEO_MODEL,
    **options,
) -> Path:
    t0 = time.perf_counter()
    out = Path(out)
    gen = load_pretrained(checkpoint)
    resolved = gen.model.resolve_options(options)  # a bad option is refused before any work
    plan = Outputs()  # the demo folder: new, empty, or an earlier demo's (its files recorded)
    folder = plan.folder(out, "demo folder")
    for name in DEMO_FILES:
        plan.in_folder(folder, name)
    labels = np.arange(len(gen.action_names))
    motion = gen.sample_labels(labels, length, seed, **options)
    files = write_samples(
        gen, motion, labels, out / "samples.npz", gif=out / "grid.gif", mp4=out / "grid.mp4",
        png=out / "filmstrip.png", bvh_dir=out / "bvh",
    )  # fmt: skip
    write_viewer([out / "samples.npz"], out / "viewer.html")
    bvh = [f for f in files if f.suffix == ".bvh"]
    rows = "".join(
        f'<tr><td>{i}</td><td>{html.escape(gen.action_names[a])}</td><td><a href="bvh/{f.name}">{f.name}</a></td></tr>'
        for i, (a, f) in enumerate(zip(labels, bvh))
    )
    page = PAGE.format(
        n=len(labels),
        length=length,
        fps=gen.fps,
        model=html.escape(str(checkpoint)),
        seed=seed,
        options="".join(
            f", {html.escape(k)} {html.escape(f'{v:g}' if isinstance(v, float) else str(v))}"
            for k, v in resolved.items()
        ),
        rows=rows,
        long=long_section(out, long_checkpoint, seed, long_seconds) if long_checkpoint else "",
        video=video_section(out, video_checkpoint) if video_checkpoint else "",
    )
    (out / "index.html").write_text(page)
    plan.done()
    print(f"sampled and rendered {len(labels)} motions in {time.perf_counter() - t0:.1f} s")
    return out / "index.html"
