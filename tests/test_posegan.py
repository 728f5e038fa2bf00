"""The pose-guided video GAN: pose maps, training through the one Trainer (AdversarialStep, exact
resume), checkpoints that record the video modality, and `motiongen video`'s bad input."""

import inspect
from pathlib import Path

import numpy as np
import pytest
import torch

from motiongen import DEFAULT_VIDEO_MODEL, demo, pipeline
from motiongen.cli import build_parser, main
from motiongen.data.video import VideoDataset
from motiongen.errors import MotionGenError
from motiongen.models.posegan import PoseGAN, PoseGANConfig, disc_mask, pose_maps
from motiongen.models.registry import load_checkpoint
from motiongen.skeleton import get_skeleton
from motiongen.training.run import resolve_config, train

ROOT = Path(__file__).resolve().parent.parent
MP = get_skeleton("mediapipe15")


def synthetic_video(n=3, T=8) -> VideoDataset:
    rng = np.random.default_rng(0)
    clips = [rng.integers(0, 255, (T, 64, 64, 3)).astype(np.uint8) for _ in range(n)]
    poses = [np.concatenate([rng.uniform(10, 54, (T, 15, 2)), np.zeros((T, 15, 1))], -1).astype(np.float32)
             for _ in range(n)]  # fmt: skip
    detected = [np.ones(T, bool) for _ in range(n)]
    return VideoDataset(clips, np.arange(n) % 2, ["jack", "wave1"], [f"p{i}" for i in range(n)], 25.0,
                        [f"c{i}" for i in range(n)], "synthetic", poses=poses, detected=detected)  # fmt: skip


def assert_interrupted_resume_is_exact(a, cfg, ds) -> None:
    """Ctrl-C after step 3 (the trainer saves), then resume: the weights end equal to `a`'s, a
    model trained without the break (refits and refreshes before a saved step are not redone)."""
    from motiongen.training.trainer import HookBase

    class Kill(HookBase):
        def after_step(self, trainer, step, logs):
            if step == 3:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train(cfg, dataset=ds, quiet=True, extra_hooks=[Kill()])
    train(cfg, resume=cfg.train.out_dir, dataset=ds, quiet=True)
    b, _ = load_checkpoint(cfg.train.out_dir)
    for (k, x), y in zip(a.state_dict().items(), b.state_dict().values()):
        assert torch.equal(x, y), k


def test_pose_maps_peak_at_the_joints_and_along_the_bones():
    pose = torch.tensor([[[10.5, 20.5], [40.5, 20.5]]])
    m = pose_maps(pose, [(0, 1)], 64, 1.5, 1.0)
    assert m.shape == (1, 3, 64, 64)
    assert m[0, 0, 20, 10] == pytest.approx(1.0) and m[0, 1, 20, 40] == pytest.approx(1.0)
    assert m[0, 2, 20, 25] == pytest.approx(1.0) and m[0, 2, 30, 25] < 1e-6


@pytest.mark.parametrize("generator", ["resnet", "warp"])
def test_render_gives_frames_in_range(generator):
    m = PoseGAN(PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator=generator), MP.bones).eval()
    ref, pose = torch.rand(2, 3, 64, 64) * 2 - 1, torch.rand(2, 15, 2) * 64
    out = m.render(ref, pose, pose)
    assert out.shape == (2, 3, 64, 64) and out.abs().max() <= 1


def test_trains_saves_and_resumes_exactly(tmp_path):
    ds = synthetic_video()
    tiny = str(ROOT / "configs" / "tiny" / "posegan.yaml")
    cfg = resolve_config(tiny, [f"train.out_dir={tmp_path}/a"], None)
    train(cfg, dataset=ds, quiet=True)
    model, meta = load_checkpoint(tmp_path / "a" / "checkpoint")
    assert isinstance(model, PoseGAN) and meta["data"]["modality"] == "video" and meta["step"] == 4
    # the same run killed at step 2 and resumed ends with the same weights
    cfg2 = resolve_config(tiny, [f"train.out_dir={tmp_path}/b", "train.steps=2"], None)
    train(cfg2, dataset=ds, quiet=True)
    cfg3 = resolve_config(tiny, [f"train.out_dir={tmp_path}/b"], None)
    train(cfg3, resume=str(tmp_path / "b"), dataset=ds, quiet=True)
    b, _ = load_checkpoint(tmp_path / "b" / "checkpoint")
    for (k, x), y in zip(model.state_dict().items(), b.state_dict().values()):
        assert torch.equal(x, y), k


def test_a_video_model_is_not_a_motion_generator(tmp_path, capsys):
    ds = synthetic_video()
    cfg = resolve_config(str(ROOT / "configs" / "tiny" / "posegan.yaml"), [f"train.out_dir={tmp_path}/a"], None)
    train(cfg, dataset=ds, quiet=True)
    assert main(["sample", "--checkpoint", str(tmp_path / "a"), "--out", str(tmp_path / "s.npz")]) == 1
    assert "not a generator" in capsys.readouterr().err


def test_the_default_video_model_is_shipped_and_is_the_commands_default():
    model, meta = load_checkpoint(DEFAULT_VIDEO_MODEL)
    assert isinstance(model, PoseGAN) and model.config.limb_warp  # run 18's weights
    assert inspect.signature(pipeline.make_video).parameters["video_checkpoint"].default == DEFAULT_VIDEO_MODEL
    assert inspect.signature(demo.make_demo).parameters["video_checkpoint"].default == DEFAULT_VIDEO_MODEL
    assert build_parser().parse_args(["video", "--image", "x.png"]).checkpoint == DEFAULT_VIDEO_MODEL


def test_video_command_bad_input_is_one_line(tmp_path, capsys):
    import imageio.v3 as iio

    from motiongen.data import save_motions

    ds = synthetic_video()
    cfg = resolve_config(str(ROOT / "configs" / "tiny" / "posegan.yaml"), [f"train.out_dir={tmp_path}/g"], None)
    train(cfg, dataset=ds, quiet=True)
    gan = str(tmp_path / "g")
    iio.imwrite(tmp_path / "la.png", np.zeros((32, 32, 2), np.uint8))
    (tmp_path / "broken.png").write_bytes(b"not a png at all")
    save_motions(tmp_path / "3d.npz", np.zeros((1, 4, 24, 3)), [0], ["walk"], get_skeleton("smpl24"), 20)
    from motiongen.skeleton import Skeleton

    rig = Skeleton.from_dict({"name": "rig3", "joint_names": ["a", "b", "c"], "parents": [-1, 0, 1]})
    save_motions(tmp_path / "rig.npz", np.zeros((1, 4, 3, 3)), [0], ["x"], rig, 20)
    iio.imwrite(tmp_path / "ok.png", np.full((64, 64, 3), 100, np.uint8))
    cases = [
        (["--image", f"{tmp_path}/la.png", "--action", "jack"], "RGB"),
        (["--image", f"{tmp_path}/broken.png", "--action", "jack"], "not a readable image"),
        (["--image", f"{tmp_path}/none.png", "--action", "jack"], "no such image"),
        (["--image", f"{tmp_path}/ok.png", "--action", "fly"], "unknown action 'fly'"),
        (["--image", f"{tmp_path}/ok.png", "--poses", f"{tmp_path}/3d.npz"], "not the 2D joints"),
        (["--image", f"{tmp_path}/ok.png", "--motion", f"{tmp_path}/rig.npz"], "no mapping"),
        (["--image", f"{tmp_path}/ok.png"], "--action"),
        (["--image", f"{tmp_path}/ok.png", "--action", "jack"], "no person found"),
        (["--action", "jack"], "--image"),
        (["--image", f"{tmp_path}/ok.png", "--action", "jack", "--out", f"{tmp_path}/v.avi"], ".mp4 or .gif"),
    ]
    for argv, needle in cases:
        before = sorted(p.name for p in tmp_path.iterdir())
        assert main(["video", *argv, "--checkpoint", gan, "--out" if "--out" not in argv else "--seed",
                     f"{tmp_path}/v.mp4" if "--out" not in argv else "0"]) == 1, argv  # fmt: skip
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert err.startswith("motiongen: error:") and needle in err, (argv, err)
        assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_critic_learns_poses_and_drives_the_cross_space_terms(tmp_path):
    """The posenet critic (F + C) trains on real frames; a GAN with `critic` gets Eq. 12 and 15's
    terms, with gradients into its generator and none into the frozen critic."""
    from motiongen.models.posenet import PoseNet

    ds = synthetic_video()
    cfg = resolve_config(str(ROOT / "configs" / "tiny" / "posenet.yaml"), [f"train.out_dir={tmp_path}/f"], None)
    train(cfg, dataset=ds, quiet=True)
    critic, meta = load_checkpoint(tmp_path / "f")
    assert isinstance(critic, PoseNet) and meta["data"]["modality"] == "video"
    pose, logits = critic.forward_all(torch.rand(2, 3, 64, 64) * 2 - 1)
    assert pose.shape == (2, 15, 2) and (pose >= 0).all() and (pose <= 64).all() and logits.shape == (2, 3)
    gan_cfg = PoseGANConfig(filters=4, blocks=1, disc_filters=4, critic=str(tmp_path / "f"), pose_weight=1.0,
                            identity_weight=1.0)  # fmt: skip
    gan = PoseGAN(gan_cfg, MP.bones, 3)
    batch = ds.batcher(0, 1.0, False, 0)(0, 2)
    losses = gan.generator_losses(batch, gan.generate(batch))
    assert {"pose", "identity"} <= set(losses)
    (losses["pose"] + losses["identity"]).backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in gan.generator.parameters())
    assert all(p.grad is None for p in gan.critic().parameters())
    assert not any(k.startswith("_critic") for k in gan.state_dict())
    with pytest.raises(MotionGenError, match="need model.critic"):
        PoseGAN(PoseGANConfig(filters=4, blocks=1, pose_weight=1.0), MP.bones).critic()


def test_warp_generator_starts_as_the_copied_reference():
    """Zero flow and a mask near 1 at init: the untrained warping generator gives back the reference."""
    m = PoseGAN(PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3), MP.bones).eval()
    ref, pose = torch.rand(2, 3, 64, 64) * 2 - 1, torch.rand(2, 15, 2) * 64
    out = m.render(ref, pose, pose)
    assert (out - ref).abs().max() < 0.05


def test_mirror_average_is_the_mean_of_both_sides_and_exactly_mirror_symmetric():
    """render_frames with `mirror_average`: the mean of the plain frames and the mirrored case's
    frames mirrored back (to a rounding step), and mirroring every input mirrors the output bit for
    bit; without the skeleton's left/right pairs it is refused."""
    from motiongen.skeleton import mirror_pose

    torch.manual_seed(0)
    cfg = PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3)
    m = PoseGAN(cfg, MP.bones, 0, MP.mirror_permutation).eval()
    for p in m.generator.parameters():  # a generator that does not just copy the reference
        torch.nn.init.normal_(p, std=0.1)
    rng = np.random.default_rng(0)
    ref = rng.integers(0, 256, (64, 64, 3), dtype=np.uint8)
    ref_pose, poses = rng.uniform(8, 56, (15, 2)), rng.uniform(8, 56, (5, 15, 2))
    perm = MP.mirror_permutation
    both = m.render_frames(ref, ref_pose, poses, mirror_average=True)
    plain = m.render_frames(ref, ref_pose, poses).astype(float)
    flipped = m.render_frames(ref[:, ::-1], mirror_pose(ref_pose, perm, 64), mirror_pose(poses, perm, 64))[:, :, ::-1]
    assert np.abs(both - (plain + flipped) / 2).max() <= 1.0
    assert np.abs(both - plain).max() > 2  # the two sides differ
    other = m.render_frames(ref[:, ::-1], mirror_pose(ref_pose, perm, 64), mirror_pose(poses, perm, 64),
                            mirror_average=True)  # fmt: skip
    assert np.array_equal(other, both[:, :, ::-1])
    with pytest.raises(MotionGenError, match="mirror_average"):
        PoseGAN(cfg, MP.bones).eval().render_frames(ref, ref_pose, poses, mirror_average=True)


def test_background_plate_removes_the_person_and_keeps_the_background():
    """`fill_holes` keeps known pixels and fills a hole in a smooth image with nearby values; the
    plate of a frame with a bright figure along its pose on a plain ramp is the ramp again; a
    warp generator with `plate` starts as the copied reference and needs the warp."""
    from motiongen.models.posegan import background_plate, fill_holes

    ramp = torch.linspace(-0.5, 0.5, 64).view(1, 1, 1, 64).expand(2, 3, 64, 64).contiguous()
    hole = torch.zeros(2, 1, 64, 64)
    hole[:, :, 20:40, 25:35] = 1
    filled = fill_holes(ramp * (1 - hole) + hole, hole)
    assert torch.equal(filled[hole.expand_as(filled) == 0], ramp[hole.expand_as(ramp) == 0])
    assert (filled - ramp).abs().max() < 0.1
    pose = torch.tensor([[32.0, 12], [32, 30], [26, 50], [38, 50]]).repeat(2, 1, 1)
    bones = [(0, 1), (1, 2), (1, 3)]
    body = pose_maps(pose, bones, 64, 1.0, 1.5).amax(1, keepdim=True) > 0.3
    frame = torch.where(body, torch.ones_like(ramp), ramp)
    assert (frame - ramp).abs().max() > 1 and (background_plate(frame, pose, bones) - ramp).abs().max() < 0.1
    cfg = PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3, plate=True)
    m = PoseGAN(cfg, MP.bones).eval()
    ref, p = torch.rand(2, 3, 64, 64) * 2 - 1, torch.rand(2, 15, 2) * 64
    assert (m.render(ref, p, p) - ref).abs().max() < 0.05
    with pytest.raises(MotionGenError, match="plate needs generator: warp"):
        PoseGAN(PoseGANConfig(filters=4, blocks=1, plate=True), MP.bones)


def test_pose_maps_match_the_direct_formula():
    pose, bones = torch.rand(3, 15, 2) * 64, MP.bones
    m = pose_maps(pose, bones, 64, 1.5, 1.0)
    ax = torch.arange(64.0) + 0.5
    g = torch.stack(torch.meshgrid(ax, ax, indexing="ij")[::-1], -1)  # (y, x) grid of (x, y) points
    j = torch.exp(-((g - pose[1, 4]) ** 2).sum(-1) / (2 * 1.5**2))
    a, b = pose[1, bones[2][0]], pose[1, bones[2][1]]
    t = (((g - a) * (b - a)).sum(-1) / ((b - a) ** 2).sum()).clamp(0, 1)
    limb = torch.exp(-((g - a - t[..., None] * (b - a)) ** 2).sum(-1) / 2)
    assert torch.allclose(m[1, 4], j, atol=1e-5) and torch.allclose(m[1, 15 + 2], limb, atol=1e-5)


def test_video_action_classifier_trains_on_clip_windows(tmp_path):
    from motiongen.models.videoaction import VideoActionClassifier

    ds = synthetic_video(n=4, T=6)
    batch = ds.batcher(0, 1.0, False, 0, clip_frames=4)(0, 3)
    assert batch["clip"].shape == (3, 4, 3, 64, 64) and batch["action"].shape == (3,)
    cfg = resolve_config(str(ROOT / "configs" / "tiny" / "videoaction.yaml"), [f"train.out_dir={tmp_path}/c"], None)
    train(cfg, dataset=ds, quiet=True)
    net, meta = load_checkpoint(tmp_path / "c")
    assert isinstance(net, VideoActionClassifier) and meta["data"]["modality"] == "video"
    clip = torch.rand(2, 7, 3, 64, 64) * 2 - 1  # any length
    assert net.features(clip).shape == (2, 8) and net.logits(clip).shape == (2, 2)


def test_video_evaluation_rows_and_baselines():
    """The paper-style table: the copied reference scores SSIM 1 against itself, the real row has
    the classifiers' measures, and the per-time-step curves cover every step a clip lasts."""
    from motiongen.metrics.video import evaluate_video, format_video_table, per_time_step
    from motiongen.models.posenet import PoseNet, PoseNetConfig
    from motiongen.models.videoaction import VideoActionClassifier, VideoActionConfig

    ds = synthetic_video(n=3, T=14)
    for c in ds.clips:  # a still clip: the copy of its 10th frame is exact
        c[:] = c[10]
    gan = PoseGAN(PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3), MP.bones).eval()
    action = VideoActionClassifier(VideoActionConfig(filters=4, depth=2, features=8), 2).eval()
    ident = PoseNet(PoseNetConfig(filters=4, depth=2), 15, 3).eval()
    res = evaluate_video(gan, ds, ds, action, ident, ds.person_names, start=10, frames=30, read_poses=False)
    rows = res["rows"]
    assert set(rows) == {"generated", "copy", "nearest", "real"} and len(res["clips"]) == 3
    assert rows["copy"]["ssim"][0] == pytest.approx(1.0) and rows["generated"]["ssim"][0] > 0.9  # warp starts as copy
    assert {"action", "identity", "fid", "inception_score"} <= set(rows["real"]) and "ssim" not in rows["real"]
    assert rows["real"]["fid"][0] == pytest.approx(0.0, abs=1e-6)
    assert "| generated |" in format_video_table(rows)
    curves = per_time_step(gan, ds, start=10, steps=100)
    assert curves["step"] == [1, 2, 3] and curves["clips"] == [3, 3, 3]


def test_pose_error_counts_frames_with_no_person_as_misses(monkeypatch):
    """pose_within_2px and pose_px_all_frames count a frame where MediaPipe finds no one as a miss,
    so a row that is read well only where it is read at all does not look good."""
    import motiongen.metrics.video as mv

    ds = synthetic_video(n=2, T=14)
    gan = PoseGAN(PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3), MP.bones).eval()
    per_clip = [np.array([1.0, 1.0, np.nan]), np.array([np.nan, np.nan, 3.0])]
    calls = iter(range(8))  # for each clip, each of the 4 rows
    monkeypatch.setattr(mv, "pose_errors", lambda frames, poses: per_clip[next(calls) // 4])
    rows = mv.evaluate_video(gan, ds, ds, start=10, frames=3)["rows"]
    g = rows["generated"]
    assert g["pose_px"][0] == pytest.approx(2.0) and g["pose_found"][0] == pytest.approx(0.5)
    assert g["pose_within_2px"][0] == pytest.approx((2 / 3 + 0) / 2)
    assert g["pose_px_all_frames"][0] is None  # 3 of 6 frames missed: the median is a miss
    assert "none: most frames missed" in mv.format_video_table(rows)


def test_video_evaluate_refuses_what_is_not_a_video_model(tmp_path, capsys):
    assert main(["video", "evaluate", "--checkpoint", "humanact12", "--data", str(tmp_path), "--out",
                 str(tmp_path / "r")]) == 1  # fmt: skip
    assert "not a video model" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
    assert main(["video", "evaluate", "--frames", "0"]) == 1
    assert "--frames must be" in capsys.readouterr().err


def test_gp_smoothness_term_and_algorithm_1_refits(tmp_path):
    """Eq. 13: with `smooth_weight` and a 2D GPDM, each batch carries one clip's consecutive poses,
    the GAN renders them, and -ln p of the critic's poses under the GPDM reaches the generator's
    weights; with `rounds` 2 the GPDM is refitted once mid-training on the generated clips' poses
    (saved with the GAN), and resume stays exact."""
    ds = synthetic_video(n=4, T=12)
    train(resolve_config(str(ROOT / "configs" / "tiny" / "posenet.yaml"), [f"train.out_dir={tmp_path}/f"], None),
          dataset=ds, quiet=True)  # fmt: skip
    gpdm_cfg = resolve_config(str(ROOT / "configs" / "tiny" / "gpdm.yaml"), [f"train.out_dir={tmp_path}/m"], None)
    train(gpdm_cfg, dataset=ds.pose_dataset(), quiet=True)
    over = [f"model.critic={tmp_path}/f", f"model.gpdm={tmp_path}/m", "model.smooth_weight=0.01",
            "model.sequence_frames=6", "model.rounds=2"]  # fmt: skip
    tiny = str(ROOT / "configs" / "tiny" / "posegan.yaml")
    gan_cfg = resolve_config(tiny, over + [f"train.out_dir={tmp_path}/a"], None)
    gan = PoseGAN(gan_cfg.model, MP.bones, 4)
    batch = ds.batcher(0, 1.0, False, 0, sequence=gan.sequence)(0, 2)
    assert batch["seq_pose"].shape == (6, 15, 2) and batch["seq_ref"].shape == (1, 3, 64, 64)
    losses = gan.generator_losses(batch, gan.generate(batch))
    losses["smooth"].backward()
    assert torch.isfinite(losses["smooth"])
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in gan.generator.parameters())
    assert gan.refit_steps(4) == [2]
    before = gan.gpdm.classes[0].X_.clone()
    train(gan_cfg, dataset=ds, quiet=True)  # 4 steps, the GPDM refitted before step 2
    a, _ = load_checkpoint(tmp_path / "a")
    assert not torch.equal(a.gpdm.classes[0].X_, before)  # refitted, and saved with the GAN
    assert_interrupted_resume_is_exact(a, resolve_config(tiny, over + [f"train.out_dir={tmp_path}/b"], None), ds)
    with pytest.raises(MotionGenError, match="model.gpdm"):
        PoseGAN(PoseGANConfig(filters=4, blocks=1, smooth_weight=1.0), MP.bones)


def test_critic_refresh_fine_tunes_the_critic_on_generated_frames(tmp_path, monkeypatch):
    """With `critic_refresh` the critic is part of the GAN (saved with it), fine-tuned before every
    `critic_refresh`-th step on generated frames labelled by MediaPipe (a stub here: synthetic
    frames show no person), and resume stays exact."""
    import motiongen.data.poses2d as poses2d

    def stub(frames, **_):  # a "pose" that depends on the frame, found in 3 frames of 4
        T = len(frames)
        p = np.zeros((T, 15, 3), np.float32)
        p[..., :2] = 20 + frames.reshape(T, -1)[:, :30].reshape(T, 15, 2) / 10
        return p, np.arange(T) % 4 != 0

    monkeypatch.setattr(poses2d, "estimate_poses", stub)
    ds = synthetic_video(n=4, T=12)
    train(resolve_config(str(ROOT / "configs" / "tiny" / "posenet.yaml"), [f"train.out_dir={tmp_path}/f"], None),
          dataset=ds, quiet=True)  # fmt: skip
    over = [f"model.critic={tmp_path}/f", "model.pose_weight=10", "model.critic_refresh=2",
            "model.refresh_frames=8", "model.refresh_steps=3"]  # fmt: skip
    tiny = str(ROOT / "configs" / "tiny" / "posegan.yaml")
    a_cfg = resolve_config(tiny, over + [f"train.out_dir={tmp_path}/a"], None)
    gan = PoseGAN(a_cfg.model, MP.bones, 4)
    assert gan.critic_steps(5) == [2, 4]
    before = {k: v.clone() for k, v in gan.critic().state_dict().items()}
    report = gan.refresh_critic(ds, 2)
    assert report["found"] == 0.75 and report["critic_error_px_after"] < report["critic_error_px_before"]
    assert any(not torch.equal(before[k], v) for k, v in gan.critic().state_dict().items())
    assert not any(p.requires_grad for p in gan.critic().parameters())  # frozen again for the GAN's steps
    generator_ids = {id(p) for p in gan.generator_parameters()}
    assert not any(id(p) in generator_ids for p in gan.critic().parameters())  # G's optimizer never moves F
    train(a_cfg, dataset=ds, quiet=True)
    a, _ = load_checkpoint(tmp_path / "a")
    assert any(k.startswith("critic_net.") for k in a.state_dict())
    assert len((tmp_path / "a" / "critic_refresh.jsonl").read_text().splitlines()) == 1  # before step 2 of 4
    assert_interrupted_resume_is_exact(a, resolve_config(tiny, over + [f"train.out_dir={tmp_path}/b"], None), ds)


def test_posenet_augmentation_moves_the_pose_with_the_frame():
    """`augment`'s mirror and shift carry the pose along: the value drawn at each joint of a frame
    is at the same joint of the moved frame, left and right swapped where it was mirrored; then
    the colours change, within [-1, 1]."""
    from motiongen.models.posenet import PoseNet, PoseNetConfig
    from motiongen.skeleton import builtin_skeleton

    sk = builtin_skeleton("mediapipe15")
    net = PoseNet(PoseNetConfig(filters=4, depth=2, augment=True), 15, 3, sk.mirror_permutation)
    torch.manual_seed(0)
    B = 16
    pose = torch.stack([torch.randperm(48)[:15] + 8, torch.randperm(48)[:15] + 8], -1).repeat(B, 1, 1).float()
    image = -torch.ones(B, 3, 64, 64)
    for j in range(15):  # each joint its own value, at the pixel whose centre it is
        image[:, 0, pose[0, j, 1].long(), pose[0, j, 0].long()] = j / 15
    moved_image, moved = net.move(image, pose + 0.5)
    px = (moved - 0.5).round().long()
    mirrored = 0
    for b in range(B):
        seen = torch.stack([moved_image[b, 0, px[b, j, 1], px[b, j, 0]] for j in range(15)])
        if torch.allclose(seen, torch.arange(15) / 15):
            continue
        assert torch.allclose(seen, torch.tensor(sk.mirror_permutation, dtype=torch.float) / 15)
        mirrored += 1
    assert 0 < mirrored < B
    aug, _ = net.augment(image, pose)
    assert aug.shape == image.shape and aug.min() >= -1 and aug.max() <= 1 and not torch.equal(aug, image)


def test_mirrored_pairs_carry_their_poses_and_the_critic_reads_them_flipped_back():
    """With `mirror`, about half the pairs are flipped left-right: frames and both poses (the
    value drawn at each joint is at the mirrored joint of the flipped frame), the recorded pose
    kept; a recipe without it draws the same pairs as before; the critic's Eq. 12 term compares
    the frame flipped back with the recorded pose."""
    from motiongen.skeleton import mirror_pose

    ds = synthetic_video(n=2, T=4)
    perm = MP.mirror_permutation
    for c in range(2):
        for t in range(4):
            ds.clips[c][t] = 0
            for j, (x, y) in enumerate(ds.poses[c][t, :, :2].astype(int)):
                ds.clips[c][t, y, x, 0] = 10 + j
            ds.poses[c][t, :, :2] = ds.poses[c][t, :, :2].astype(int) + 0.5
    plain, batch = ds.batcher(0, 1.0, False, 0)(0, 16), ds.batcher(0, 1.0, True, 0)(0, 16)
    flip = batch["mirrored"].numpy()
    assert 0 < flip.sum() < 16 and torch.equal(plain["pose"], batch["recorded_pose"])
    assert torch.equal(batch["pose"][~flip], plain["pose"][~flip])
    assert np.allclose(mirror_pose(mirror_pose(plain["pose"].numpy(), perm, 64), perm, 64), plain["pose"].numpy())
    for b in np.flatnonzero(flip):
        for key, pose in (("target", "pose"), ("ref", "ref_pose")):
            img = ((batch[key][b, 0] + 1) * 127.5).round()
            px = (batch[pose][b] - 0.5).round().long()
            assert [int(img[y, x]) for x, y in px] == [10 + perm[j] for j in range(15)]
    seen = {}

    class Critic(torch.nn.Module):
        def forward_all(self, frame):
            seen["frame"] = frame
            return batch["recorded_pose"], torch.zeros(len(frame), 3)

    gan = PoseGAN(PoseGANConfig(filters=4, blocks=1, disc_filters=4, pose_weight=1.0, gan_weight=0), MP.bones, 3)
    gan.__dict__["_critic"] = Critic()
    fake = gan.generate(batch)
    assert float(gan.generator_losses(batch, fake)["pose"]) == 0
    assert torch.equal(seen["frame"][flip], fake[flip].flip(-1)) and torch.equal(seen["frame"][~flip], fake[~flip])


def test_ssim_term_is_the_metrics_ssim_and_pulls_the_frame_to_the_real_one():
    """`ssim_index` is the one SSIM: 1 for equal frames, below 1 otherwise, the metric's value on
    uint8 frames, and with `ssim_weight` a generator loss whose gradient raises the SSIM."""
    from motiongen.metrics.core import ssim
    from motiongen.models.layers import ssim_index

    rng = np.random.default_rng(0)
    a = rng.integers(0, 255, (2, 64, 64, 3)).astype(np.uint8)
    b = np.clip(a.astype(int) + rng.integers(-40, 40, a.shape), 0, 255).astype(np.uint8)
    assert ssim(a, a) == pytest.approx(1.0) and 0 < ssim(a, b) < 0.99
    x = torch.tensor(a, dtype=torch.float64).permute(0, 3, 1, 2)
    y = torch.tensor(b, dtype=torch.float64).permute(0, 3, 1, 2)
    assert float(ssim_index(x / 255, y / 255, 1.0).mean()) == pytest.approx(ssim(a, b), abs=1e-9)
    m = PoseGAN(PoseGANConfig(filters=4, blocks=1, disc_filters=4, gan_weight=0.0, ssim_weight=2.0), MP.bones)
    real, fake = x.float() / 127.5 - 1, (y.float() / 127.5 - 1).requires_grad_()
    losses = m.generator_losses({"target": real}, fake)
    losses["ssim"].backward()
    assert losses["ssim"].detach().item() == pytest.approx(2.0 * (1 - ssim(a, b)), abs=1e-5)
    stepped = (fake - 0.05 * fake.grad / fake.grad.abs().max()).detach()
    assert m.generator_losses({"target": real}, stepped)["ssim"].item() < losses["ssim"].detach().item()


def test_learned_plate_is_held_to_the_clip_median_and_trains(tmp_path):
    """With `learned_plate`, batches hold each pair's clip median (mirrored with its pair), the
    generator still starts as the copied reference, its plate term is the L1 to that median, and
    the recipe trains and resumes through the one trainer; it needs the warp and no fill plate."""
    ds = synthetic_video(n=2, T=5)
    batch = ds.batcher(0, 1.0, True, 0, background=True)(0, 8)
    plain = ds.batcher(0, 1.0, True, 0)(0, 8)
    assert torch.equal(batch["target"], plain["target"]) and "background" not in plain  # same pairs
    for b in range(8):
        c = ds.persons.index(ds.person_names[int(batch["person"][b])])  # one clip per person here
        wall = np.median(ds.clips[c], 0).round().astype(np.uint8)
        wall = wall[:, ::-1] if batch["mirrored"][b] else wall
        want = torch.tensor(wall.copy(), dtype=torch.float32).permute(2, 0, 1) / 127.5 - 1
        assert torch.allclose(batch["background"][b], want, atol=1e-6)
    cfg = PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3, learned_plate=2.0)
    m = PoseGAN(cfg, MP.bones, 2)
    fake = m.generate(batch)
    assert (fake - batch["ref"]).abs().max() < 0.05  # mask ~1 at the start
    plate = m._render(batch["ref"], batch["pose"], batch["ref_pose"])[1]
    loss = m.generator_losses(batch, fake)["plate"]
    assert loss.item() == pytest.approx((2.0 * (plate - batch["background"]).abs().mean()).item(), rel=1e-5)
    fresh = {k: v for k, v in batch.items() if k != "_plate"}  # a batch generate() made no fake of
    with pytest.raises(MotionGenError, match="generate"):
        m.generator_losses(fresh, fake)
    with pytest.raises(MotionGenError, match="learned_plate needs"):
        PoseGAN(PoseGANConfig(filters=4, blocks=1, learned_plate=1.0), MP.bones)
    tiny = str(ROOT / "configs" / "tiny" / "posegan.yaml")
    plate_recipe = ["model.generator=warp", "model.learned_plate=1.0"]
    train(resolve_config(tiny, [f"train.out_dir={tmp_path}/a", *plate_recipe], None), dataset=ds, quiet=True)
    a, _ = load_checkpoint(tmp_path / "a")
    assert_interrupted_resume_is_exact(
        a, resolve_config(tiny, [f"train.out_dir={tmp_path}/b", *plate_recipe], None), ds
    )


def test_feature_matching_term_compares_the_discriminators_inner_features(tmp_path):
    """`feature_weight`: the L1 between the discriminator's inner features of the fake and of the
    real target (pix2pixHD), averaged over its four inner layers: zero for the real frame itself,
    positive otherwise, with the GAN term unchanged beside it; the recipe trains and resumes."""
    ds = synthetic_video(n=2, T=5)
    batch = ds.batcher(0, 1.0, False, 0)(0, 4)
    cfg = PoseGANConfig(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3, feature_weight=3.0)
    m = PoseGAN(cfg, MP.bones, 2)
    assert m.generator_losses(batch, batch["target"])["features"].item() == pytest.approx(0.0, abs=1e-7)
    fake = m.generate(batch)
    losses = m.generator_losses(batch, fake)
    _, f_fake = m._judge_features(batch, fake)
    _, f_real = m._judge_features(batch, batch["target"])
    want = 3.0 * sum((a - b).abs().mean() for a, b in zip(f_fake, f_real)) / 4
    assert len(f_fake) == 4 and losses["features"].item() == pytest.approx(want.item(), rel=1e-5)
    assert losses["lsgan"].item() == pytest.approx(((m._judge(batch, fake) - 1) ** 2).mean().item(), rel=1e-5)
    tiny = str(ROOT / "configs" / "tiny" / "posegan.yaml")
    extra = ["model.generator=warp", "model.feature_weight=1.0"]
    train(resolve_config(tiny, [f"train.out_dir={tmp_path}/a", *extra], None), dataset=ds, quiet=True)
    a, _ = load_checkpoint(tmp_path / "a")
    assert_interrupted_resume_is_exact(a, resolve_config(tiny, [f"train.out_dir={tmp_path}/b", *extra], None), ds)


def test_limb_warp_moves_each_part_with_its_bone(tmp_path):
    """`limb_warp`: the same pose gives the reference back; a pose shifted by whole pixels gives
    the reference shifted with it inside the parts (and the reference itself far from them); a
    bone turned by 90 degrees about its first joint turns its part; the generator starts as the
    copied reference, renders frames in range, trains and resumes; without the warp it is refused."""
    from motiongen.models.posegan import background_plate, limb_warp, person_region

    torch.manual_seed(0)
    img = torch.rand(1, 3, 64, 64) * 2 - 1
    pose = torch.tensor([[[32.0, 40.0], [28, 40], [36, 40], [28, 48], [36, 48], [28, 56], [36, 56], [32, 24],
                          [32, 18], [26, 24], [38, 24], [22, 30], [42, 30], [20, 36], [44, 36]]])  # fmt: skip
    same, cover = limb_warp(img, pose, pose, MP.bones, 2.5)
    assert torch.allclose(same, img, atol=1e-4) and cover.max() > 0.99 and cover[0, 0, 2, 2] < 1e-3
    assert torch.allclose(limb_warp(img, pose, pose, MP.bones, 2.5, "coordinates")[0], img, atol=1e-4)
    moved, cover = limb_warp(img, pose, pose + torch.tensor([3.0, 2.0]), MP.bones, 2.5)
    inside = cover[0, 0] > 1e-3  # away from the border (the shift wraps nothing there): every part reads the same
    shifted = torch.roll(img, (2, 3), (2, 3))
    want = cover * shifted + (1 - cover) * img
    assert inside.sum() > 300 and torch.allclose(moved[0][:, inside], want[0][:, inside], atol=1e-4)
    # blended points: on a ramp image (which bilinear sampling reads exactly) each pixel reads its
    # own point moved back by the shift times how much it lies in a part
    centres = (torch.arange(64.0) + 0.5) / 32 - 1
    ramp = torch.stack([centres.view(1, 64).expand(64, 64), centres.view(64, 1).expand(64, 64), torch.zeros(64, 64)])
    skinned, cover = limb_warp(ramp[None], pose, pose + torch.tensor([3.0, 2.0]), MP.bones, 2.5, "coordinates")
    want = ramp - torch.stack([3 * cover[0, 0], 2 * cover[0, 0], torch.zeros(64, 64)]) / 32
    assert torch.allclose(skinned[0, :, 8:56, 8:56], want[:, 8:56, 8:56], atol=1e-4)
    assert torch.allclose(moved[0, :, 2, 2], img[0, :, 2, 2], atol=1e-3)
    one = [(0, 7)]  # the torso alone, pelvis (32, 40) to neck (32, 24), turned to point right
    turned_pose = pose.clone()
    turned_pose[0, 7] = torch.tensor([48.0, 40.0])
    turned, cover = limb_warp(img, pose, turned_pose, one, 1.0)
    # pixel (row 40, column 40), centred 8.5 px right of the pelvis and 0.5 below, reads the
    # reference 8.5 px above it and 0.5 right: the centre of pixel (31, 32)
    c = cover[0, 0, 40, 40]
    assert c > 0.9 and torch.allclose(turned[0, :, 40, 40], c * img[0, :, 31, 32] + (1 - c) * img[0, :, 40, 40],
                                      atol=1e-4)  # fmt: skip
    cfg = dict(filters=4, blocks=1, disc_filters=4, generator="warp", stem_kernel=3, limb_warp=True)
    m = PoseGAN(PoseGANConfig(**cfg), MP.bones).eval()
    ref, p = torch.rand(2, 3, 64, 64) * 2 - 1, torch.rand(2, 15, 2) * 64
    out = m.render(ref, p, p)
    assert out.shape == (2, 3, 64, 64) and out.abs().max() <= 1 and (out - ref).abs().max() < 0.1
    both = PoseGAN(PoseGANConfig(**cfg, plate=True), MP.bones).eval()  # a 4th source: the background plate
    out = both.render(ref, p, p)
    assert out.shape == (2, 3, 64, 64) and out.abs().max() <= 1 and (out - ref).abs().max() < 0.15
    # plate_vacated: the plate only where the reference's person was and the target's is not; with
    # the plate's logit raised everywhere, the output is the plate there and not on the target's body
    vac = PoseGAN(PoseGANConfig(**cfg, plate=True, plate_vacated=True), MP.bones).eval()
    with torch.no_grad():
        vac.generator[-1].bias[8] = 50.0
    moved = pose + torch.tensor([12.0, 0.0])
    out = vac.render(img, moved, pose)
    plate = background_plate(img, pose, MP.bones)
    left = (person_region(pose, MP.bones, 64) * (1 - person_region(moved, MP.bones, 64, 0)))[0, 0] > 0
    body = person_region(moved, MP.bones, 64, 0)[0, 0] > 0
    assert left.sum() > 50 and torch.allclose(out[0][:, left], plate[0][:, left], atol=1e-3)
    assert (out[0][:, body] - plate[0][:, body]).abs().mean() > 0.05
    # one reference (batch 1) for a batch of target poses, as a video has: the same frames as the
    # reference repeated, its maps drawn once
    targets = torch.cat([pose, moved, pose + 3])
    for model in (m, both, vac):
        assert torch.equal(
            model.render(img, targets, pose), model.render(img.expand(3, -1, -1, -1), targets, pose.expand(3, -1, -1))
        )
    # limb_parts "head": only the part about the bone that ends at the head is moved; far from the
    # head the moved image is the reference itself
    head = PoseGAN(PoseGANConfig(**cfg, limb_parts="head"), MP.bones).eval()
    assert head.limb_bones == [(7, 8)]
    moved_head, cover = limb_warp(img, pose, moved, head.limb_bones, 2.5)
    near = person_region(moved[:, [7, 8]], [(0, 1)], 64, 8) + person_region(pose[:, [7, 8]], [(0, 1)], 64, 8)
    far = near[0, 0] == 0
    assert far.sum() > 2000 and torch.allclose(moved_head[0][:, far], img[0][:, far], atol=1e-3)
    assert head.render(img, targets, pose).shape == (3, 3, 64, 64)
    with pytest.raises(MotionGenError, match="limb_parts"):
        PoseGAN(PoseGANConfig(**cfg, limb_parts="arms"), MP.bones)
    with pytest.raises(MotionGenError, match="plate_vacated needs"):
        PoseGAN(PoseGANConfig(**cfg, plate_vacated=True), MP.bones)
    with pytest.raises(MotionGenError, match="limb_warp"):
        PoseGAN(PoseGANConfig(filters=4, blocks=1, limb_warp=True), MP.bones)
    with pytest.raises(MotionGenError, match="limb_blend"):
        PoseGAN(PoseGANConfig(**cfg, limb_blend="pixels"), MP.bones)
    ds = synthetic_video(n=2, T=5)
    tiny = str(ROOT / "configs" / "tiny" / "posegan.yaml")
    recipe = ["model.generator=warp", "model.limb_warp=true"]
    train(resolve_config(tiny, [f"train.out_dir={tmp_path}/a", *recipe], None), dataset=ds, quiet=True)
    a, _ = load_checkpoint(tmp_path / "a")
    assert_interrupted_resume_is_exact(a, resolve_config(tiny, [f"train.out_dir={tmp_path}/b", *recipe], None), ds)


def test_face_weight_is_the_l1_inside_a_disc_about_the_head():
    """`face_weight`: the L1 to the target frame averaged over a disc about the target head joint;
    zero where the fake's face is the target's, whatever the rest of the frame; a joint outside
    the skeleton is refused."""
    disc = disc_mask(torch.tensor([[32.0, 20.0]]), 4.0, 64)
    assert (
        disc.shape == (1, 1, 64, 64) and 45 <= disc.sum() <= 53 and disc[0, 0, 19, 31] == 1 and disc[0, 0, 30, 31] == 0
    )
    m = PoseGAN(PoseGANConfig(filters=4, blocks=1, disc_filters=4, gan_weight=0.0, face_weight=5.0), MP.bones)
    torch.manual_seed(0)
    pose = torch.rand(2, 15, 2) * 40 + 12
    target = torch.rand(2, 3, 64, 64) * 2 - 1
    face = disc_mask(pose[:, 8], 4.0, 64)
    fake = target * face + (1 - face) * (torch.rand(2, 3, 64, 64) * 2 - 1)
    batch = {"target": target, "pose": pose}
    assert m.generator_losses(batch, fake)["face"].item() == pytest.approx(0.0, abs=1e-7)
    shifted = fake + 0.5 * face
    assert m.generator_losses(batch, shifted)["face"].item() == pytest.approx(2.5, rel=1e-5)
    with pytest.raises(MotionGenError, match="face_joint"):
        PoseGAN(PoseGANConfig(filters=4, blocks=1, face_weight=1.0, face_joint=15), MP.bones)
