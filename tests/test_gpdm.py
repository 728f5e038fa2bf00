"""The GPDM: its objective and likelihood against numerical gradients, Algorithm 1 on a known
trajectory, sampling, the latent plot, and (with MOTIONGEN_DATA) the shipped models."""

import math

import numpy as np
import pytest
import torch

from motiongen.errors import MotionGenError
from motiongen.models.gpdm import GPDM, ClassGPDM, GPDMConfig, catmull_rom, pose_features

F64 = torch.float64


def circle_sequences(n_seq=3, n=24, dim=9, seed=0):
    """Points going round a circle (a cyclic motion) seen through one fixed random linear map, with
    noise: each sequence starts at another phase; `seed` draws the speeds and the noise."""
    A = np.random.default_rng(123).normal(size=(2, dim))
    rng = np.random.default_rng(seed)
    out = []
    for s in range(n_seq):
        phase = 2 * math.pi * (s / n_seq + np.cumsum(rng.uniform(0.06, 0.11, n)))  # uneven speed
        z = np.stack([np.cos(phase), np.sin(phase)], 1)
        out.append(z @ A + 0.05 * rng.normal(size=(n, dim)))
    return out


@pytest.fixture(scope="module")
def fitted():
    cfg = GPDMConfig(iterations=4, lbfgs_steps=20)
    log = []
    m = ClassGPDM(9, 3).fit(circle_sequences(), cfg, log)
    return m, log


def test_objective_gradient_matches_finite_differences():
    m = ClassGPDM(9, 3)
    Y = torch.tensor(np.concatenate(circle_sequences(2, 8)), dtype=F64)
    Yc = (Y - Y.mean(0)) / Y.std()
    starts = torch.tensor([0, 8])
    X = torch.randn(16, 3, dtype=F64)
    la = torch.tensor([0.9, 1.0, 0.1, math.e], dtype=F64).log()
    lb = torch.tensor([1.0, math.e], dtype=F64).log()
    w = torch.rand(9, dtype=F64) + 0.5
    for balanced in (False, True):
        assert torch.autograd.gradcheck(
            lambda X, la, lb, w, balanced=balanced: m.neg_log_posterior(X, la, lb, w, Yc, starts, balanced),
            (X.requires_grad_(), la.requires_grad_(), lb.requires_grad_(), w.requires_grad_()),
        )


def test_closed_form_w_is_the_optimum():
    m = ClassGPDM(9, 3)
    Y = torch.tensor(np.concatenate(circle_sequences(2, 8)), dtype=F64)
    Yc = (Y - Y.mean(0)) / Y.std()
    X, starts = torch.randn(16, 3, dtype=F64), torch.tensor([0, 8])
    la, lb = torch.zeros(4, dtype=F64), torch.zeros(2, dtype=F64)
    w = m._closed_form_w(X, lb, Yc, 1e3).requires_grad_(True)
    m.neg_log_posterior(X, la, lb, w, Yc, starts).backward()
    assert w.grad.abs().max() < 1e-8


def test_fit_lowers_the_objective_and_keeps_clips_apart(fitted):
    m, log = fitted
    assert all(b <= a + 1e-6 for a, b in zip(log, log[1:])), log  # each round improves the posterior
    assert m.X_.shape == (72, 3) and m.starts_.tolist() == [0, 24, 48] and m.X_.dtype == F64
    assert len(m._pairs(72, m.starts_)[0]) == 69  # no dynamics pair across two clips
    # the observation GP reproduces the training poses from their latents
    mu, _ = m.predict_pose(m.X_)
    assert (mu - m.Y_.double()).abs().max() < 0.25  # the data noise is 0.05


def test_dynamics_continue_the_cycle(fitted):
    """Mean prediction from a training latent stays on the cycle and keeps going round it."""
    m, _ = fitted
    x = [m.X_[:1]]
    for _ in range(30):
        x.append(m.predict_next(x[-1])[0])
    y = m.predict_pose(torch.cat(x))[0].numpy()
    data = np.concatenate(circle_sequences())
    V = np.linalg.svd(data - data.mean(0), full_matrices=False)[2][:2]
    z = (y - data.mean(0)) @ V.T
    r, r_data = np.linalg.norm(z, axis=1), np.linalg.norm((data - data.mean(0)) @ V.T, axis=1)
    assert 0.8 * r_data.min() < r.min() and r.max() < 1.2 * r_data.max()  # on the (elliptic) cycle
    angle = np.unwrap(np.arctan2(z[:, 1], z[:, 0]))
    assert abs(angle[-1] - angle[0]) > math.pi  # it moved more than half a turn, not stuck at a point


def test_project_lands_near_its_pose_and_nearest_on_a_trajectory(fitted):
    """Eq. 18's projection explains an unseen pose at least as well as the nearest training latent
    it starts from; steps=0 returns that training latent itself (the `start_latent="nearest"` start)."""
    m, _ = fitted
    y = torch.tensor(circle_sequences(1, 6, seed=5)[0], dtype=F64) * 1.3  # another body's poses
    dims = torch.ones(9, dtype=torch.bool)
    near, proj = m.project(y, dims, steps=0), m.project(y, dims)
    exact = "donot_use_mm_for_euclid_dist"  # the matrix-product form rounds an exact match to ~1e-8
    assert bool((torch.cdist(near, m.X_, compute_mode=exact).min(1).values == 0).all())  # on the fitted trajectories
    assert float(m._pose_nll(y, proj, dims).sum()) <= float(m._pose_nll(y, near, dims).sum()) + 1e-9
    assert float(torch.cdist(proj, m.X_).min(1).values.max()) > 0  # it moved off them


def test_likelihood_gradient_numerically(fitted):
    m, _ = fitted
    y = torch.tensor(circle_sequences(1, 6, seed=3)[0], dtype=F64)[None]
    x = m.map_latents(y)
    # with the latents held: exact
    assert torch.autograd.gradcheck(lambda y: m.path_log_likelihood(y, x), (y.clone().requires_grad_(),))

    # the profile likelihood (latents re-optimised for every pose sequence) against central differences
    def profile(y):
        return m.path_log_likelihood(y, m.map_latents(y, steps=1500)).sum()

    yg = y.clone().requires_grad_(True)
    profile(yg).backward()
    rng = np.random.default_rng(0)
    for _ in range(4):
        i, j = int(rng.integers(6)), int(rng.integers(9))
        h = 1e-4
        e = torch.zeros_like(y)
        e[0, i, j] = h
        numeric = (profile(y + e) - profile(y - e)) / (2 * h)
        assert abs(float(numeric) - float(yg.grad[0, i, j])) < 1e-3 * max(1.0, abs(float(numeric)))


def test_likelihood_prefers_smooth_motion(fitted):
    m, _ = fitted
    y = torch.tensor(circle_sequences(1, 20, seed=5)[0], dtype=F64)[None]
    noisy = y + 0.3 * torch.randn(y.shape, generator=torch.Generator().manual_seed(0), dtype=F64)
    assert m.path_log_likelihood(y, m.map_latents(y)) > m.path_log_likelihood(noisy, m.map_latents(noisy)) + 10


def test_catmull_rom_passes_through_its_points():
    P = torch.randn(2, 5, 3, dtype=F64)
    assert torch.allclose(catmull_rom(P, torch.arange(5, dtype=F64)), P)
    assert catmull_rom(P, torch.linspace(0, 4, 17, dtype=F64)).shape == (2, 17, 3)


def test_pose_features_layout():
    x = torch.randn(7, 24, 3)
    y = pose_features(x, 0, 2, torch.tensor([0.0, 1.0, 0.0]))  # frames 0, 2, 4, 6; y up
    assert y.shape == (4, 3 * 23 + 3)
    d = x[2, 0] - x[0, 0]
    assert torch.allclose(y[1, -3:], torch.stack([d[0], d[1], d[2]]))  # horizontal step; height over frame 0
    assert torch.allclose(y[0, [-3, -1]], y[1, [-3, -1]]) and y[0, -2] == 0
    assert torch.allclose(y[3, -2], x[6, 0, 1] - x[0, 0, 1])
    assert torch.allclose(y[2, :3], x[4, 1] - x[4, 0])


def test_root_smooth_low_passes_the_root_only():
    """model.root_smooth: the root's jitter is taken out of the fitted pose vectors, the body about
    the root is the same, and a still root stays still."""
    rng = np.random.default_rng(0)
    T = 40
    clip = rng.normal(size=(1, 5, 3)).repeat(T, 0) + 0.3 * rng.normal(size=(T, 5, 3))
    clip[:, :, 0] += 0.05 * np.arange(T)[:, None]  # the person walks along x at 0.05 per frame
    rough, smooth = (GPDM(GPDMConfig(root_smooth=s, frame_step=1), 5, 1, up=(0, 1, 0)).class_sequences(
        [clip], np.random.default_rng(0))[0] for s in (0.0, 3.0))  # fmt: skip
    assert np.allclose(rough[:, :-3], smooth[:, :-3], atol=1e-5)  # the root-centred body
    step_rough, step_smooth = rough[5:-5, -3], smooth[5:-5, -3]  # the root's step along x
    assert np.abs(step_smooth - 0.05).mean() < 0.3 * np.abs(step_rough - 0.05).mean()
    with pytest.raises(MotionGenError, match="root_smooth=-1"):
        GPDM(GPDMConfig(root_smooth=-1.0), 5, 1)


def test_config_ranges_refused():
    with pytest.raises(MotionGenError, match="model.max_frames=1 is out of range"):
        GPDM(GPDMConfig(max_frames=1), 24, 3)


@pytest.fixture
def tiny_gpdm(tmp_path, humanact12_dir):
    """The folder of a GPDM fitted by the tiny recipe on the synthetic data (3 of 12 classes)."""
    from motiongen.training.run import resolve_config, train

    cfg = resolve_config("configs/tiny/gpdm.yaml", [f"data.path={humanact12_dir}", f"train.out_dir={tmp_path}"], None)
    train(cfg, quiet=True)
    return tmp_path


def test_unfitted_class_refused(tiny_gpdm):
    from motiongen.api import load_pretrained

    gen = load_pretrained(tiny_gpdm)
    with pytest.raises(MotionGenError, match="no model of class 2 .*no clip of it"):
        gen.sample("run", length=5, seed=0)
    x = gen.sample("walk", num=3, length=40, seed=0, sampler="hmc")
    assert x.shape == (3, 40, 24, 3) and np.isfinite(x).all()


def test_evaluate_with_a_text_option(tiny_gpdm, eval_dir, capsys):
    """`evaluate --sampler hmc` (a string-valued option) names its row after it."""
    from motiongen.cli import main

    argv = ["evaluate", "--data", str(eval_dir), "--checkpoint", str(tiny_gpdm), "--reps", "1", "--no-mmd",
            "--quiet", "--sampler", "hmc"]  # fmt: skip
    assert main(argv) == 0
    assert "(sampler hmc)" in capsys.readouterr().out


def test_plot_cli(tiny_gpdm, tmp_path):
    from motiongen.cli import main

    assert main(["gpdm", "plot", str(tiny_gpdm), "--out", str(tmp_path / "latents.png")]) == 0
    from PIL import Image

    im = np.asarray(Image.open(tmp_path / "latents.png").convert("L"))
    assert im.shape[0] > 100 and im.std() > 5  # drawn, not blank


def test_shipped_gpdm_starts_from_another_class_pose(real_data):
    """A start pose no training clip of the class has (a pose from another class) gives a body:
    bones keep their length and the feet the floor, as well as from the class's own starts."""
    from motiongen.api import load_pretrained
    from motiongen.data import load_dataset
    from motiongen.metrics.core import bone_length_std, ground_penetration
    from motiongen.skeleton import to_z_up

    gen = load_pretrained("gpdm_humanact12")
    ds = load_dataset(real_data / "humanact12")
    sit = next(c for c, a in zip(ds.clips, ds.actions) if a == ds.action_index("sit") and len(c) > 40)
    start = sit[40] - sit[:1, :1][0]  # a pose from a sitting clip
    x = gen.sample("run", num=8, length=60, seed=0, initial_pose=start)
    own = gen.sample("run", num=8, length=60, seed=0)  # from the class's training starts
    parents = gen.skeleton.parents
    # as rigid as its usual samples, give or take the one step from the given pose's own bones to the
    # model's (5 mm: the balanced GPDM's own samples keep their bones to 3 mm)
    assert bone_length_std(x, parents) < 1.5 * bone_length_std(own, parents) + 0.005
    sink = ground_penetration(to_z_up(x, gen.skeleton))
    assert sink < 1.5 * ground_penetration(to_z_up(own, gen.skeleton)) + 0.01  # metres
