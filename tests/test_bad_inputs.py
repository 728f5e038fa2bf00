"""Every mistake a user can make gets one line: exit code 1, one line on stderr naming the file or
the option and the problem, no traceback, and files already there left byte-identical."""

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import random_motion
from motiongen.cli import main
from motiongen.data import HUMANACT12_ACTIONS, save_motions
from motiongen.data.bvh import write_bvh
from motiongen.skeleton import get_skeleton

ROOT = Path(__file__).resolve().parent.parent
SK = get_skeleton("smpl24")


@pytest.fixture
def files(tmp_path, eval_dir):
    """Good and bad inputs, and an output that exists already."""
    f = {"data": eval_dir, "tmp": tmp_path}
    good = np.stack([random_motion("smpl24", 20, s) for s in range(6)])
    labels, names = np.array([0, 0, 1, 1, 6, 6]), list(HUMANACT12_ACTIONS)
    save_motions(tmp_path / "good.npz", good, labels, names, SK, 20)
    (tmp_path / "truncated.npz").write_bytes((tmp_path / "good.npz").read_bytes()[:300])
    save_motions(tmp_path / "fps0.npz", good, np.zeros(6, int), ["warm_up"], SK, 20)
    z = dict(np.load(tmp_path / "fps0.npz"))
    z["fps"] = np.array(0.0)
    np.savez(tmp_path / "fps0.npz", **z)
    (tmp_path / "text.npy").write_text("not an array\n")
    write_bvh(tmp_path / "clip.bvh", good[0], SK, 20)
    (tmp_path / "clip_as.npy").write_bytes((tmp_path / "clip.bvh").read_bytes())
    (tmp_path / "frametime0.bvh").write_text(
        (tmp_path / "clip.bvh").read_text().replace("Frame Time: 0.05", "Frame Time: 0")
    )
    (tmp_path / "binary.yaml").write_bytes(b"\x00\xff\xfe" * 20)
    (tmp_path / "self.yaml").write_text("base: self.yaml\n")
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "a_folder").mkdir()
    (tmp_path / "existing.npz").write_bytes((tmp_path / "good.npz").read_bytes())
    save_motions(tmp_path / "mm.npz", good * 1000, labels, names, SK, 20)
    for name, arr in [("complex", np.zeros((5, 24, 3), complex)), ("huge", np.full((5, 24, 3), 1e300))]:
        d = tmp_path / name
        d.mkdir()
        np.save(d / "c.npy", arr)
        (d / "labels.csv").write_text("file,action\nc.npy,walk\n")
        (d / "skeleton.json").write_text('{"name": "smpl24"}')
    return f


TINY = str(ROOT / "configs" / "tiny" / "a2m.yaml")
CASES = [
    # (argv with {tmp}/{data}, what stderr must contain)
    (["data", "info", "{tmp}/truncated.npz"], "truncated.npz"),
    (["data", "convert", "{tmp}/truncated.npz", "--out", "{tmp}/bvh"], "truncated.npz"),
    (["render", "{tmp}/truncated.npz", "--out", "{tmp}/x.gif"], "truncated.npz"),
    (["sample", "--initial-pose", "{tmp}/truncated.npz", "--out", "{tmp}/existing.npz"], "truncated.npz"),
    (["evaluate", "--data", "{data}", "--samples", "{tmp}/truncated.npz", "--out", "{tmp}/r"], "truncated.npz"),
    (["render", "{tmp}/fps0.npz", "--out", "{tmp}/x.gif"], "fps must be a positive"),
    (["data", "convert", "{tmp}/fps0.npz", "--out", "{tmp}/bvh"], "fps must be a positive"),
    (["data", "convert", "{data}", "--out", "{tmp}/a_folder"], "a_folder"),
    (["data", "convert", "{data}", "--out", "{tmp}/a_file/x.npz"], "a_file"),
    (["render", "{tmp}/good.npz", "--out", "{tmp}/a_folder"], "a_folder"),
    (["render", "{tmp}/good.npz", "--out", "{tmp}/a_file/x.gif"], "a_file"),
    (["sample", "--out", "{tmp}/a_folder"], "a_folder"),
    (["sample", "--out", "{tmp}/a_file/x.npz"], "a_file"),
    (["sample", "--out", "{tmp}/x.npz", "--gif", "{tmp}/a_file/x.gif"], "a_file"),
    (["evaluate", "--data", "{data}", "--samples", "{tmp}/good.npz", "--out", "{tmp}/a_file/r"], "a_file"),
    (["sample", "--num", "0", "--out", "{tmp}/existing.npz"], "--num"),
    (["sample", "--num", "-1", "--out", "{tmp}/existing.npz"], "--num"),
    (["sample", "--length", "0", "--out", "{tmp}/existing.npz"], "--length"),
    (["sample", "--length", "-3", "--out", "{tmp}/existing.npz"], "--length"),
    (["sample", "--length", "100000000", "--out", "{tmp}/existing.npz"], "--length"),
    (["sample", "--num", "10000000", "--out", "{tmp}/existing.npz"], "--num"),
    (["sample", "--num", "50000", "--length", "100000", "--out", "{tmp}/existing.npz"], "GiB"),
    (["sample", "--seed", str(2**70), "--out", "{tmp}/existing.npz"], "--seed"),
    (
        ["sample", "--checkpoint", "humanact12", "--temperature", "-1", "--out", "{tmp}/existing.npz"],
        "temperature must be",
    ),
    (
        ["sample", "--local_temperature", "1", "--out", "{tmp}/existing.npz"],
        "the model's sampling options: --steps",
    ),  # GlocalNet's option, not the default flow model's
    (["sample", "--temperature", "-0.5", "--out", "{tmp}/existing.npz"], "temperature must be"),  # flow's range
    (["sample", "--guidance", "-1", "--out", "{tmp}/existing.npz"], "guidance"),
    (["sample", "--no-such-option", "1", "--out", "{tmp}/existing.npz"], "unrecognized"),
    (["render", "{tmp}/good.npz", "--out", "{tmp}/x.gif", "--max", "0"], "--max"),
    (["render", "{tmp}/good.npz", "--out", "{tmp}/x.gif", "--max", "-1"], "--max"),
    (["render", "{tmp}/good.npz", "--out", "{tmp}/x.gif", "--fps", "-5"], "--fps"),
    (["render", "{tmp}/good.npz", "--out", "{tmp}/x.png", "--every", "0"], "--every"),
    (["render", "{tmp}/good.npz", "--out", "{tmp}/x.gif", "--cols", "0"], "--cols"),
    (["train", "--config", "{tmp}/binary.yaml"], "binary.yaml"),
    (["train", "--config", "{tmp}/self.yaml"], "refers back to itself"),
    (["train", "--config", "{tmp}/a_folder"], "a_folder"),
    (
        ["train", "--config", TINY, "data.path={data}", "train.batch_size=0", "train.out_dir={tmp}/t"],
        "train.batch_size",
    ),
    (["train", "--config", TINY, "data.path={data}", "train.lr=nan", "train.out_dir={tmp}/t"], "train.lr"),
    (["train", "--config", TINY, "data.path={data}", "train.steps=0", "train.out_dir={tmp}/t"], "train.steps"),
    (["train", "--config", TINY, "data.path={data}", "data.length=100000", "train.out_dir={tmp}/t"], "data.length"),
    (["evaluate", "--data", "{data}", "--samples", "{tmp}/good.npz", "--reps", "0"], "--reps"),
    (["evaluate", "--data", "{data}", "--samples", "{tmp}/good.npz", "--reps", "-2"], "--reps"),
    (["evaluate", "--data", "{data}", "--samples", "{tmp}/mm.npz"], "millimetres"),
    (
        ["evaluate", "--data", "{data}", "--samples", "{tmp}/good.npz", "--evaluator", "{tmp}/gru_evaluator.tar"],
        "gru_evaluator.tar: no such evaluator",
    ),
    (["data", "info", "{tmp}/frametime0.bvh"], "Frame Time"),
    (["data", "info", "{tmp}/text.npy"], "not a .npy array file"),
    (["data", "info", "{tmp}/clip_as.npy"], "not a .npy array file"),
    (["data", "convert", "{tmp}/clip.bvh", "--out", "{tmp}/y.bvh"], "not a conversion"),
    (["data", "convert", "{data}", "--out", "{tmp}/x.npz", "--length", "-5"], "--length"),
    (["data", "convert", "{tmp}/complex", "--out", "{tmp}/x.npz"], "real numbers"),
    (["data", "convert", "{tmp}/huge", "--out", "{tmp}/x.npz"], "beyond float32"),
    (["sample", "--action", "fly", "--out", "{tmp}/existing.npz"], "unknown action 'fly'"),
    (["sample", "--initial-pose", "{tmp}/mm.npz", "--out", "{tmp}/existing.npz"], "other units"),
]


@pytest.mark.parametrize("argv, match", CASES, ids=[" ".join(a[:2]) + f" {i}" for i, (a, _) in enumerate(CASES)])
def test_bad_input_gets_one_line(files, capsys, argv, match):
    argv = [a.format(tmp=files["tmp"], data=files["data"]) for a in argv]
    before = {p: p.read_bytes() for p in files["tmp"].rglob("*") if p.is_file()}
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("motiongen: error:"), err
    assert match in err, err
    assert "Traceback" not in err
    for p, b in before.items():
        assert p.read_bytes() == b, f"{p} changed"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_output_folder(files, capsys):
    ro = files["tmp"] / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["sample", "--out", str(ro / "x.npz")]) == 1
        assert "not writable" in capsys.readouterr().err
    finally:
        ro.chmod(0o700)


def test_data_path_may_be_the_folder_of_datasets(files, monkeypatch, capsys):
    """MOTIONGEN_DATA is the folder holding humanact12/ (as the README says): evaluate finds it."""
    root = files["tmp"] / "datasets"
    root.mkdir()
    (root / "humanact12").symlink_to(files["data"])
    monkeypatch.setenv("MOTIONGEN_DATA", str(root))
    assert main(["evaluate", "--samples", str(files["tmp"] / "good.npz"), "--reps", "1", "--no-mmd", "--quiet"]) == 0
    assert "Real data" in capsys.readouterr().out
