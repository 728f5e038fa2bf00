"""GPDM samples started from poses no training clip of the class has: for each HumanAct12 class,
60-frame samples from the 20th frame of clips of *other* classes, against samples from the class's
own training starts and against real clips. Bone-length std (cm, over time, PROTOCOL §6) and
ground penetration (cm) say whether the body stays a body."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import data_root, write  # noqa: E402


def main() -> None:
    from motiongen.api import load_pretrained
    from motiongen.data import load_dataset
    from motiongen.metrics.core import bone_length_std, ground_penetration
    from motiongen.skeleton import to_z_up

    gen = load_pretrained("gpdm_humanact12")
    ds = load_dataset(data_root() / "humanact12")
    sk, parents = gen.skeleton, gen.skeleton.parents
    rng = np.random.default_rng(0)
    rows = {}
    own, other, real = [], [], []
    for c, name in enumerate(gen.action_names):
        elsewhere = [x for x, a in zip(ds.clips, ds.actions) if a != c and len(x) > 20]
        starts = [elsewhere[i][20] - elsewhere[i][:1, :1][0] for i in rng.choice(len(elsewhere), 16, replace=False)]
        xs = np.concatenate([gen.sample(name, num=1, length=60, seed=i, initial_pose=s) for i, s in enumerate(starts)])
        xo = gen.sample(name, num=16, length=60, seed=0)
        xr = np.stack([x[:60] - x[:1, :1] for x, a in zip(ds.clips, ds.actions) if a == c and len(x) >= 60][:16])
        rows[name] = {
            "bone_std_cm": {k: round(100 * bone_length_std(v, parents), 3) for k, v in
                            (("other_class_start", xs), ("training_start", xo), ("real", xr))},
            "penetration_cm": {k: round(100 * ground_penetration(to_z_up(v, sk)), 3) for k, v in
                               (("other_class_start", xs), ("training_start", xo), ("real", xr))},
        }  # fmt: skip
        own.append(xo), other.append(xs), real.append(xr)
        print(name, rows[name], flush=True)
    summary = {}
    for key, v in (("other_class_start", other), ("training_start", own), ("real", real)):
        allv = np.concatenate(v)
        summary[key] = {"bone_std_cm": round(100 * bone_length_std(allv, parents), 3),
                        "penetration_cm": round(100 * ground_penetration(to_z_up(allv, sk)), 3)}  # fmt: skip
    write("gpdm_start_pose", {"model": "gpdm_humanact12", "length": 60, "per_class": rows, "all": summary})


if __name__ == "__main__":
    main()
