"""Shared fixtures: tiny synthetic datasets made by FK, and the real data when MOTIONGEN_DATA is set."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch

from motiongen.skeleton import get_skeleton
from motiongen.skeleton.kinematics import skeleton_fk
from motiongen.training.trainer import HookBase


class KillAfter(HookBase):
    """Simulates a run killed (Ctrl-C) after `step` steps."""

    def __init__(self, step):
        self.step = step

    def after_step(self, trainer, step, logs):
        if step == self.step:
            raise KeyboardInterrupt


def random_motion(skeleton_name: str, T: int, seed: int, scale: float = 0.3) -> np.ndarray:
    """A smooth random motion (T, J, 3) produced by FK on the skeleton's rest pose."""
    from scipy.spatial.transform import Rotation

    sk = get_skeleton(skeleton_name)
    rng = np.random.default_rng(seed)
    J = sk.num_joints
    base = rng.normal(scale=scale, size=(J, 3))
    freq = rng.uniform(0.05, 0.2, size=(J, 3))
    t = np.arange(T)[:, None, None]
    rotvec = base + scale * np.sin(2 * np.pi * freq * t)  # (T, J, 3)
    rot = torch.tensor(Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_matrix()).reshape(T, J, 3, 3)
    trans = torch.tensor(np.cumsum(rng.normal(scale=0.01, size=(T, 3)), 0))
    return skeleton_fk(sk, trans, rot).numpy().astype(np.float32)


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Tests never read or fill the user's cache (metrics/cache.py): each gets an empty one."""
    monkeypatch.setenv("MOTIONGEN_CACHE", str(tmp_path_factory.mktemp("cache")))


def write_humanact12(d: Path, per_class: int = 3) -> Path:
    """A HumanAct12-style folder: 3 classes (warm_up, walk, sit) x `per_class` clips of 30, 47, 64 frames."""
    d.mkdir()
    k = 0
    for code in ("0101", "0203", "0702"):
        for r in range(per_class):
            T = 30 + 17 * (r % 3)
            np.save(d / f"P01G01R{r + 1:02d}F0001T{T:04d}A{code}.npy", random_motion("smpl24", T, k).astype(np.float64))
            k += 1
    return d


@pytest.fixture
def humanact12_dir(tmp_path: Path) -> Path:
    """A HumanAct12-style folder: 3 classes x 3 clips."""
    return write_humanact12(tmp_path / "humanact12")


@pytest.fixture
def eval_dir(tmp_path: Path) -> Path:
    """The same classes x 11 clips: a real set large enough for FID in 30 features (at least 31 clips)."""
    return write_humanact12(tmp_path / "humanact12_eval", per_class=11)


@pytest.fixture
def cmu_dir(tmp_path: Path) -> Path:
    d = tmp_path / "cmu"
    d.mkdir()
    rows = ["motion,action_type"]
    for i, action in enumerate(["Walk", "Walk", "Run", "Climb"]):
        np.save(d / f"01_{i:02d}.npy", random_motion("cmu20", 40 + i, i, scale=0.2) * 20)
        rows.append(f"01_{i:02d},{action}")
    (d / "pose_clip.csv").write_text("\n".join(rows) + "\n")
    return d


@pytest.fixture(scope="session")
def real_data() -> Path:
    """The shared real data; in CI its absence is a failure, never a skip."""
    path = os.environ.get("MOTIONGEN_DATA")
    if not path or not Path(path).is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but MOTIONGEN_DATA does not point at the real data")
        pytest.skip("MOTIONGEN_DATA not set")
    return Path(path)
