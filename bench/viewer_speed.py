"""The browser viewer: page size and load time (to the first drawn frame) for 12, 1,000 and 10,000
motions of 60 frames, and the frame rate it keeps playing a 12-motion grid, in headless Chromium
(software WebGL, SwiftShader: a laptop's GPU does better)."""

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))
from common import write  # noqa: E402

from motiongen.api import load_pretrained  # noqa: E402
from motiongen.data import save_motions  # noqa: E402
from motiongen.render.viewer import write_viewer  # noqa: E402
from test_viewer import BROWSER_ARGS, CHROMIUM  # noqa: E402


def main() -> None:
    from playwright.sync_api import sync_playwright

    gen = load_pretrained("humanact12")
    out = {"length": 60, "browser": "headless chromium, SwiftShader WebGL"}
    tmp = Path(tempfile.mkdtemp())
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        for n in (12, 1000, 10000):
            labels = [i % 12 for i in range(n)]
            motion = gen.sample_labels(labels, 60, seed=0)
            save_motions(tmp / f"m{n}.npz", motion, labels, gen.action_names, gen.skeleton, gen.fps)
            page_file = write_viewer([tmp / f"m{n}.npz"], tmp / f"m{n}.html")
            out[f"motions_{n}_page_mb"] = round(page_file.stat().st_size / 1e6, 2)
            loads = []
            for _ in range(3):
                page = browser.new_page(viewport={"width": 960, "height": 600})
                t = time.perf_counter()
                page.goto(page_file.as_uri())
                page.wait_for_function("window.viewer && window.viewer.ready", timeout=120000)
                loads.append(time.perf_counter() - t)
                page.close()
            out[f"motions_{n}_load_s"] = round(sorted(loads)[1], 3)
            print(n, out[f"motions_{n}_page_mb"], "MB", out[f"motions_{n}_load_s"], "s")
        page = browser.new_page(viewport={"width": 960, "height": 600})
        page.goto((tmp / "m12.html").as_uri() + "#grid=1")
        page.wait_for_function("window.viewer && window.viewer.ready")
        page.wait_for_timeout(4000)
        out["grid_12_fps"] = round(page.evaluate("viewer.fps"), 1)
        out["grid_12_shown"] = page.evaluate("viewer.shown")
        print("grid of 12:", out["grid_12_fps"], "fps")
        browser.close()
    write("viewer_speed", out)


if __name__ == "__main__":
    main()
