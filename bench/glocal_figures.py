"""The docs' GlocalNet pictures, from the shipped weights:

- docs/images/glocal_same_start.png: different actions from the same initial poses (GlocalNet's
  figure), and three samples of one action from that start;
- docs/images/glocal_1200.gif: 1,200-frame (60 s) samples, every 4th frame.

The start is the first 5 frames of a real HumanAct12 clip when MOTIONGEN_DATA is set, else of a sample."""

import os
import sys
from pathlib import Path

import numpy as np

from motiongen.api import load_pretrained
from motiongen.render import render_file

DOCS = Path(__file__).resolve().parent.parent / "docs" / "images"


def main(checkpoint: str = "glocal_humanact12") -> None:
    gen = load_pretrained(checkpoint)
    data = os.environ.get("MOTIONGEN_DATA")
    if data and (Path(data) / "humanact12").is_dir():
        from motiongen.data import load_dataset

        ds = load_dataset(Path(data) / "humanact12")
        clip = ds.clips[int(np.flatnonzero(ds.actions == ds.action_index("warm_up"))[0])][:5]
        origin = "the first 5 frames of a real warm_up clip"
    else:
        clip = gen.sample(["warm_up"], length=5, seed=0)[0]
        origin = "5 sampled frames"
    start = clip - clip[:1, gen.skeleton.root : gen.skeleton.root + 1]
    actions = ["walk", "jump", "boxing", "throw"]
    across = gen.sample_labels(gen.action_indices(actions), 80, 0, initial_pose=start)
    within = gen.sample_labels(gen.action_indices(["walk"] * 3), 80, 1, initial_pose=start)
    motions = list(across) + list(within)
    titles = [f"{a} (same start)" for a in actions] + [f"walk, sample {i + 1}" for i in range(3)]
    DOCS.mkdir(parents=True, exist_ok=True)
    render_file(motions, gen.skeleton, DOCS / "glocal_same_start.png", gen.fps, titles, every=8)
    long = gen.sample_labels(gen.action_indices(["walk", "boxing", "warm_up"]), 1200, 0)
    render_file([m[::4] for m in long], gen.skeleton, DOCS / "glocal_1200.gif", gen.fps / 4,
                ["walk, 60 s", "boxing, 60 s", "warm_up, 60 s"], cols=3)  # fmt: skip
    print(f"wrote {DOCS / 'glocal_same_start.png'} (start: {origin}) and {DOCS / 'glocal_1200.gif'}")


if __name__ == "__main__":
    main(*sys.argv[1:])
