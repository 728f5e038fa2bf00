"""Video data and 2D poses: readers, the persons' split, MediaPipe poses (offline, cached, flagged),
the 2D skeleton in the motion format, 3D -> 2D projection, and bad input."""

import os
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from motiongen.cli import main
from motiongen.data import load_motions, save_motions
from motiongen.data.poses2d import fill_missing, plausible
from motiongen.data.video import WEIZMANN_TEST_PERSONS, VideoDataset, read_frames, read_weizmann, weizmann_persons
from motiongen.errors import MotionGenError
from motiongen.skeleton import Skeleton, get_skeleton
from motiongen.skeleton.projection import project_to_2d

MP = get_skeleton("mediapipe15")
try:
    import mediapipe  # noqa: F401

    HAVE_MP = True
except ImportError:
    HAVE_MP = False
needs_mp = pytest.mark.skipif(not HAVE_MP, reason="the video extra (mediapipe) is not installed")


def one_line_error(capsys, needle=""):
    err = capsys.readouterr().err.strip().splitlines()
    assert err and err[-1].startswith("motiongen: error:") and "internal error" not in err[-1], err
    assert needle in err[-1], err[-1]
    return err[-1]


def frames(T=6, H=48, W=40, seed=0):
    return np.random.default_rng(seed).integers(0, 255, (T, H, W, 3)).astype(np.uint8)


# ---- readers -------------------------------------------------------------------------------------
def test_a_frame_folder_a_video_file_and_a_strip_read_back(tmp_path):
    f = frames()
    d = tmp_path / "frames"
    d.mkdir()
    for t, x in enumerate(f):
        iio.imwrite(d / f"{t:03d}.png", x)
    got, _ = read_frames(d)
    assert np.array_equal(got, f)
    strip = np.concatenate(list(frames(5, 64, 64)), 1)
    iio.imwrite(tmp_path / "strip.png", strip)
    got, fps = read_frames(tmp_path / "strip.png")
    assert got.shape == (5, 64, 64, 3) and fps == 25
    iio.imwrite(tmp_path / "v.mp4", frames(8, 64, 64), fps=10, codec="libx264")
    got, fps = read_frames(tmp_path / "v.mp4")
    assert got.shape[1:] == (64, 64, 3) and len(got) == 8 and fps == 10


def test_bad_video_inputs_are_one_line(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    iio.imwrite(mixed / "a.png", frames(1, 32, 32)[0])
    iio.imwrite(mixed / "b.png", frames(1, 40, 32)[0])
    (tmp_path / "broken.mp4").write_bytes(b"\x00\x01 not a video" * 50)
    (tmp_path / "text.png").write_text("not an image")
    cases = [("empty", "no frames"), ("mixed", "mixed sizes"), ("broken.mp4", "cannot decode"),
             ("text.png", "not a readable image"), ("nothing.avi", "no such")]  # fmt: skip
    for name, needle in cases:
        before = sorted(p.name for p in tmp_path.rglob("*"))
        assert main(["video", "poses", str(tmp_path / name), "--out", str(tmp_path / "p.npz")]) == 1
        one_line_error(capsys, needle)
        assert sorted(p.name for p in tmp_path.rglob("*")) == before


@needs_mp
def test_an_image_with_no_person_is_refused(tmp_path, capsys):
    iio.imwrite(tmp_path / "wall.png", np.full((64, 64, 3), 128, np.uint8))
    assert main(["video", "poses", str(tmp_path / "wall.png"), "--out", str(tmp_path / "p.npz")]) == 1
    one_line_error(capsys, "no plausible pose")
    assert not (tmp_path / "p.npz").exists()


# ---- poses ---------------------------------------------------------------------------------------
def test_missing_frames_are_filled_between_neighbours_and_flagged():
    p = np.zeros((5, 15, 3), np.float32)
    p[0, :, 0], p[4, :, 0] = 10, 30
    det = np.array([True, False, False, False, True])
    f = fill_missing(p, det)
    assert np.allclose(f[:, 0, 0], [10, 15, 20, 25, 30]) and (f[..., 2] == 0).all()


def test_a_pose_far_off_the_frame_is_not_a_detection():
    p = np.full((2, 15, 3), 32.0, np.float32)
    p[1, :8, 1] = 150  # pelvis and half the body far below a 64-pixel frame
    assert plausible(p, 64, 64, 0.1).tolist() == [True, False]


def test_the_2d_skeleton_rides_in_the_motion_format(tmp_path, capsys):
    x = np.zeros((1, 5, 15, 3), np.float32)
    x[..., :2] = np.random.default_rng(0).uniform(0, 64, (1, 5, 15, 2))
    save_motions(tmp_path / "p.npz", x, [0], ["wave1"], MP, 25, extra={"detected": np.ones((1, 5), bool)})
    mf = load_motions(tmp_path / "p.npz")
    assert mf.skeleton.dims == 2 and mf.skeleton.name == "mediapipe15" and np.allclose(mf.motion, x)
    assert main(["render", str(tmp_path / "p.npz"), "--out", str(tmp_path / "p.png")]) == 0
    x[..., 2] = 1.0  # a 2D file whose third coordinate is not 0
    np.savez(tmp_path / "bad.npz", **{**dict(np.load(tmp_path / "p.npz")), "motion": x})
    assert main(["render", str(tmp_path / "bad.npz"), "--out", str(tmp_path / "b.png")]) == 1
    one_line_error(capsys, "third coordinate")


# ---- 3D -> 2D ------------------------------------------------------------------------------------
@pytest.mark.parametrize("checkpoint", ["humanact12", "cmu"])
def test_projection_puts_a_standing_body_upright_in_the_frame(checkpoint):
    from motiongen.api import load_pretrained

    gen = load_pretrained(checkpoint)
    x = gen.sample(["walk" if checkpoint == "humanact12" else "Walk"], length=20, seed=0)[0]
    p = project_to_2d(x, gen.skeleton)
    assert p.shape == (20, 15, 3) and (p[..., 2] == 0).all()
    head, ankles = p[:, 8, 1], p[:, 5:7, 1].mean(1)
    assert (head < ankles).all()  # y points down: the head above the feet
    height = float(np.median(ankles - head))
    assert 25 < height < 50 and abs(p[0, 0, 0] - 32) < 1e-4


def test_a_skeleton_without_a_mapping_is_refused(tmp_path, capsys):
    custom = Skeleton.from_dict({"name": "rig3", "joint_names": ["a", "b", "c"], "parents": [-1, 0, 1]})
    save_motions(tmp_path / "m.npz", np.zeros((1, 4, 3, 3)), [0], ["x"], custom, 20)
    assert main(["video", "project", str(tmp_path / "m.npz"), "--out", str(tmp_path / "p.npz")]) == 1
    one_line_error(capsys, "no mapping")
    x = np.zeros((1, 4, 15, 3), np.float32)
    save_motions(tmp_path / "2d.npz", x, [0], ["x"], MP, 25)
    assert main(["video", "project", str(tmp_path / "2d.npz"), "--out", str(tmp_path / "p.npz")]) == 1
    one_line_error(capsys, "already 2D")


# ---- the real video ------------------------------------------------------------------------------
@pytest.mark.realdata
def test_weizmann_reads_with_every_clip_assigned_a_person(real_data):
    ds = read_weizmann(real_data / "weizmann")
    assert len(ds) == 36 and int(ds.lengths.sum()) == 2645 and ds.frame_size == (64, 64)
    table = weizmann_persons()
    assert set(Path(f).name for f in ds.files) == set(table)
    test, train = ds.split("test"), ds.split("train")
    assert len(set(test.persons)) >= 3 and not set(test.persons) & set(train.persons)
    assert set(test.persons) == set(WEIZMANN_TEST_PERSONS) and len(test) + len(train) == 36
    for k in (0, 1):  # the validation folds inside the training persons: disjoint halves, no test person
        val, fit = set(ds.split(f"val-fold{k}").persons), set(ds.split(f"train-fold{k}").persons)
        assert val and fit and not val & fit and val | fit == set(train.persons)
    assert set(ds.split("val-fold0").persons) == set(ds.split("train-fold1").persons)
    assert [VideoDataset.trained_on(s) for s in ("test", "val-fold1")] == ["train", "train-fold1"]
    with pytest.raises(MotionGenError, match="not one a model is measured on"):
        VideoDataset.trained_on("train")
    with pytest.raises(MotionGenError, match="split 'fold2'"):
        ds.split("fold2")
    with pytest.raises(MotionGenError, match="no clip of persons p99"):
        train.persons_subset(["p99"])


@pytest.mark.realdata
@needs_mp
def test_poses_of_a_real_clip_are_cached_and_survive_a_larger_noisy_canvas(real_data, tmp_path, capsys):
    clip = real_data / "weizmann" / "wave1_18.png"
    out = tmp_path / "p.npz"
    t = time.perf_counter()
    assert main(["video", "poses", str(clip), "--out", str(out), "--action", "wave1"]) == 0
    cold = time.perf_counter() - t
    mf, z = load_motions(out), np.load(out)
    assert mf.skeleton.name == "mediapipe15" and z["detected"].mean() > 0.9 and mf.action_names == ["wave1"]
    os.remove(out)
    t = time.perf_counter()
    assert main(["video", "poses", str(clip), "--out", str(out)]) == 0
    assert time.perf_counter() - t < cold / 3  # from the cache
    assert np.array_equal(load_motions(out).motion, mf.motion)
    # the same frames inside a 160x120 canvas of noise (a video of another size and background)
    f, _ = read_frames(clip)
    rng = np.random.default_rng(0)
    big = (0.5 * rng.integers(0, 255, (len(f), 120, 160, 3)) + 50).astype(np.uint8)
    big[:, 30:94, 50:114] = f
    frames_dir = tmp_path / "big"
    frames_dir.mkdir()
    for i, x in enumerate(big):
        iio.imwrite(frames_dir / f"{i:04d}.png", x)
    assert main(["video", "poses", str(frames_dir), "--out", str(tmp_path / "big.npz")]) == 0
    b, zb = load_motions(tmp_path / "big.npz").motion[0], np.load(tmp_path / "big.npz")
    ok = z["detected"][0] & zb["detected"][0]
    err = np.linalg.norm(b[ok, :, :2] - [50, 30] - mf.motion[0][ok, :, :2], axis=-1)
    assert ok.mean() > 0.9 and np.median(err) < 1.5, np.median(err)


@pytest.mark.realdata
@needs_mp
def test_the_video_command_makes_a_held_out_person_move(real_data, tmp_path, capsys):
    """`motiongen video` end to end with the shipped models: a held-out person's frame, 3x larger
    on a noisy canvas, is found, cropped and driven by the GPDM; the video, GIF and poses file are
    written; with `--mirror-average` the frames differ from the plain ones, and the person moves."""
    f, _ = read_frames(real_data / "weizmann" / "wave1_18.png")  # p02: a held-out person
    rng = np.random.default_rng(0)
    big = (0.5 * rng.integers(0, 255, (240, 300, 3)) + 50).astype(np.uint8)
    big[20:212, 50:242] = f[10].repeat(3, 0).repeat(3, 1)
    iio.imwrite(tmp_path / "person.png", big)
    outs = {}
    for name, extra in (("plain", []), ("avg", ["--mirror-average"])):
        out = tmp_path / f"{name}.mp4"
        argv = ["video", "--image", str(tmp_path / "person.png"), "--action", "wave1", "--length", "12",
                "--out", str(out), *extra]  # fmt: skip
        assert main(argv + (["--gif", str(tmp_path / "v.gif")] if name == "plain" else [])) == 0
        log = capsys.readouterr().out
        assert "person" in log.lower() and out.exists()
        outs[name] = read_frames(out)[0]
    assert (tmp_path / "v.gif").exists() and load_motions(tmp_path / "plain_poses.npz").motion.shape[1] == 12
    plain, avg = outs["plain"].astype(float), outs["avg"].astype(float)
    assert plain.shape == avg.shape and len(plain) == 12
    assert np.abs(plain - avg).mean() > 0.1  # the averaged frames are another video
    assert np.abs(np.diff(plain, axis=0)).mean() > 0.5  # the person moves from frame to frame
