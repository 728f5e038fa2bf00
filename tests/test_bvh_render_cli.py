import subprocess
import sys

import bvhio
import imageio.v2 as imageio
import numpy as np
import pytest

from conftest import random_motion
from motiongen.cli import main
from motiongen.data import load_dataset, save_motions
from motiongen.data.bvh import read_bvh, read_bvh_skeleton, write_bvh
from motiongen.errors import MotionGenError
from motiongen.render import render_file
from motiongen.skeleton import get_skeleton


def bvhio_positions(path, joint_names):
    """World positions (T, J, 3) as the bvhio library computes them, in `joint_names` order."""
    root = bvhio.readAsHierarchy(str(path))
    layout = [j for j, _, _ in root.layout()]
    index = [[j.Name for j in layout].index(n) for n in joint_names]
    out = []
    for t in range(root.getKeyframeRange()[1] + 1):
        root.loadPose(t)
        out.append(np.array([list(j.PositionWorld) for j in layout])[index])
    return np.stack(out)


@pytest.mark.parametrize("name", ["smpl24", "cmu20"])
def test_bvh_roundtrip_through_bvhio(tmp_path, name):
    sk = get_skeleton(name)
    x = random_motion(name, 15, 3)
    write_bvh(tmp_path / "m.bvh", x, sk, 20)
    assert np.abs(bvhio_positions(tmp_path / "m.bvh", sk.joint_names) - x).max() < 1e-3
    y, s, fps = read_bvh(tmp_path / "m.bvh")
    assert fps == pytest.approx(20) and s.num_joints == sk.num_joints
    assert np.abs(y[:, [s.joint_names.index(n) for n in sk.joint_names]] - x).max() < 1e-4
    assert read_bvh_skeleton(tmp_path / "m.bvh", recognise=False).mirror_pairs  # left/right guessed from names


@pytest.mark.parametrize("name", ["smpl24", "cmu20"])
def test_convert_round_trips_a_motion_file_through_bvh(tmp_path, name):
    """npz -> BVH -> npz gives back the same array: a known skeleton is recognised by its joint
    names and hierarchy and read back in its own joint order, with its name."""
    from motiongen.data import load_motions

    sk = get_skeleton(name)
    motion = np.stack([random_motion(name, 12, s) for s in range(3)])
    save_motions(tmp_path / "m.npz", motion, np.array([0, 1, 1]), ["jump", "sit"], sk, 20)
    assert main(["data", "convert", str(tmp_path / "m.npz"), "--out", str(tmp_path / "bvh")]) == 0
    assert main(["data", "convert", str(tmp_path / "bvh"), "--out", str(tmp_path / "back.npz")]) == 0
    back = load_motions(tmp_path / "back.npz")
    assert back.skeleton.name == name and back.skeleton.joint_names == sk.joint_names
    assert np.abs(back.motion - motion).max() < 1e-3  # within 1 mm
    assert [back.action_names[a] for a in back.action] == ["jump", "sit", "sit"]
    one = tmp_path / "one.npz"
    save_motions(one, motion[:1], np.array([0]), ["jump"], sk, 20)
    assert main(["data", "convert", str(one), "--out", str(tmp_path / "one.bvh")]) == 0
    x, s, fps = read_bvh(tmp_path / "one.bvh")
    assert s == sk and fps == pytest.approx(20) and np.abs(x - motion[0]).max() < 1e-3
    # a hierarchy that is not a known skeleton's keeps the file's order and name
    f = tmp_path / "one.bvh"
    f.write_text(f.read_text().replace("left_elbow", "elbow_L"))
    assert read_bvh(f)[1].name == "one"


def test_malformed_bvh(tmp_path):
    f = tmp_path / "bad.bvh"
    f.write_text("HIERARCHY\nROOT hips\n{\n  OFFSET 0 0\n}\n")
    with pytest.raises(MotionGenError, match=r"bad.bvh: malformed BVH"):
        read_bvh(f)
    write_bvh(f, random_motion("cmu20", 5, 0), get_skeleton("cmu20"), 12)
    lines = f.read_text().splitlines()
    f.write_text("\n".join(lines[:-2]))  # frames missing
    with pytest.raises(MotionGenError, match="bad.bvh"):
        read_bvh(f)


def test_bvh_folder_dataset(tmp_path):
    sk = get_skeleton("cmu20")
    for i in range(3):
        write_bvh(tmp_path / f"c{i}.bvh", random_motion("cmu20", 10 + i, i), sk, 30)
    (tmp_path / "labels.csv").write_text("file,action\nc0.bvh,run\nc1.bvh,walk\nc2.bvh,run\n")
    ds = load_dataset(tmp_path, format="bvh")
    assert len(ds) == 3 and ds.action_names == ["run", "walk"] and ds.fps == pytest.approx(30)


def test_render_outputs(tmp_path):
    sk = get_skeleton("smpl24")
    ms = [random_motion("smpl24", 12, i) for i in range(3)]
    for ext in ("gif", "mp4", "png"):
        out = render_file(ms, sk, tmp_path / f"r.{ext}", fps=20, titles=["a", "b", "c"], every=4)
        assert out.stat().st_size > 1000
    frames = imageio.mimread(tmp_path / "r.gif")
    assert len(frames) == 12
    assert frames[0].std() > 1  # not blank
    strip = imageio.imread(tmp_path / "r.png")
    assert strip.shape[:2] == (3 * 160, 3 * 160)  # 3 motions x 3 frames (every 4th of 12)
    with pytest.raises(MotionGenError, match="unknown output type"):
        render_file(ms, sk, tmp_path / "r.avi", fps=20)


def test_cli_info_convert_render(humanact12_dir, tmp_path, capsys):
    assert main(["data", "info", str(humanact12_dir)]) == 0
    out = capsys.readouterr().out
    assert "clips: 9" in out and "sit" in out and "smpl24" in out
    npz = tmp_path / "h.npz"
    assert main(["data", "convert", str(humanact12_dir), "--out", str(npz), "--length", "20"]) == 0
    assert main(["render", str(npz), "--out", str(tmp_path / "h.gif"), "--max", "2"]) == 0
    assert main(["data", "convert", str(npz), "--out", str(tmp_path / "bvh")]) == 0
    assert len(list((tmp_path / "bvh").glob("*.bvh"))) == 9
    assert main(["data", "info", str(tmp_path / "bvh")]) == 0


def test_cli_errors_are_one_line(tmp_path):
    np.save(tmp_path / "P01G01R01F0001T0010A0101.npy", np.zeros((5, 7, 3)))
    r = subprocess.run(
        [sys.executable, "-m", "motiongen", "data", "info", str(tmp_path)], capture_output=True, text=True
    )
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "P01G01R01F0001T0010A0101.npy" in r.stderr
    r = subprocess.run([sys.executable, "-m", "motiongen", "data", "info", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--skip-bad" in r.stdout


def test_render_cli_rejects_bad_index(tmp_path):
    save_motions(tmp_path / "m.npz", np.zeros((1, 4, 20, 3)), [0], ["x"], get_skeleton("cmu20"), 12)
    assert main(["render", str(tmp_path / "m.npz"), "--out", str(tmp_path / "x.gif"), "--index", "3"]) == 1
