"""Tests on the shared real data (MOTIONGEN_DATA); in CI they must run."""

import re

import numpy as np
import pytest

from motiongen.data import load_dataset
from motiongen.data.bvh import write_bvh
from test_bvh_render_cli import bvhio_positions


@pytest.fixture(scope="module")
def humanact12(real_data):
    return load_dataset(real_data / "humanact12")


def test_humanact12_counts(humanact12):
    assert len(humanact12) == 1191 and humanact12.num_frames == 90099
    assert list(humanact12.class_counts()) == [215, 47, 50, 94, 88, 218, 54, 77, 56, 61, 140, 91]


def test_cmu_counts(real_data):
    ds = load_dataset(real_data / "cmu_a2m")
    assert len(ds) == 1088 and ds.num_classes == 8 and ds.num_frames == 204079
    assert list(ds.class_counts()) == [474, 118, 109, 108, 101, 77, 68, 33]


def test_humanact12_clip_bvh_roundtrip_within_1cm(humanact12, tmp_path):
    for i in (0, 600, 1190):
        x = humanact12.clips[i]
        write_bvh(tmp_path / "c.bvh", x, humanact12.skeleton, humanact12.fps)
        err = np.linalg.norm(bvhio_positions(tmp_path / "c.bvh", humanact12.skeleton.joint_names) - x, axis=-1)
        assert err.max() < 0.01, f"clip {humanact12.names[i]}: {err.max():.4f} m"


def test_cli_info_on_real_data(real_data, capsys):
    from motiongen.cli import main

    assert main(["data", "info", str(real_data / "humanact12")]) == 0
    out = capsys.readouterr().out
    assert "clips: 1,191" in out and "frames: 90,099" in out and re.search(r"lift_dumbbell\s+218\n", out)


def _as_file_source(ds, name, motion):
    from motiongen.data.motionfile import MotionFile
    from motiongen.metrics.protocol import FileSource

    return FileSource(
        name, MotionFile(motion, ds.actions, ds.action_names, ds.skeleton, ds.fps, np.full(len(ds), motion.shape[1]))
    )


@pytest.mark.slow
def test_shipped_evaluator_ranks_real_clips_above_frozen_poses(humanact12):
    from motiongen.data.transforms import crop_or_pad
    from motiongen.metrics.evaluator import load_evaluator
    from motiongen.metrics.protocol import run_protocol

    ds = humanact12
    ev = load_evaluator("humanact12", 24, 12, "smpl24")
    rng = np.random.default_rng(7)
    real = np.stack([crop_or_pad(c, 60, rng) for c in ds.clips])
    sources = [_as_file_source(ds, "real", real), _as_file_source(ds, "frozen", np.repeat(real[:, :1], 60, 1))]
    rows = run_protocol(
        ds.clips, ds.actions, 12, ds.skeleton, ds.fps, ev, sources, reps=2, seed=0, with_mmd=False, progress=False
    )
    s = {r.name: r.summary() for r in rows}
    assert s["Real data"]["accuracy"][0] > 0.95
    assert s["real"]["fid"][0] < 0.1 and abs(s["real"]["fid"][0] - s["Real data"]["fid"][0]) < 0.1
    assert s["frozen"]["fid"][0] > 20 * s["real"]["fid"][0] + 1
    assert s["frozen"]["accuracy"][0] < s["real"]["accuracy"][0] - 0.2


@pytest.mark.slow
def test_shipped_models_sample_on_real_skeletons(real_data):
    from motiongen.api import load_pretrained

    for name, J, C in (("humanact12", 24, 12), ("cmu", 20, 8)):
        gen = load_pretrained(name)
        x = gen.sample("all", num=1, length=30, seed=0)
        assert x.shape == (C, 30, J, 3) and np.isfinite(x).all()


def test_real_clips_round_trip_npz_bvh_npz_within_1mm(humanact12, tmp_path):
    """A motion file motiongen exported as BVH comes back as the same array on the same skeleton,
    so it can be evaluated or used as an initial pose."""
    from motiongen.cli import main
    from motiongen.data import load_motions, save_motions

    idx = [0, 600, 1190]
    clips = [humanact12.clips[i][:60] for i in idx]
    T = min(len(c) for c in clips)
    motion = np.stack([c[:T] for c in clips])
    labels = humanact12.actions[idx]
    save_motions(tmp_path / "real.npz", motion, labels, humanact12.action_names, humanact12.skeleton, humanact12.fps)
    assert main(["data", "convert", str(tmp_path / "real.npz"), "--out", str(tmp_path / "bvh")]) == 0
    assert main(["data", "convert", str(tmp_path / "bvh"), "--out", str(tmp_path / "back.npz")]) == 0
    back = load_motions(tmp_path / "back.npz", skeleton=humanact12.skeleton)
    err = np.linalg.norm(back.motion - motion, axis=-1)
    assert back.skeleton.name == "smpl24" and err.max() < 1e-3, f"{err.max():.5f} m"
    out = tmp_path / "s.npz"
    assert main(["sample", "--action", "walk", "--length", "8", "--initial-pose", str(tmp_path / "back.npz"),
                 "--out", str(out)]) == 0  # fmt: skip
    first = back.motion[0, 0] - back.motion[0, 0, 0]
    assert np.allclose(load_motions(out).motion[0, 0], first, atol=1e-5)
