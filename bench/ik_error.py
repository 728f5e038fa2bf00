"""FK(IK(x)) error on real clips, whose bone lengths wobble: per joint, in cm.

Two rest poses: the skeleton's built-in one (median bone lengths, T-pose directions), and the one
fitted to each clip (`fit_rest_offsets`, what BVH export uses).
"""

import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, write  # noqa: E402

from motiongen.data import load_dataset  # noqa: E402
from motiongen.skeleton.kinematics import fit_rest_offsets, forward_kinematics, inverse_kinematics  # noqa: E402


def errors(ds, every: int) -> dict:
    sk = ds.skeleton
    builtin, fitted = [], []
    for clip in ds.clips[::every]:
        x = torch.tensor(clip, dtype=torch.float64)
        for offsets, acc in ((torch.tensor(sk.offsets), builtin), (fit_rest_offsets(x, sk), fitted)):
            t, r = inverse_kinematics(x, offsets, sk.parents)
            e = (forward_kinematics(t, r, offsets, sk.parents) - x).norm(dim=-1) * sk.metres_per_unit * 100
            acc.append(e.mean(0).numpy())
    b, f = np.mean(builtin, 0), np.mean(fitted, 0)
    return {
        "clips": len(builtin),
        "builtin_rest_mean_cm": round(float(b.mean()), 3),
        "builtin_rest_max_joint_cm": round(float(b.max()), 3),
        "fitted_rest_mean_cm": round(float(f.mean()), 5),
        "fitted_rest_max_joint_cm": round(float(f.max()), 5),
        "per_joint_builtin_cm": {n: round(float(v), 2) for n, v in zip(sk.joint_names, b)},
        "per_joint_fitted_cm": {n: round(float(v), 4) for n, v in zip(sk.joint_names, f)},
    }


def main() -> None:
    root = data_root()
    write("ik_error", {"humanact12": errors(load_dataset(root / "humanact12"), 4),
                       "cmu": errors(load_dataset(root / "cmu_a2m"), 8)})  # fmt: skip


if __name__ == "__main__":
    main()
