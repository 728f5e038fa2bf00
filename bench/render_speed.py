"""How long a 4-motion, 60-frame grid takes to render as GIF, MP4 and a filmstrip PNG."""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import write  # noqa: E402

from motiongen.render import render_file  # noqa: E402
from motiongen.skeleton import get_skeleton  # noqa: E402


def main() -> None:
    sk = get_skeleton("smpl24")
    rng = np.random.default_rng(0)
    base = np.array(sk.offsets)
    pos = np.zeros((24, 3))
    for j in sk.order[1:]:
        pos[j] = pos[sk.parents[j]] + base[j]
    motions = [pos + 0.05 * np.cumsum(rng.normal(size=(60, 24, 3)), 0) * 0.1 for _ in range(4)]
    out = {}
    with tempfile.TemporaryDirectory() as d:
        for ext in ("gif", "mp4", "png"):
            best = float("inf")
            for _ in range(3):
                t = time.perf_counter()
                render_file(motions, sk, Path(d) / f"x.{ext}", fps=20, titles=["a", "b", "c", "d"], every=10)
                best = min(best, time.perf_counter() - t)
            out[f"{ext}_4x60_seconds"] = round(best, 3)
    write("render_speed", out)


if __name__ == "__main__":
    main()
