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
