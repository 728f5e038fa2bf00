"""Quality against the published tables: the full protocol (20 replications) on HumanAct12 for the
Action2Motion ablation, plus three sanity rows: real clips as a samples file, real clips through the
Lie-algebra representation (IK then FK on the built-in skeleton, what `model.representation=lie`
can at best reproduce), and frozen first poses.

    MOTIONGEN_DATA=... python bench/quality.py [--reps 20] [--evaluator humanact12|PATH]
    MOTIONGEN_DATA=... python bench/quality.py --only --no-mmd --name quality_sanity   (sanity rows only)
"""

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import RESULTS, data_root  # noqa: E402

from motiongen.cli import main as cli  # noqa: E402
from motiongen.data import load_dataset, save_motions  # noqa: E402
from motiongen.data.transforms import crop_or_pad  # noqa: E402
from motiongen.skeleton.kinematics import lie_to_positions, positions_to_lie  # noqa: E402

RUNS = ["a2m_humanact12", "a2m_ipg_humanact12", "a2m_gcn_humanact12", "a2m_ipg_gcn_humanact12"]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--reps", type=int, default=20)
    p.add_argument("--evaluator", default="humanact12")
    p.add_argument("--runs", default="runs", help="folder holding the four training runs")
    p.add_argument("--name", default="quality_humanact12")
    p.add_argument("--only", nargs="*", default=RUNS, help="which of the four runs (default: all)")
    p.add_argument("--no-sanity", action="store_true", help="skip the sanity rows")
    p.add_argument("--no-mmd", action="store_true")
    args = p.parse_args()
    data = data_root() / "humanact12"
    ds = load_dataset(data)
    rng = np.random.default_rng(1234)
    real = np.stack([crop_or_pad(c, 60, rng) for c in ds.clips])
    sk = ds.skeleton
    x = torch.as_tensor(real - real[:, :1, sk.root : sk.root + 1], dtype=torch.float32)
    offsets = torch.as_tensor(sk.offsets, dtype=torch.float32)  # what model.representation=lie uses
    real_lie = lie_to_positions(positions_to_lie(x, offsets, sk.parents), offsets, sk.parents).numpy()
    with tempfile.TemporaryDirectory() as d:
        real_f, lie_f = Path(d) / "real_clips.npz", Path(d) / "real_clips_through_lie.npz"
        frozen_f = Path(d) / "frozen_first_pose.npz"
        save_motions(real_f, real, ds.actions, ds.action_names, ds.skeleton, ds.fps)
        save_motions(lie_f, real_lie, ds.actions, ds.action_names, ds.skeleton, ds.fps)
        save_motions(frozen_f, np.repeat(real[:, :1], 60, 1), ds.actions, ds.action_names, ds.skeleton, ds.fps)
        checkpoints = [str(Path(args.runs) / r) for r in args.only if (Path(args.runs) / r / "checkpoint").exists()]
        argv = ["evaluate", "--data", str(data), "--evaluator", args.evaluator, "--reps", str(args.reps), "--quiet",
                "--out", str(RESULTS / args.name)]  # fmt: skip
        if not args.no_sanity:
            argv += ["--samples", str(real_f), str(lie_f), str(frozen_f)]
        if args.no_mmd:
            argv += ["--no-mmd"]
        if checkpoints:
            argv += ["--checkpoint", *checkpoints]
        sys.exit(cli(argv))


if __name__ == "__main__":
    main()
