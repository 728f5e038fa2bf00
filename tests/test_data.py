import numpy as np
import pytest
import torch

from conftest import random_motion
from motiongen.data import load_dataset, load_motions, save_motions
from motiongen.data.transforms import NormStats, crop_or_pad, mirror, prepare_clip, root_offset
from motiongen.errors import MotionGenError
from motiongen.skeleton import get_skeleton


def test_humanact12_reader(humanact12_dir):
    ds = load_dataset(humanact12_dir)
    assert len(ds) == 9 and ds.num_classes == 12 and ds.skeleton.name == "smpl24"
    counts = ds.class_counts()
    assert counts[0] == 3 and counts[1] == 3 and counts[6] == 3 and counts.sum() == 9
    assert ds.num_frames == 3 * (30 + 47 + 64)
    assert ds.clips[0].dtype == np.float32 and ds.fps == 20
    assert ds.action_index("sit") == 6 and ds.action_index("Turn steering wheel") == 8
    with pytest.raises(MotionGenError, match="unknown action 'fly'"):
        ds.action_index("fly")


def test_humanact12_sub_actions_are_read_from_the_names_and_kept_by_subsets(humanact12_dir):
    ds = load_dataset(humanact12_dir)
    assert ds.subaction_names == ["0101", "0203", "0702"] and ds.subaction_parents == [0, 1, 6]
    assert [ds.subaction_names[s] for s in ds.subactions] == [n[-4:] for n in ds.names]
    assert ds.facts()["subactions"][1] == {"name": "0203", "action": 1, "clips": 3}
    sub = ds.subset([8, 3])
    assert (
        list(sub.subactions) == list(ds.subactions[[8, 3]]) and sum(s["clips"] for s in sub.facts()["subactions"]) == 2
    )
    batch = ds.batcher(20, 1.0, False, 0)(0, 6)
    assert torch.equal(torch.as_tensor(ds.subaction_parents)[batch["subaction"]], batch["action"])
    with pytest.raises(MotionGenError, match="sub-action labels do not match"):
        type(ds)(ds.clips, ds.actions, ds.action_names, ds.skeleton, ds.fps, subactions=ds.subactions[::-1],
                 subaction_names=ds.subaction_names, subaction_parents=ds.subaction_parents)  # fmt: skip
    with pytest.raises(MotionGenError, match="sub-action labels do not match"):
        type(ds)(ds.clips, ds.actions, ds.action_names, ds.skeleton, ds.fps, subactions=ds.subactions + 5,
                 subaction_names=ds.subaction_names, subaction_parents=ds.subaction_parents)  # fmt: skip


def test_cmu_reader(cmu_dir):
    ds = load_dataset(cmu_dir)
    assert ds.skeleton.name == "cmu20" and ds.num_classes == 8 and ds.fps == 12
    assert list(ds.class_counts()) == [2, 0, 1, 0, 0, 0, 0, 1]


def test_cmu_missing_file_and_skip(cmu_dir):
    (cmu_dir / "01_01.npy").unlink()
    with pytest.raises(MotionGenError, match=r"pose_clip.csv: line 3: file 01_01.npy is missing"):
        load_dataset(cmu_dir)
    ds = load_dataset(cmu_dir, skip_bad=True)
    assert len(ds) == 3 and len(ds.skipped) == 1


def test_motion_folder(tmp_path):
    d = tmp_path / "mine"
    d.mkdir()
    (d / "skeleton.json").write_text('{"name": "cmu20", "fps": 30}')
    rows = ["file,action"]
    for i, a in enumerate(["wave", "kick", "wave"]):
        np.save(d / f"c{i}.npy", random_motion("cmu20", 20, i))
        rows.append(f"c{i}.npy,{a}")
    (d / "labels.csv").write_text("\n".join(rows))
    ds = load_dataset(d)
    assert ds.action_names == ["kick", "wave"] and list(ds.actions) == [1, 0, 1] and ds.fps == 30
    # a full custom skeleton file works too
    get_skeleton("cmu20").save_json(d / "skeleton.json")
    assert load_dataset(d).skeleton.num_joints == 20


@pytest.mark.parametrize(
    "bad,match",
    [
        ("truncated", "not a readable .npy array"),
        ("pickle", "not a readable .npy array"),
        ("nan", "contains NaN or Inf"),
        ("joints", "has 20 joints, the skeleton has 24"),
        ("shape", "expected shape"),
    ],
)
def test_bad_clips_name_the_file(humanact12_dir, bad, match):
    f = sorted(humanact12_dir.glob("*.npy"))[4]
    if bad == "truncated":
        f.write_bytes(f.read_bytes()[:100])
    elif bad == "pickle":
        np.save(f, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    elif bad == "nan":
        x = np.load(f)
        x[3, 2, 1] = np.nan
        np.save(f, x)
    elif bad == "joints":
        np.save(f, np.zeros((10, 20, 3)))
    elif bad == "shape":
        np.save(f, np.zeros((10, 72)))
    with pytest.raises(MotionGenError, match=match) as e:
        load_dataset(humanact12_dir)
    assert f.name in str(e.value) and "\n" not in str(e.value)
    ds = load_dataset(humanact12_dir, skip_bad=True)
    assert len(ds) == 8 and len(ds.skipped) == 1 and f.name in ds.skipped[0][0]


def test_empty_and_unknown_folders(tmp_path):
    with pytest.raises(MotionGenError, match="empty"):
        load_dataset(tmp_path)
    (tmp_path / "x.txt").write_text("hi")
    with pytest.raises(MotionGenError, match="not a recognised dataset"):
        load_dataset(tmp_path)
    with pytest.raises(MotionGenError, match="no such file"):
        load_dataset(tmp_path / "missing")


def test_crop_pad_root_offset():
    rng = np.random.default_rng(0)
    x = np.arange(10 * 2 * 3, dtype=np.float32).reshape(10, 2, 3)
    w = crop_or_pad(x, 4, rng)
    assert w.shape == (4, 2, 3) and any(np.array_equal(w, x[s : s + 4]) for s in range(7))
    p = crop_or_pad(x[:3], 5, rng)
    assert np.array_equal(p[3], x[2]) and np.array_equal(p[4], x[2])
    r = root_offset(x)
    assert np.allclose(r[0, 0], 0) and np.allclose(r[5] - r[0], x[5] - x[0])
    c = prepare_clip(x, 4, rng, scale=0.5)
    assert np.allclose(c[0, 0], 0)


def test_chained_windows_run_on_into_clips_of_the_same_action():
    """Past a clip's end a chained window blends into a same-action clip whose start is nearest:
    no frame repeats the last pose, the transition is continuous, the next clip's own motion
    follows, and the rng draws of unchained batches are untouched."""
    from motiongen.data.batching import WindowBatcher, chain_successors

    sk = get_skeleton("smpl24")
    clips = [random_motion("smpl24", T, seed=i) + [0, 0, i] for i, T in enumerate([5, 7, 6, 30])]
    actions = np.array([0, 0, 1, 1])
    succ = chain_successors(clips, actions, sk.root, k=2)
    assert all(set(s) <= set(np.flatnonzero(actions == actions[i])) for i, s in enumerate(succ))
    chained = WindowBatcher(clips, actions, sk, 20, 1.0, 0.0, seed=0, pad_mask=True, chain_clips=True, chain_blend=3)
    b = chained(0, 16)
    x, a = b["motion"].numpy(), b["action"].numpy()
    assert b["mask"].all() and x.shape == (16, 20, 24, 3)
    step = np.linalg.norm(np.diff(x, axis=1), axis=-1).mean(-1)  # (B, T-1)
    short = a == 0  # classes 0's clips are 5-7 frames: every window of 20 crosses at least two junctions
    assert (step[short] > 1e-6).all()  # never a held pose
    jumps = np.linalg.norm(x[:, :, sk.root] - np.roll(x[:, :, sk.root], 1, axis=1), axis=-1)[:, 1:]
    assert jumps.max() < 1.0  # the clips sit 1 m apart: each chained clip was moved to the last one's end
    plain = WindowBatcher(clips, actions, sk, 20, 1.0, 0.0, seed=0, pad_mask=True)(0, 16)
    assert np.array_equal(plain["action"].numpy(), a)  # same clips drawn
    assert (~plain["mask"][short]).any()


def test_inner_starts_begin_windows_inside_short_clips_and_mask_past_their_end():
    """With inner_starts 1 every window starts at some frame of its clip (short clips too), at
    least INNER_MIN_FRAMES before its end, root-offset there, its mask the clip's frames left; at 0
    the batches are the ones drawn without the option; without pad_mask it is refused."""
    from motiongen.data.batching import INNER_MIN_FRAMES, WindowBatcher
    from motiongen.data.transforms import root_offset

    sk = get_skeleton("smpl24")
    clips = [random_motion("smpl24", T, seed=i) for i, T in enumerate([12, 30, 50])]
    actions = np.array([0, 1, 2])
    b = WindowBatcher(clips, actions, sk, 20, 1.0, 0.0, seed=0, pad_mask=True, inner_starts=1.0)(0, 64)
    x, a, mask = b["motion"].numpy(), b["action"].numpy(), b["mask"].numpy()
    starts = []
    for w, i, m in zip(x, a, mask):
        own = int(m.sum())
        assert m[:own].all() and own >= INNER_MIN_FRAMES
        found = [
            s
            for s in range(len(clips[i]) - own + 1)
            if np.allclose(root_offset(clips[i][s : s + own], sk.root), w[:own], atol=1e-5)
        ]
        assert found, "the window is a stretch of its clip"
        assert own == min(20, len(clips[i]) - found[0])
        starts.append((i, found[0]))
    assert any(s > 0 for i, s in starts if i == 0)  # the 12-frame clip starts inside itself too
    plain = WindowBatcher(clips, actions, sk, 20, 1.0, 0.0, seed=0, pad_mask=True)(3, 16)
    zero = WindowBatcher(clips, actions, sk, 20, 1.0, 0.0, seed=0, pad_mask=True, inner_starts=0.0)(3, 16)
    assert all(np.array_equal(plain[k].numpy(), zero[k].numpy()) for k in plain)
    with pytest.raises(MotionGenError, match="inner_starts"):
        WindowBatcher(clips, actions, sk, 20, 1.0, 0.0, seed=0, inner_starts=0.5)


def test_mirror_is_an_involution_and_swaps_sides():
    sk = get_skeleton("smpl24")
    x = random_motion("smpl24", 5, 0)
    m = mirror(x, sk)
    assert np.allclose(mirror(m, sk), x)
    assert np.allclose(m[:, 1, 0], -x[:, 2, 0])  # left hip <- mirrored right hip


def test_norm_stats():
    clips = [random_motion("cmu20", 30, i) for i in range(3)]
    st = NormStats.fit(clips)
    z = st.normalize(np.concatenate([root_offset(c) for c in clips]))
    assert np.allclose(z.mean(0), 0, atol=1e-4) and np.allclose(z.std(0)[1:], 1, atol=1e-3)
    assert np.allclose(st.denormalize(st.normalize(clips[0])), clips[0], atol=1e-4)


def test_motion_file_roundtrip_and_validation(tmp_path):
    sk = get_skeleton("smpl24")
    m = np.stack([random_motion("smpl24", 12, i) for i in range(3)])
    f = tmp_path / "m.npz"
    save_motions(f, m, [0, 2, 1], ["a", "b", "c"], sk, 20, lengths=[12, 5, 12])
    mf = load_motions(f)
    assert np.allclose(mf.motion, m) and list(mf.action) == [0, 2, 1] and mf.skeleton == sk
    assert list(mf.lengths) == [12, 5, 12] and mf.fps == 20
    with pytest.raises(MotionGenError, match="expected 20"):
        load_motions(f, skeleton=get_skeleton("cmu20"))
    save_motions(f, m, [0, 5, 1], ["a", "b", "c"], sk, 20)
    with pytest.raises(MotionGenError, match="action index 5 is outside"):
        load_motions(f)
    m[1, 3, 2, 0] = np.inf
    with pytest.raises(MotionGenError, match="NaN or Inf"):  # never written
        save_motions(f, m, [0, 1, 1], ["a", "b", "c"], sk, 20)
    save_motions(f, np.zeros_like(m), [0, 1, 1], ["a", "b", "c"], sk, 20)
    np.savez(f, **{**dict(np.load(f)), "motion": m})  # nor read, when another program wrote it
    with pytest.raises(MotionGenError, match="NaN or Inf"):
        load_motions(f)
    f.write_bytes(b"garbage")
    with pytest.raises(MotionGenError, match="not a readable .npz"):
        load_motions(f)


def test_motion_file_refuses_pickles(tmp_path):
    f = tmp_path / "evil.npz"
    np.savez(f, motion=np.array([object()], dtype=object), action=np.zeros(1))
    with pytest.raises(MotionGenError, match="evil.npz"):
        load_motions(f)


def test_custom_skeleton_travels_in_motion_file(tmp_path):
    sk = get_skeleton("cmu20")
    from dataclasses import replace

    custom = replace(sk, name="my_rig")
    save_motions(tmp_path / "c.npz", np.zeros((1, 4, 20, 3)), [0], ["x"], custom, 30)
    assert load_motions(tmp_path / "c.npz").skeleton == custom


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    from motiongen.data.motionfile import atomic_write

    f = tmp_path / "keep.txt"
    f.write_text("old")

    def boom(tmp):
        open(tmp, "w").write("half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        atomic_write(f, boom)
    assert f.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["keep.txt"]
