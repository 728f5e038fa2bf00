"""MotionFlow's own behaviour (the generator mixin covers the interface): padding masked out of
training, any length in one call, long motion window by window, clip ends as the data's, guidance,
fixed noise, and a tiny model that learns something."""

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from motiongen.errors import MotionGenError
from motiongen.models.flow import FlowConfig, MotionFlow
from motiongen.skeleton import get_skeleton


def _model(window=16, **kw):
    torch.manual_seed(0)
    cfg = FlowConfig(**{"width": 32, "layers": 1, "heads": 2, "max_prefix": 6, "context": 4, **kw})
    return MotionFlow(cfg, 24, 3, get_skeleton("smpl24"), window)


def _live(m):
    """Random weights everywhere (a fresh model's output layers start at zero: its motion would be all zeros)."""
    torch.manual_seed(2)
    for p in m.parameters():
        torch.nn.init.normal_(p, std=0.2)
    return m.eval()


def _saved(m: MotionFlow, folder) -> str:
    """m saved as a checkpoint folder (as training writes one), for a model that reads another by path."""
    from motiongen.checkpoint import save_checkpoint

    meta = {"run": {"model": vars(m.config)}, "data": {"num_joints": 24, "num_classes": 3, "length": 16,
            "skeleton": get_skeleton("smpl24").to_dict()}}  # fmt: skip
    save_checkpoint(folder, m, meta)
    return str(folder)


def _batch(B=4, T=16, own=(16, 9, 5, 16)):
    torch.manual_seed(1)
    motion = torch.randn(B, T, 24, 3) * 0.1
    mask = torch.arange(T)[None] < torch.tensor(own)[:, None]
    return {"motion": motion, "action": torch.tensor([0, 1, 2, 0])[:B], "mask": mask}


def _loss(m, batch, seed=0):
    torch.manual_seed(seed)
    return sum(v for v in m(batch).values())


@pytest.mark.parametrize("kw", [{}, {"overlap": True, "accel_weight": 1.0}])
def test_padding_is_masked_out_of_the_loss(kw):
    """What lies past a clip's own frames changes nothing: not the loss, not the gradients (tokens
    that overlap the padding too)."""
    m = _model(**kw)
    m(_batch())  # the first batch sets the normalisation statistics
    a = _batch()
    b = {**a, "motion": a["motion"].clone()}
    b["motion"][1, 9:] = 5.0  # padding of clip 1 and 2 replaced by anything
    b["motion"][2, 5:] = -3.0
    la, lb = _loss(m, a), _loss(m, b)
    assert torch.allclose(la, lb)
    c = {**a, "motion": a["motion"].clone()}
    c["motion"][1, 3] += 1.0  # an own frame does change it
    assert not torch.allclose(la, _loss(m, c))


def test_training_counts_own_lengths_and_sets_statistics_once():
    m = _model()
    m(_batch())
    assert bool(m.stats_ready) and m.length_counts.sum() == 4
    assert m.length_counts[1, 8] == 1 and m.length_counts[2, 4] == 1 and m.length_counts[0, 15] == 2
    mean = m.mean.clone()
    m({**_batch(), "motion": _batch()["motion"] + 1})
    assert torch.equal(m.mean, mean)


@pytest.mark.parametrize("overlap", [False, True])
@pytest.mark.parametrize("length", [1, 3, 16, 17, 40, 241])
def test_any_length_in_one_call(length, overlap):
    m = _live(_model(overlap=overlap))
    x = m.sample(torch.tensor([0, 2]), length, seed=0)
    assert x.shape == (2, length, 24, 3) and torch.isfinite(x).all()


@pytest.mark.parametrize("overlap", [False, True])
def test_long_motion_continues_from_the_tail_of_the_motion_so_far(overlap):
    """Frames past the first window come from windows that know the previous `context` frames:
    a motion's first window is the same whatever its length, and changing the noise of late frames
    leaves the early ones alone."""
    m = _live(_model(overlap=overlap))
    a = torch.tensor([0, 1])
    noise = m.make_noise(2, 60, torch.Generator().manual_seed(0))
    long = m.sample(a, 60, noise=noise)
    short = m.sample(a, 16, noise={"eps": noise["eps"][:, :16], "u": noise["u"]})
    assert torch.allclose(long[:, :16], short, atol=1e-5)
    other = {**noise, "eps": noise["eps"].clone()}
    other["eps"][:, 40:] = torch.randn(2, 20, 72)
    again = m.sample(a, 60, noise=other)
    assert torch.allclose(again[:, :40], long[:, :40], atol=1e-5) and not torch.allclose(again, long)


def test_floor_motion_offsets_later_windows_horizontally_only():
    """With floor "motion", a later window's known frames are moved by their first root's
    horizontal position only (their height stays that of the motion's first window), so a motion
    that keeps sinking window after window under "window" keeps its floor; the first window is
    the same under both, and the option is checked."""
    m = _live(_model())
    up = torch.tensor(get_skeleton("smpl24").up)
    frames, keep = torch.randn(2, 4, 24, 3), torch.randn(2, 1, 1, 3)
    _, origin = m._as_known(frames, keep)
    root = frames[:, :1, 0:1]
    assert torch.allclose(origin @ up, keep @ up) and torch.allclose(origin - (origin @ up)[..., None] * up,
                                                                     root - (root @ up)[..., None] * up)  # fmt: skip
    a = torch.tensor([0, 1])
    noise = m.make_noise(2, 40, torch.Generator().manual_seed(0))
    win, mot = m.sample(a, 40, noise=noise, floor="window"), m.sample(a, 40, noise=noise, floor="motion")
    assert torch.allclose(win[:, :16], mot[:, :16]) and not torch.allclose(win[:, 16:], mot[:, 16:])
    with pytest.raises(MotionGenError, match="floor"):
        m.sample(a, 40, seed=0, floor="room")


def test_initial_frames_are_kept_and_the_rest_generated():
    m = _live(_model())
    init = torch.randn(2, 5, 24, 3) * 0.1
    x = m.sample(torch.tensor([0, 1]), 30, seed=0, initial_pose=init)
    assert torch.equal(x[:, :5], init) and not torch.allclose(x[:, 5:10], init[:, -1:].expand(-1, 5, -1, -1))


def test_ends_data_holds_after_each_motions_own_length():
    m = _model()
    m(_batch(own=(16, 9, 5, 16)))  # action 0: 16 frames, 1: 9, 2: 5
    counts = m.length_counts.clone()
    _live(m).length_counts.copy_(counts)
    x = m.sample(torch.tensor([0, 1, 2]), 16, seed=0, ends="data")
    for b, own in enumerate((16, 9, 5)):
        held = x[b, own - 1 :]
        assert torch.allclose(held, held[:1].expand_as(held))
        assert own == 16 or not torch.allclose(x[b, own - 2], x[b, own - 1])
    fresh = _live(_model())  # no clip lengths recorded: every frame moves, as with ends="full"
    assert torch.equal(
        fresh.sample(torch.tensor([0]), 8, seed=0, ends="data"), fresh.sample(torch.tensor([0]), 8, seed=0)
    )


def test_guidance_and_steps_change_the_sample_and_are_checked():
    m = _live(_model())
    a = torch.tensor([0, 1])
    base = m.sample(a, 8, seed=0)
    assert not torch.allclose(base, m.sample(a, 8, seed=0, guidance=2.0))
    assert not torch.allclose(base, m.sample(a, 8, seed=0, steps=5))
    for opt, bad in (("steps", 0), ("guidance", float("nan")), ("ends", "maybe"), ("context", 0)):
        with pytest.raises(MotionGenError, match=opt):
            m.sample(a, 8, seed=0, **{opt: bad})


def test_root_guidance_guides_the_path_apart_from_the_pose():
    """root_guidance w_r: the pose about the root is the one guided by `guidance`, and the root's
    path is the one guided by w_r (one step: with more, each step starts where the last one's mix
    landed); equal to guidance, nothing changes."""
    m = _live(_model())
    m.mean.normal_(0, 0.1)  # statistics that are not the identity, so normalisation is exercised
    m.std.uniform_(0.5, 2.0)
    a, r = torch.tensor([0, 1]), m.root

    def parts(x):
        return x[:, :, r], x - x[:, :, r : r + 1]

    g2, g1 = m.sample(a, 8, seed=0, steps=1, guidance=2.0), m.sample(a, 8, seed=0, steps=1, guidance=1.0)
    assert torch.equal(g2, m.sample(a, 8, seed=0, steps=1, guidance=2.0, root_guidance=2.0))
    mixed = m.sample(a, 8, seed=0, steps=1, guidance=2.0, root_guidance=1.0)
    assert torch.allclose(parts(mixed)[1], parts(g2)[1], atol=1e-5)  # the pose as guided by 2
    assert torch.allclose(parts(mixed)[0], parts(g1)[0], atol=1e-5)  # the path as guided by 1
    assert not torch.allclose(parts(mixed)[0], parts(g2)[0], atol=1e-3)
    with pytest.raises(MotionGenError, match="root_guidance"):
        m.sample(a, 8, seed=0, root_guidance=-1.0)


def test_guidance_in_an_interval_and_rescaled():
    """guidance_from: steps at earlier flow times are the conditional prediction's alone (from 1: no
    guidance at all); guidance_rescale: moves the guided prediction's spread, and keeps known frames."""
    m = _live(_model())
    a = torch.tensor([0, 1])
    g2, g1 = m.sample(a, 8, seed=0, steps=4, guidance=2.0), m.sample(a, 8, seed=0, steps=4, guidance=1.0)
    assert torch.equal(g2, m.sample(a, 8, seed=0, steps=4, guidance=2.0, guidance_from=0.0))
    assert torch.equal(g1, m.sample(a, 8, seed=0, steps=4, guidance=2.0, guidance_from=0.9))
    half = m.sample(a, 8, seed=0, steps=4, guidance=2.0, guidance_from=0.5)
    assert not torch.allclose(half, g1) and not torch.allclose(half, g2)
    x = m.sample(a, 8, seed=0, steps=1, guidance=3.0)
    c = m.sample(a, 8, seed=0, steps=1, guidance=1.0)
    r = m.sample(a, 8, seed=0, steps=1, guidance=3.0, guidance_rescale=1.0)
    n = m.normalize  # one step: the rescaled motion's spread is the conditional prediction's, per motion
    assert torch.allclose(n(r).std(dim=(1, 2)), n(c).std(dim=(1, 2)), rtol=1e-4)
    assert not torch.allclose(n(x).std(dim=(1, 2)), n(c).std(dim=(1, 2)), rtol=1e-2)
    init = torch.randn(2, 3, 24, 3) * 0.1
    init = init - init[:, :1, :1]
    k = m.sample(a, 8, seed=0, initial_pose=init, guidance=3.0, guidance_rescale=0.5)
    assert torch.allclose(k[:, :3], init)
    for opt in ("guidance_from", "guidance_rescale"):
        with pytest.raises(MotionGenError, match=opt):
            m.sample(a, 8, seed=0, **{opt: 1.5})


def test_a_weaker_model_as_the_guide(tmp_path):
    """guide: the prediction guidance moves away from is another flow model's. The model guiding
    itself without an action is classifier-free guidance; with the action, it is no guidance at
    all (the two predictions agree); a weaker model moves the sample; a guide that normalises
    motion otherwise, or is of other conditions, is refused by name."""

    def saved(m, name):
        return _saved(m, tmp_path / name)

    m = _live(_model(shortcut=True))
    a = torch.tensor([0, 1, 2])
    me = saved(m, "me")
    cfg = m.sample(a, 20, seed=0, steps=2, guidance=2.0)
    unguided = m.sample(a, 20, seed=0, steps=2, guidance=1.0)
    own = m.sample(a, 20, seed=0, steps=2, guidance=2.0, guide=me, guide_condition="none")
    assert torch.allclose(own, cfg, atol=1e-5)
    assert torch.allclose(m.sample(a, 20, seed=0, steps=2, guidance=3.0, guide=me), unguided, atol=1e-5)
    weak = _model(shortcut=True, width=16)
    torch.manual_seed(3)
    for p in weak.parameters():
        torch.nn.init.normal_(p, std=0.1)
    weak.mean.copy_(m.mean), weak.std.copy_(m.std)
    auto = m.sample(a, 20, seed=0, steps=2, guidance=2.0, guide=saved(weak.eval(), "weak"))
    assert torch.isfinite(auto).all() and not torch.allclose(auto, unguided, atol=1e-3)
    assert torch.equal(m.sample(a, 20, seed=0, steps=2, guidance=1.0, guide=me), unguided)  # w = 1: not read
    weak.std.mul_(2)
    with pytest.raises(MotionGenError, match="guide .* normalises motion otherwise"):
        m.sample(a, 20, seed=0, guidance=2.0, guide=saved(weak, "other_stats"))
    plain = _live(_model())
    with pytest.raises(MotionGenError, match="guide .* step sizes"):
        m.sample(a, 20, seed=0, guidance=2.0, guide=saved(plain, "plain"))
    with pytest.raises(MotionGenError, match="guide_condition"):
        m.sample(a, 20, seed=0, guidance=2.0, guide=me, guide_condition="class")


def test_the_fast_gelu_is_torchs_tanh_gelu_and_trains_as_it():
    """TanhGELU outside autograd (in place, through the sigmoid) is torch's tanh GELU to float
    rounding, leaves its input as it was, and under autograd is torch's own, gradient included."""
    from motiongen.models.flow_net import TanhGELU

    x = torch.linspace(-12, 12, 4001)
    kept = x.clone()
    with torch.inference_mode():
        fast = TanhGELU()(x)
    assert torch.equal(x, kept)
    assert torch.allclose(fast, F.gelu(x, approximate="tanh"), atol=2e-6, rtol=0)
    with torch.no_grad():
        assert torch.allclose(TanhGELU()(x), fast, atol=0, rtol=0)
    y = x.clone().requires_grad_()
    TanhGELU()(y).sum().backward()
    z = x.clone().requires_grad_()
    F.gelu(z, approximate="tanh").sum().backward()
    assert torch.equal(y.grad, z.grad)


def test_blends_of_actions():
    m = _live(_model())
    w = torch.tensor([[1.0, 0.0, 0.0], [0.5, 0.5, 0.0]])
    x = m.sample(torch.tensor([0, 0]), 8, seed=0, action_weights=w)
    one = m.sample(
        torch.tensor([0]), 8, noise={k: v[:1] for k, v in m.make_noise(2, 8, torch.Generator().manual_seed(0)).items()}
    )
    assert torch.allclose(x[:1], one, atol=1e-5)


@pytest.mark.parametrize("kw", [{}, {"overlap": True, "accel_weight": 1.0}])
def test_a_tiny_model_learns_to_denoise(kw):
    """On one repeated motion per action, 150 steps bring the loss well below where it started:
    the loss can fail."""
    from motiongen.training.config import TrainConfig
    from motiongen.training.steps import SupervisedStep

    m = _model(prefix_prob=0.0, cond_drop=0.0, **kw)
    t = torch.linspace(0, 1, 16)[None, :, None, None]
    motion = torch.sin(6 * t + torch.arange(3.0)[:, None, None, None]) * torch.ones(3, 16, 24, 3) * 0.3
    batch = {"motion": motion.repeat(4, 1, 1, 1), "action": torch.arange(3).repeat(4)}
    step = SupervisedStep(m, m, TrainConfig(lr=3e-3, steps=150))
    first = np.mean([step.run(batch)["loss"] for _ in range(5)])
    for _ in range(140):
        logs = step.run(batch)
    assert logs["loss"] < 0.3 * first


def test_shortcut_model_is_told_its_step_size():
    """With `shortcut`, part of each batch trains one step of size d against two of d/2, and the
    sampler's step count picks the step-size level: 1 and 2 steps differ from plain flow's level."""
    m = _live(_model(shortcut=True, shortcut_share=0.5)).train()
    terms = m(_batch())
    assert {"recon", "velocity", "shortcut"} <= set(terms)
    sum(terms.values()).backward()
    assert m.step_size.weight.grad.abs().sum() > 0
    m.eval()
    a = torch.tensor([0, 1])
    one, two = m.sample(a, 8, seed=0, steps=1), m.sample(a, 8, seed=0, steps=2)
    assert torch.isfinite(one).all() and not torch.allclose(one, two)


def test_export_half_halves_parameters_and_keeps_buffers(tmp_path):
    """Shipped weights: parameters stored as float16, buffers (statistics, clip-length counts) as
    they were; the loaded model is float32 and samples what the original does to rounding."""
    from safetensors.torch import load_file

    from motiongen.models.registry import export_half, load_checkpoint

    m = _live(_model())
    m.length_counts.fill_(70000.0)  # beyond float16's range: must stay exact
    _saved(m, tmp_path / "full")
    export_half(tmp_path / "full", tmp_path / "half")
    state = load_file(str(tmp_path / "half" / "model.safetensors"))
    assert state["embed.weight"].dtype == torch.float16 and state["length_counts"].dtype == torch.float32
    assert (state["length_counts"] == 70000.0).all()
    half, _ = load_checkpoint(tmp_path / "half")
    assert next(half.parameters()).dtype == torch.float32
    a = torch.tensor([0, 1])
    assert torch.allclose(half.sample(a, 12, seed=0), m.sample(a, 12, seed=0), atol=1e-2)


def test_distillation_trains_one_unguided_step_towards_the_teachers_guided_steps(tmp_path):
    """A student (`teacher` set) is trained on the frozen teacher's guided sample from the same
    noise: its loss falls over a few steps, the teacher is not in the student's weights, and a
    teacher that normalises otherwise is refused."""
    from motiongen.training.config import TrainConfig
    from motiongen.training.steps import SupervisedStep

    teacher = _live(_model(shortcut=True))
    teacher(_batch())  # statistics
    _saved(teacher, tmp_path / "teacher")
    student = _model(shortcut=True, teacher=str(tmp_path / "teacher"), teacher_steps=2, teacher_guidance=2.0)
    other = _batch()
    with pytest.raises(MotionGenError, match="init_from"):
        student({**other, "motion": 2 * other["motion"]})  # its own statistics, not the teacher's
    student.load_state_dict(teacher.state_dict())
    terms = student.train()(_batch())
    assert set(terms) == {"distill_recon", "distill_velocity"}
    student.config.teacher_root_guidance = 1.0  # the teacher's path guided apart from its pose: another target
    other_terms = student(_batch())  # the same random draws: _batch() seeds torch
    assert not torch.allclose(other_terms["distill_recon"], terms["distill_recon"])
    student.config.teacher_root_guidance = None
    plain = student(_batch())["distill_recon"]  # the teacher loaded now: the same draws from here on
    student.config.teacher_guide, student.config.teacher_guide_condition = str(tmp_path / "teacher"), "none"
    student.teacher().guide_model(student.config.teacher_guide)  # loaded before the draws
    guided_by_itself = student(_batch())["distill_recon"]  # unconditioned: classifier-free guidance
    assert torch.allclose(guided_by_itself, plain, atol=1e-6)
    student.config.teacher_guide_condition = "action"  # itself with the action: no guidance at all
    assert not torch.allclose(student(_batch())["distill_recon"], plain, atol=1e-4)
    student.config.teacher_guide = ""
    assert not any(k.startswith("_teacher") for k in student.state_dict())
    step = SupervisedStep(student, student, TrainConfig(lr=3e-3, steps=60))
    batch = _batch()
    first = np.mean([step.run(batch)["loss"] for _ in range(3)])
    for _ in range(57):
        logs = step.run(batch)
    assert logs["loss"] < 0.7 * first


def test_adversarial_distillation_steps_the_student_and_its_critic_apart(tmp_path):
    """`adv_weight`: the student is trained by AdversarialStep against an action-conditioned
    critic. The critic's step changes only the critic, the student's step only the student; the
    critic learns to score real windows above the student's; the student's loss has the
    distillation terms and the adversarial one; the critic ignores padding; and the option
    without a teacher is refused."""
    from motiongen.training.config import TrainConfig
    from motiongen.training.steps import AdversarialStep

    teacher = _live(_model(shortcut=True))
    teacher(_batch())
    _saved(teacher, tmp_path / "teacher")
    student = _model(shortcut=True, teacher=str(tmp_path / "teacher"), teacher_steps=2, adv_weight=0.5)
    assert student.train_step == "adversarial" and _model().train_step == "supervised"
    fresh_critic = {k: v.clone() for k, v in student.critic.state_dict().items()}
    student.load_state_dict({**teacher.state_dict(), **{f"critic.{k}": v for k, v in fresh_critic.items()}})
    b = _batch()
    x = student.normalize(b["motion"])
    padded = x.clone()
    padded[1, 9:] = 7.0
    student.critic.eval()
    assert torch.allclose(student.critic(x, b["mask"], b["action"]), student.critic(padded, b["mask"], b["action"]))
    step = AdversarialStep(student, student, TrainConfig(lr=3e-3, steps=40))
    before = {k: v.clone() for k, v in student.state_dict().items()}
    logs = step.run(_batch())
    assert {"d_real", "d_fake", "g_distill_recon", "g_distill_velocity", "g_adv"} <= set(logs)
    after = student.state_dict()
    moved = {k for k in before if not torch.equal(before[k], after[k])}
    assert any(k.startswith("critic.") for k in moved) and any(not k.startswith("critic.") for k in moved)
    gen = {id(p) for p in student.generator_parameters()}
    assert gen.isdisjoint(id(p) for p in student.discriminator_parameters())
    assert len(gen) + len(list(student.discriminator_parameters())) == len(list(student.parameters()))
    for _ in range(39):
        logs = step.run(_batch())
    assert logs["d_gap"] > 0  # the critic tells real windows from the student's
    assert int(student.critic.steps) == 40
    waiting = _model(shortcut=True, teacher=str(tmp_path / "teacher"), teacher_steps=2, adv_weight=0.5, adv_warmup=2)
    waiting.load_state_dict(student.state_dict() | {"critic.steps": torch.tensor(0)})
    step = AdversarialStep(waiting, waiting, TrainConfig(lr=3e-3, steps=3))
    assert [step.run(_batch())["g_adv"] == 0 for _ in range(3)] == [True, True, False]  # the critic learns first
    with pytest.raises(MotionGenError, match="adv_weight"):
        _model(adv_weight=0.1)


def test_overlapping_tokens_as_matrix_products_are_the_convolutions():
    """The sampler's matrix-product form of the overlapping embedding and output equals the
    strided convolutions whose weights it holds, values and gradients."""
    from motiongen.models.flow_net import overlap_add, overlap_embed

    torch.manual_seed(0)
    P, C, W, D, N = 4, 9, 16, 6, 5
    conv, deconv = torch.nn.Conv1d(C, W, 2 * P, stride=P), torch.nn.ConvTranspose1d(W, D, 2 * P, stride=P)
    x, h = torch.randn(2, (N + 1) * P, C, requires_grad=True), torch.randn(2, N, W, requires_grad=True)
    pairs = [(conv(x.transpose(1, 2)).transpose(1, 2), overlap_embed(x, conv, P)),
             (deconv(h.transpose(1, 2)).transpose(1, 2), overlap_add(h, deconv, P))]  # fmt: skip
    for want, got in pairs:
        assert got.shape == want.shape and torch.allclose(got, want, atol=1e-5)
        g = torch.randn_like(want)
        a = torch.autograd.grad(want, (x, h, conv.weight, deconv.weight), g, allow_unused=True)
        b = torch.autograd.grad(got, (x, h, conv.weight, deconv.weight), g, allow_unused=True)
        assert all((u is None) == (v is None) and (u is None or torch.allclose(u, v, atol=1e-5)) for u, v in zip(a, b))


def test_ease_onto_continues_position_and_velocity_and_fades_out():
    """New frames shifted off a straight known path are moved back onto it: the first new frame
    is the last known one plus its velocity, the step after keeps that velocity to first order,
    and from `frames` on the new frames are untouched; a long motion with `blend` differs from
    one without only in the frames after each window's start."""
    from motiongen.models.flow import ease_onto

    t = torch.arange(20.0)[None, :, None, None] * torch.tensor([1.0, 0.5, 0.0])  # (1, 20, 1, 3): constant velocity
    known, truth = t[:, :8], t[:, 8:]
    new = truth + torch.tensor([0.3, -0.2, 0.1])  # a step at the seam
    eased = ease_onto(known, new, 6)
    assert torch.allclose(eased[:, 0], truth[:, 0], atol=1e-6)
    assert torch.allclose(eased[:, 6:], new[:, 6:])
    assert torch.allclose(eased[:, 1] - eased[:, 0], truth[:, 1] - truth[:, 0], atol=0.1)
    m = _live(_model())
    a = torch.tensor([0, 1])
    plain, blended = m.sample(a, 30, seed=0, blend=0), m.sample(a, 30, seed=0, blend=3)
    changed = (plain - blended).abs().amax(dim=(0, 2, 3)) > 1e-6
    assert changed.any() and not changed[:16].any()  # the first window (16 frames) knows nothing
    with pytest.raises(MotionGenError, match="blend"):
        m.sample(a, 30, seed=0, blend=-1)


def test_own_tails_replace_only_known_frames_with_the_models_own_root_offset_tail():
    """`own_tails` 1: every window that knows a prefix knows the model's own last frames instead,
    root-offset to the first of them; frames it does not know are the data's."""
    m = _live(_model(own_tails=1.0))
    m.train()
    m(_batch())  # statistics
    x = m.normalize(_batch()["motion"])
    known = torch.arange(16)[None] < torch.tensor([5, 0, 3, 8])[:, None]
    got, data_known = m._own_tails(x, torch.tensor([0, 1, 2, 0]), known)
    assert data_known.tolist() == [False, True, False, False]  # only the window that knows nothing keeps the data's
    assert torch.equal(got[~known], x[~known]) and not torch.allclose(got[known], x[known])
    first = m.denormalize(got)[:, 0, m.root]
    assert torch.allclose(first[[0, 2, 3]], torch.zeros(3, 3), atol=1e-5)
    deep = _live(_model(own_tails=1.0, own_tails_depth=3))  # the tail of a chain of windows: still only known frames
    deep.load_state_dict(m.state_dict())
    torch.manual_seed(1)
    chained, _ = deep._own_tails(x, torch.tensor([0, 1, 2, 0]), known)
    assert torch.equal(chained[~known], x[~known])
    assert torch.allclose(deep.denormalize(chained)[[0, 2, 3], 0, m.root], torch.zeros(3, 3), atol=1e-5)
    half = _live(_model(own_tails=0.5))  # a share: the windows not picked keep the data's frames, all of them
    half.load_state_dict(m.state_dict())
    torch.manual_seed(3)
    some, data_known = half._own_tails(x, torch.tensor([0, 1, 2, 0]), known)
    changed = (some != x).flatten(1).any(1)
    assert torch.equal(some[~known], x[~known]) and not changed[1]
    assert torch.equal(changed, ~data_known)
    with pytest.raises(MotionGenError, match="own_tails_depth"):
        _model(own_tails_depth=0)


def test_temperature_scales_the_starting_noise():
    """temperature T starts the flow from T times the noise: T = 1 is the default, and an
    out-of-range T is refused by name."""
    m = _live(_model())
    a = torch.tensor([0, 1])
    noise = m.make_noise(2, 16, torch.Generator().manual_seed(0))
    cold = m.sample(a, 16, noise=noise, temperature=0.5)
    scaled = m.sample(a, 16, noise={**noise, "eps": noise["eps"] * 0.5})
    assert torch.allclose(cold, scaled, atol=1e-6) and torch.allclose(m.sample(a, 16, noise=noise),
                                                                      m.sample(a, 16, noise=noise, temperature=1.0))  # fmt: skip
    with pytest.raises(MotionGenError, match="temperature"):
        m.sample(a, 16, seed=0, temperature=-1.0)


def _sub_model(**kw):
    """Three actions, the first with two sub-actions of 3 and 1 clips, the others one each."""
    subs = [{"name": "a1", "action": 0, "clips": 3}, {"name": "a2", "action": 0, "clips": 1},
            {"name": "b", "action": 1, "clips": 2}, {"name": "c", "action": 2, "clips": 2}]  # fmt: skip
    torch.manual_seed(0)
    cfg = FlowConfig(width=32, layers=1, heads=2, max_prefix=6, context=4, subactions=True, **kw)
    return MotionFlow(cfg, 24, 3, get_skeleton("smpl24"), 16, subs)


def test_sub_actions_are_trained_on_and_drawn_by_their_clips():
    m = _sub_model()
    assert m.action.num_embeddings == 5 and torch.allclose(
        m.sub_prior[0] / m.sub_prior[0].sum(), torch.tensor([0.75, 0.25, 0, 0])
    )
    with pytest.raises(MotionGenError, match="no sub-action labels"):
        m(_batch())
    batch = {**_batch(), "subaction": torch.tensor([1, 2, 3, 0])}
    _live(m).train()  # the label trained on is the sub-action
    la = _loss(m, batch)
    assert not torch.allclose(la, _loss(m, {**batch, "subaction": torch.tensor([0, 2, 3, 0])}))
    m.eval()  # sampling action 0 draws sub-action 0 for u below 0.75 and 1 above it
    u = torch.linspace(0.01, 0.99, 200)
    cond = m._cond(torch.zeros(200, dtype=torch.long), None, u)
    assert torch.equal(cond[u < 0.75], m.action.weight[0].expand(int((u < 0.75).sum()), -1))
    assert torch.equal(cond[u > 0.75], m.action.weight[1].expand(int((u > 0.75).sum()), -1))
    assert torch.equal(m._cond(torch.ones(3, dtype=torch.long), None, u[:3]), m.action.weight[2].expand(3, -1))
    noise = m.make_noise(2, 16, torch.Generator().manual_seed(0))
    assert set(noise) == {"eps", "u", "sub"} and set(_model().make_noise(2, 16)) == {"eps", "u"}
    a = m.sample(torch.zeros(2, dtype=torch.long), 16, noise={**noise, "sub": torch.tensor([0.1, 0.1])})
    b = m.sample(torch.zeros(2, dtype=torch.long), 16, noise={**noise, "sub": torch.tensor([0.9, 0.9])})
    assert not torch.allclose(a, b)


def test_sub_actions_need_data_that_has_them():
    facts = {"num_joints": 24, "num_classes": 3, "skeleton": get_skeleton("smpl24").to_dict(), "length": 16}
    with pytest.raises(MotionGenError, match="no sub-action labels"):
        MotionFlow.from_config(FlowConfig(width=32, heads=2, max_prefix=6, subactions=True), facts)


@pytest.mark.parametrize("kw", [{}, {"ends": "data"}])
def test_sampling_in_chunks_of_motions_is_sampling_all_at_once(monkeypatch, kw):
    """Sampling runs the network over SAMPLE_CHUNK motions at a time (for the CPU's caches): the
    motions are those of one pass over the whole batch, guided, rescaled, known frames and long
    motion included."""
    from motiongen.models import flow

    m = _live(_model(**kw))
    a = torch.tensor([0, 1, 2, 0, 1, 2, 0])
    opts = {"steps": 2, "guidance": 2.0, "guidance_rescale": 0.5}
    init = torch.randn(7, 3, 24, 3) * 0.1
    monkeypatch.setattr(flow, "SAMPLE_CHUNK", 1 << 30)
    whole = [m.sample(a, 12, seed=0, **opts), m.sample(a, 40, seed=0, **opts),
             m.sample(a, 12, seed=0, initial_pose=init - init[:, :1, :1], **opts)]  # fmt: skip
    monkeypatch.setattr(flow, "SAMPLE_CHUNK", 3)
    chunked = [m.sample(a, 12, seed=0, **opts), m.sample(a, 40, seed=0, **opts),
               m.sample(a, 12, seed=0, initial_pose=init - init[:, :1, :1], **opts)]  # fmt: skip
    for w, c in zip(whole, chunked):
        torch.testing.assert_close(c, w, rtol=0, atol=1e-5)


def test_mirror_flag_is_told_in_training_and_every_sample_is_unmirrored():
    """`mirror_flag`: the batcher says which windows it mirrored, the model trains with that flag,
    and samples are made as not mirrored (the flag's row 0), whatever row 1 holds."""
    from motiongen.data.batching import WindowBatcher

    sk = get_skeleton("smpl24")
    rng = np.random.default_rng(0)
    clips = [rng.normal(size=(20, 24, 3)) * 0.1 for _ in range(3)]
    flipped = WindowBatcher(clips, np.array([0, 1, 2]), sk, 16, 1.0, 0.5, seed=0, pad_mask=True)(0, 8)
    assert flipped["mirrored"].dtype == torch.long and set(flipped["mirrored"].tolist()) <= {0, 1}
    assert "mirrored" not in WindowBatcher(clips, np.array([0, 1, 2]), sk, 16, 1.0, 0.0, seed=0)(0, 8)
    m = _live(_model(mirror_flag=True))
    terms = m(flipped)
    assert all(torch.isfinite(v) for v in terms.values())
    sum(terms.values()).backward()
    assert m.mirrored.weight.grad is not None and m.mirrored.weight.grad.abs().sum() > 0
    with pytest.raises(MotionGenError, match="data.mirror"):
        m(_batch())
    a = torch.tensor([0, 1, 2])
    before = m.sample(a, 12, seed=0)
    with torch.no_grad():
        m.mirrored.weight[1].normal_()
    assert torch.equal(before, m.sample(a, 12, seed=0))
    with torch.no_grad():
        m.mirrored.weight[0].normal_()
    assert not torch.allclose(before, m.sample(a, 12, seed=0))
