"""The shipped HumanAct12 model's default sampling temperature, chosen by the rule committed in
docs/training.md (stage list, item 19) before any of its selection runs.

Reads bench/results/temperature_selection/EVALUATOR_T{t}.json, one `motiongen evaluate --seed 1000
--no-mmd --temperature t` file per evaluator and grid point, applies the rule, prints the table
and the choice, and writes them to bench/results/temperature_selection.{json,md}.
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import RESULTS, write  # noqa: E402

GRID = [1.0, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.65, 0.6, 0.55, 0.5]
EVALUATORS = ["shipped", "seed2"]
ACCURACY, FID = 0.917, 0.338  # Action2Motion as re-evaluated by MDM


def check(path: Path) -> dict:
    data = json.loads(path.read_text())
    if data["seed"] != 1000 or data["reps"] != 20:
        raise SystemExit(f"{path}: not a selection run (seed {data['seed']}, {data['reps']} replications)")
    real, row = data["rows"][0]["summary"], data["rows"][1]["summary"]
    acc, fid, mm = row["accuracy"], row["fid"], row["multimodality"]
    return {
        "accuracy": acc,
        "fid": fid,
        "multimodality": mm,
        "real_multimodality": real["multimodality"][0],
        "ok": acc[0] - acc[1] >= ACCURACY and fid[0] + fid[1] <= FID and mm[0] >= real["multimodality"][0],
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--dir", default=str(RESULTS / "temperature_selection"))
    args = p.parse_args()
    table = {t: {e: check(Path(args.dir) / f"{e}_T{t:g}.json") for e in EVALUATORS} for t in GRID}
    passing = [t for t in GRID if all(c["ok"] for c in table[t].values())]
    chosen = max(passing) if passing else 1.0
    lines = ["| T | " + " | ".join(f"{e}: FID / accuracy / multimodality (real) | meets" for e in EVALUATORS) + " |",
             "|---|" + "---|---|" * len(EVALUATORS)]  # fmt: skip
    for t, cells in table.items():
        parts = []
        for c in cells.values():
            (f, fh), (a, ah), (m, mh) = c["fid"], c["accuracy"], c["multimodality"]
            mm = f"{m:.3f} ± {mh:.3f} ({c['real_multimodality']:.3f})"
            parts.append(f"{f:.3f} ± {fh:.3f} / {a:.3f} ± {ah:.3f} / {mm} | {'yes' if c['ok'] else 'no'}")
        lines.append(f"| {t:g} | " + " | ".join(parts) + " |")
    verdict = f"chosen temperature: {chosen:g}" + ("" if passing else " (no grid point met the rule)")
    print("\n".join(lines) + "\n\n" + verdict)
    write("temperature_selection", {"grid": table, "passing": passing, "chosen": chosen})
    (RESULTS / "temperature_selection.md").write_text("\n".join(lines) + f"\n\n{verdict}\n")


if __name__ == "__main__":
    main()
