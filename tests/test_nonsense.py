"""Nonsense is refused, not accepted with exit 0: a training whose loss is not finite stops at once
and keeps its last good checkpoint; no motion file or checkpoint is written with NaN or Inf;
values that a file's format holds but that mean nothing (float action indices, absurd frame
rates, complex or float32-overflowing motions) are one line naming the file."""

from pathlib import Path

import numpy as np
import pytest
import torch

from conftest import random_motion
from motiongen.checkpoint import save_checkpoint
from motiongen.cli import main
from motiongen.data import load_motions, save_motions
from motiongen.errors import MotionGenError
from motiongen.skeleton import get_skeleton

ROOT = Path(__file__).resolve().parent.parent
SK = get_skeleton("smpl24")


def test_a_training_whose_loss_is_not_finite_stops_at_once_and_writes_no_weights(tmp_path, humanact12_dir, capsys):
    tiny = str(ROOT / "configs" / "tiny" / "a2m.yaml")
    out = tmp_path / "run"
    # positions scaled by 1e25: the squared error overflows float32 at the first step
    argv = ["train", "--config", tiny, f"data.path={humanact12_dir}", f"train.out_dir={out}", "data.scale=1e25"]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "step 1: non-finite loss" in err and "no checkpoint was written" in err, err
    assert not list(out.rglob("model.safetensors"))


def test_no_checkpoint_or_motion_file_is_written_with_nan(tmp_path):
    m = torch.nn.Linear(2, 2)
    with torch.no_grad():
        m.weight[0, 0] = float("nan")
    with pytest.raises(MotionGenError, match="NaN"):
        save_checkpoint(tmp_path / "ck", m, {"run": {}, "data": {}})
    assert not (tmp_path / "ck").exists()
    x = random_motion("smpl24", 5, 0)[None].astype(np.float64)
    for bad, needle in ((x * np.nan, "NaN"), (x * 1e300, "float32"), (x.astype(complex), "real numbers")):
        with pytest.raises(MotionGenError, match=needle):
            save_motions(tmp_path / "m.npz", bad, [0], ["walk"], SK, 20)
    for fps in (1e300, 1e-300):
        with pytest.raises(MotionGenError, match="fps"):
            save_motions(tmp_path / "m.npz", x, [0], ["walk"], SK, fps)
    assert not (tmp_path / "m.npz").exists()


@pytest.mark.parametrize("key, value, needle", [("action", np.array([0.7]), "integer"),
                                                ("fps", np.array(1e300), "fps"), ("fps", np.array(1e-300), "fps")])  # fmt: skip
def test_a_motion_file_whose_values_mean_nothing_is_refused(tmp_path, capsys, key, value, needle):
    save_motions(tmp_path / "m.npz", random_motion("smpl24", 5, 0)[None], [0], ["walk"], SK, 20)
    z = dict(np.load(tmp_path / "m.npz"))
    z[key] = value
    np.savez(tmp_path / "m.npz", **z)
    with pytest.raises(MotionGenError, match=needle):
        load_motions(tmp_path / "m.npz")


@pytest.mark.parametrize("override, needle", [("train.betas=[2,3]", "train.betas"), ("train.eps=-1", "train.eps"),
                                              ("train.batch_size=100000000", "train.batch_size"),
                                              ("train.device=tpu", "train.device"),
                                              ("data.split=fold3", "val-fold1")])  # fmt: skip
def test_train_settings_out_of_range_are_refused_before_any_data_is_read(tmp_path, capsys, override, needle):
    tiny = str(ROOT / "configs" / "tiny" / "a2m.yaml")
    assert main(["train", "--config", tiny, "data.path=/nonexistent", f"train.out_dir={tmp_path}/r", override]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("motiongen: error:") and needle in err and "\n" not in err, err


def _bvh(tmp_path) -> str:
    from motiongen.data.bvh import write_bvh

    write_bvh(tmp_path / "c.bvh", random_motion("smpl24", 6, 0), SK, 20)
    return (tmp_path / "c.bvh").read_text()


@pytest.mark.parametrize(
    "edit, needle",
    [
        (lambda t: t.replace("Zrotation", "Qrotation", 1), "unknown BVH channel"),
        (lambda t: t.replace("Frames: 6", "Frames: 2"), "2 frames announced, 6 present"),
        (lambda t: t.replace("CHANNELS 3", "CHANNELS 0", 1), "announces 0 channels"),
        (lambda t: t.rstrip("\n") + " 0.5\n", "frame 5 holds"),
    ],
    ids=["unknown-channel", "frames-over-rows", "channels-0-with-values", "row-too-long"],
)
def test_a_bvh_misread_without_a_word_is_refused(tmp_path, edit, needle):
    from motiongen.data.bvh import read_bvh

    (tmp_path / "bad.bvh").write_text(edit(_bvh(tmp_path)))
    with pytest.raises(MotionGenError, match=needle):
        read_bvh(tmp_path / "bad.bvh")


def test_a_bvh_a_thousand_joints_deep_is_refused(tmp_path):
    from motiongen.data.bvh import read_bvh

    body = (
        "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    )
    for i in range(1, 1000):
        body += f"JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
    body += "}\n" * 1000 + "MOTION\nFrames: 1\nFrame Time: 0.05\n" + " ".join(["0"] * (6 + 3 * 999)) + "\n"
    (tmp_path / "deep.bvh").write_text(body)
    with pytest.raises(MotionGenError, match="deep"):
        read_bvh(tmp_path / "deep.bvh")


@pytest.mark.parametrize(
    "rows, needle",
    [
        (["a.bvh,walk", "b.bvh,run", "a.bvh,run"], "two actions"),
        (["a.bvh,walk", "b.bvh,run", "a.bvh,walk"], "listed twice"),
        (["a.bvh,Walk", "b.bvh,walk"], "differ only in case"),
        (["a.bvh,walk"], "b.bvh: not in"),
    ],
    ids=["conflicting", "duplicate", "case", "missing"],
)
def test_labels_that_would_be_wrong_without_a_word_are_refused(tmp_path, capsys, rows, needle):
    from motiongen.data.bvh import write_bvh

    d = tmp_path / "bvh"
    d.mkdir()
    for n in ("a", "b"):
        write_bvh(d / f"{n}.bvh", random_motion("smpl24", 6, 0), SK, 20)
    (d / "labels.csv").write_text("file,action\n" + "\n".join(rows) + "\n")
    assert main(["data", "info", str(d)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("motiongen: error:") and needle in err, err


def test_a_billion_laughs_yaml_and_a_config_json_that_is_not_utf8_are_one_line(tmp_path, capsys):
    laughs = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, "
        f"*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}]\n"
        for i in range(12)
    )
    (tmp_path / "laughs.yaml").write_text(laughs)
    (tmp_path / "top.yaml").write_text("base: laughs.yaml\n")
    assert main(["train", "--config", str(tmp_path / "top.yaml")]) == 1
    assert "aliases" in capsys.readouterr().err
    ck = tmp_path / "ck"
    ck.mkdir()
    (ck / "config.json").write_bytes(b"\xff\xfe{not utf-8")
    (ck / "model.safetensors").write_bytes(b"")
    assert main(["sample", "--checkpoint", str(ck), "--out", str(tmp_path / "s.npz")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("motiongen: error:") and "config.json" in err and "\n" not in err, err
