"""Collect bench/results/quality_*.json (one `motiongen evaluate` run each, same data, evaluator,
replications and seeds, so their Real data rows are identical) into one Markdown table."""

import json
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
COLS = [
    "fid",
    "accuracy",
    "diversity",
    "multimodality",
    "mmd_avg",
    "mmd_seq",
    "bone_std_cm",
    "foot_skate",
    "jitter",
    "penetration_cm",
]
HEAD = [
    "FID ↓",
    "Accuracy ↑",
    "Diversity →",
    "Multimodality →",
    "MMD_avg ↓",
    "MMD_seq ↓",
    "Bone std (cm) ↓",
    "Foot skate (m/s) ↓",
    "Jitter (m/s³) ↓",
    "Penetration (cm) ↓",
]
NAMES = {
    "a2m_humanact12": "Action2Motion (ours, 2k steps)",
    "a2m_ipg_humanact12": "+ initial pose generator",
    "a2m_gcn_humanact12": "+ GCN decoder",
    "a2m_ipg_gcn_humanact12": "+ both",
    "humanact12": "Action2Motion + initial pose generator + GCN (shipped `humanact12`)",
    "glocal_humanact12": "GlocalNet (shipped `glocal_humanact12`)",
    "cmu": "Action2Motion + initial pose generator + GCN (shipped `cmu`)",
    "glocal_cmu": "GlocalNet (shipped `glocal_cmu`)",
    "real_clips": "real clips as a samples file",
    "frozen_first_pose": "frozen first pose",
}
ORDER = list(NAMES)


def main(files: list[str]) -> None:
    rows, real = {}, None
    for f in files or sorted(RESULTS.glob("quality_*.json")):
        d = json.loads(Path(f).read_text())
        for r in d["rows"]:
            if r["name"] == "Real data":
                if real is not None and abs(real["summary"]["fid"][0] - r["summary"]["fid"][0]) > 1e-9:
                    raise SystemExit(f"{f}: its Real data row differs: not the same protocol run")
                real = r
            else:
                rows[r["name"]] = r
    lines = ["| Method | " + " | ".join(HEAD) + " |", "|---|" + "---|" * len(COLS)]
    for r in [real] + [rows[k] for k in ORDER if k in rows] + [v for k, v in rows.items() if k not in ORDER]:
        cells = [f"{r['summary'][c][0]:.3f} ± {r['summary'][c][1]:.3f}" if c in r["summary"] else "–" for c in COLS]
        lines.append(f"| {NAMES.get(r['name'], r['name'])} | " + " | ".join(cells) + " |")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:])
