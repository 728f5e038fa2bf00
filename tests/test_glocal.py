"""GlocalNet's own behaviour (the generator mixin covers the interface): its stages, long sampling,
continuity at key poses, diversity from one start, and masked padding."""

from pathlib import Path

import numpy as np
import pytest
import torch

from motiongen.api import load_pretrained
from motiongen.errors import MotionGenError
from motiongen.models.glocal import GlocalConfig, GlocalNet
from motiongen.skeleton import get_skeleton
from motiongen.training.recipe import load_recipe
from motiongen.training.run import train_phases

TINY = Path(__file__).resolve().parent.parent / "configs" / "tiny"


def _model(k=3):
    torch.manual_seed(0)
    return GlocalNet(GlocalConfig(key_every=k, hidden=16, latent=4, local_hidden=16), 24, 3, get_skeleton("smpl24"))


@pytest.mark.parametrize("stage, terms", [("global", {"key_joint", "key_flow", "kl", "init_joint", "init_kl"}),
                                          ("local", {"joint", "flow"}),
                                          ("joint", {"key_joint", "key_flow", "kl", "joint", "flow"})])  # fmt: skip
def test_each_stage_trains_its_own_part(stage, terms):
    m = _model()
    m.config.stage = stage
    batch = {"motion": torch.randn(4, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1, 2, 0])}
    out = m(batch)
    assert terms <= set(out)
    sum(v for k, v in out.items() if not k.startswith("_")).backward()
    has_grad = {n.split(".")[0] for n, p in m.named_parameters() if p.grad is not None and p.grad.abs().sum() > 0}
    assert ("local" in has_grad) == (stage != "global")
    assert ("dec_gru" in has_grad) == (stage != "local")


def test_local_latent_gives_detail_and_trains_its_posterior():
    """With local_latent LocGen is a conditional VAE: its posterior gets gradients in training, and
    samples from the same keys differ only between keys (LocGen's noise); keys stay exactly hit."""
    torch.manual_seed(0)
    cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, local_latent=3, stage="local")
    m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24"))
    out = m({"motion": torch.randn(4, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1, 2, 0])})
    assert "local_kl" in out
    sum(v for k, v in out.items() if not k.startswith("_")).backward()
    assert m.local_post[0].weight.grad.abs().sum() > 0
    m.eval()
    noise = m.make_noise(2, 13, torch.Generator().manual_seed(0))
    other = {**noise, "eps_local": torch.randn_like(noise["eps_local"])}
    a = torch.tensor([0, 2])
    x, y = m.sample(a, 13, noise=noise), m.sample(a, 13, noise=other)
    assert torch.allclose(x[:, ::3], y[:, ::3]) and not torch.allclose(x, y)
    with pytest.raises(MotionGenError, match="eps_local"):
        m.sample(a, 13, noise={"eps": noise["eps"], "eps0": noise["eps0"]})
    # local_temperature scales LocGen's noise alone: 0 is LocGen without noise, the keys stay
    quiet = m.sample(a, 13, noise={**noise, "eps_local": torch.zeros_like(noise["eps_local"])})
    assert torch.allclose(m.sample(a, 13, noise=noise, local_temperature=0.0), quiet)
    half = m.sample(a, 13, noise=noise, local_temperature=0.5)
    assert torch.allclose(half, m.sample(a, 13, noise={**noise, "eps_local": 0.5 * noise["eps_local"]}))
    assert torch.allclose(half[:, ::3], x[:, ::3]) and not torch.allclose(half, x)
    with pytest.raises(MotionGenError, match="local_temperature"):
        m.sample(a, 13, noise=noise, local_temperature=-1.0)


def test_local_kl_weight_weighs_locgen_kl_alone():
    """`local_kl_weight` scales LocGen's KL term only; unset, LocGen's KL weighs `kl_weight`."""
    batch = {"motion": torch.randn(4, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1, 2, 0])}
    out = {}
    for w in (None, 1e-4):
        torch.manual_seed(0)
        cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, local_latent=3, stage="joint",
                           kl_weight=1e-2, local_kl_weight=w)  # fmt: skip
        m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24"))
        torch.manual_seed(1)
        out[w] = m(batch)
    assert out[None]["local_kl"].item() == pytest.approx(1e-2 * out[None]["_local_kl_raw"].item(), rel=1e-5)
    assert out[1e-4]["local_kl"].item() == pytest.approx(1e-4 * out[1e-4]["_local_kl_raw"].item(), rel=1e-5)
    assert out[1e-4]["kl"].item() == out[None]["kl"].item()
    with pytest.raises(MotionGenError, match="local_kl_weight"):
        GlocalNet(GlocalConfig(local_latent=3, local_kl_weight=-1.0), 24, 3, get_skeleton("smpl24"))


def test_local_prior_is_learned_and_sampled():
    """With local_prior LocGen's latent prior is an MLP on its condition: it gets gradients through
    the KL, and sampling draws from it (local_temperature 0 decodes its mean, not zeros)."""
    torch.manual_seed(0)
    cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, local_latent=3, stage="joint",
                       local_prior=True)  # fmt: skip
    m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24"))
    out = m({"motion": torch.randn(4, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1, 2, 0])})
    sum(v for k, v in out.items() if not k.startswith("_")).backward()
    assert m.local_prior[0].weight.grad.abs().sum() > 0
    m.eval()
    a = torch.tensor([0, 2])
    noise = m.make_noise(2, 13, torch.Generator().manual_seed(0))
    mean = m.sample(a, 13, noise=noise, local_temperature=0.0)
    zero = {**noise, "eps_local": torch.zeros_like(noise["eps_local"])}
    assert torch.allclose(mean, m.sample(a, 13, noise=zero))
    with torch.no_grad():  # a prior mean of 0 and unit std would make it N(0, I) again
        m.local_prior[-1].weight.zero_()
        m.local_prior[-1].bias.zero_()
    assert torch.allclose(m.sample(a, 13, noise=noise), m.sample(a, 13, noise=noise, local_temperature=1.0))
    assert not torch.allclose(m.sample(a, 13, noise=zero), mean)


def test_local_prior_logvar_is_bounded():
    """The learned prior's log-variance is clamped at local_max_logvar (None: unclamped), so keys far
    from the data cannot make LocGen's noise huge; below the bound nothing changes."""
    torch.manual_seed(0)
    cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, local_latent=3, local_prior=True,
                       local_max_logvar=None)  # fmt: skip
    m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24")).eval()
    with torch.no_grad():
        m.local_prior[-1].bias[3:] = torch.tensor([50.0, -1.0, 0.5])  # log-variances: huge, below 0, above 0
    P, root, a = torch.randn(2, 5, 72), torch.randn(2, 5, 3), torch.eye(3)[[0, 1]]
    _, free = m._local_prior(P, root, a, None)
    m.config.local_max_logvar = 0.0
    mu, lv = m._local_prior(P, root, a, None)
    assert free.max() > 40 and lv.max() <= 0.0
    assert torch.equal(lv, free.clamp(max=0.0))
    assert (lv[..., 1] == free[..., 1]).any()  # values below the bound pass unchanged
    noise = m.make_noise(2, 13, torch.Generator().manual_seed(0))
    x = m.sample(torch.tensor([0, 1]), 13, noise=noise)
    assert x.abs().max() < 100  # with the bias at 50 unbounded, the noise std would be e^25


def test_padding_past_a_clip_is_masked():
    m = _model()
    m.config.stage = "local"
    x = torch.randn(2, 13, 24, 3) * 0.1
    mask = torch.ones(2, 13, dtype=torch.bool)
    mask[:, 7:] = False
    a = m({"motion": x, "action": torch.tensor([0, 1]), "mask": mask})
    y = x.clone()
    y[:, 7:] += 5.0  # what lies under the mask does not count
    b = m({"motion": y, "action": torch.tensor([0, 1]), "mask": mask})
    assert torch.allclose(a["joint"], b["joint"])


@pytest.mark.parametrize("length", [1, 2, 3, 4, 10, 1200])
def test_any_length_and_keys_are_hit_exactly(length):
    m = _model(k=3).eval()
    noise = m.make_noise(2, length, torch.Generator().manual_seed(0))
    x = m.sample(torch.tensor([0, 2]), length, noise=noise)
    assert x.shape == (2, length, 24, 3) and torch.isfinite(x).all()
    if length >= 4:  # LocGen's frames end where the next segment starts: continuous at every key
        step = (x[:, 1:] - x[:, :-1]).norm(dim=-1).mean(-1)  # (B, T-1)
        assert step.max() < 10 * step.median() + 1e-6


def test_context_keys_bounds_the_state_age():
    """With context_keys C the state is recomputed from the last C keys every C keys: up to key 2C
    the sampler is the unrefreshed one (the first refresh replays the whole history), later keys
    differ; a negative C is refused."""
    m = _model(k=1).eval()  # a key every frame: frames are keys
    noise = m.make_noise(2, 40, torch.Generator().manual_seed(0))
    a = torch.tensor([0, 2])
    plain = m.sample(a, 40, noise=noise)
    ctx = m.sample(a, 40, noise=noise, context_keys=4)
    assert torch.allclose(plain[:, :9], ctx[:, :9], atol=1e-5) and not torch.allclose(plain, ctx, atol=1e-3)
    with pytest.raises(MotionGenError, match="context_keys must be"):
        m.sample(a, 5, noise=m.make_noise(2, 5), context_keys=-1)


def test_sampling_cost_is_linear_in_length():
    import time

    m = _model(k=5).eval()
    a = torch.zeros(8, dtype=torch.long)

    def timed(T):
        best = 1e9
        for _ in range(3):
            t = time.perf_counter()
            m.sample(a, T, seed=0)
            best = min(best, time.perf_counter() - t)
        return best

    assert timed(1200) < 4 * 5 * timed(240) + 0.05  # 5x the frames: well under quadratic


def test_different_samples_and_actions_from_the_same_start(tmp_path, humanact12_dir):
    phases = load_recipe(TINY / "glocal.yaml", [f"data.path={humanact12_dir}", f"train.out_dir={tmp_path}"])
    train_phases(phases, "tiny", quiet=True)
    gen = load_pretrained(tmp_path)
    start = np.random.default_rng(0).normal(scale=0.1, size=(4, 24, 3)).astype(np.float32)
    same = gen.sample_labels(np.array([0, 0]), 20, 0, initial_pose=start)
    assert np.allclose(same[:, :4], start, atol=1e-5) and not np.allclose(same[0, 4:], same[1, 4:])
    other = gen.sample_labels(np.array([1, 1]), 20, 0, initial_pose=start)
    assert not np.allclose(same[:, 4:], other[:, 4:])


def test_init_stage_trains_the_initial_pose_generator_alone():
    """stage init: only the initial-pose generator's terms, so GloGen and LocGen get no gradient;
    its mixture prior learns (KL estimated with the posterior's sample)."""
    torch.manual_seed(0)
    cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, stage="init", init_components=3)
    m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24"))
    out = m({"motion": torch.randn(4, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1, 2, 0])})
    assert set(k for k in out if not k.startswith("_")) == {"init_joint", "init_kl"}
    sum(v for k, v in out.items() if not k.startswith("_")).backward()
    assert m.init_prior.weight.grad.abs().sum() > 0 and m.init_encoder[0].weight.grad.abs().sum() > 0
    assert all(p.grad is None for n, p in m.named_parameters() if not n.startswith("init_"))


def test_init_mixture_picks_components_by_weight():
    """The first pose's latent comes from the component that u0 picks through the class's weights."""
    torch.manual_seed(0)
    cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, init_components=2)
    m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24")).eval()
    with torch.no_grad():
        m.init_prior.weight.zero_()
        b = torch.zeros_like(m.init_prior.bias)
        b[:2] = torch.tensor([0.0, 3.0])  # weights 0.047 / 0.953
        b[2:6], b[10:14] = 5.0, -5.0  # component means
        b[6:10], b[14:18] = -20.0, -20.0  # log-variances (clamped to -10)
        m.init_prior.bias.copy_(b)
    a = torch.eye(3)[[0, 0]]
    seen = {}
    m.init_decoder = torch.nn.Identity()  # the latent itself, with the action after it
    for u, mean in [(0.01, 5.0), (0.5, -5.0), (0.99, -5.0)]:
        seen[u] = m._init_pose(a, torch.zeros(2, 4), torch.full((2,), u))[:, :4]
        assert torch.allclose(seen[u], torch.full((2, 4), mean))
    noise = GlocalNet(cfg, 24, 3, get_skeleton("smpl24")).make_noise(2, 13, torch.Generator().manual_seed(0))
    assert noise["u0"].shape == (2,)
    with pytest.raises(MotionGenError, match="u0"):
        GlocalNet(cfg, 24, 3, get_skeleton("smpl24")).sample(
            torch.tensor([0, 1]), 13, noise={k: v for k, v in noise.items() if k != "u0"}
        )


def test_prior_stage_fits_a_mixture_prior_to_the_frozen_posterior():
    """stage prior: only GloGen's prior learns (its KL to the posterior's latents); sampling with a
    mixture prior needs u, one uniform per key, and is repeatable."""
    torch.manual_seed(0)
    cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, stage="prior", prior_components=3)
    m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24"))
    out = m({"motion": torch.randn(4, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1, 2, 0])})
    assert set(k for k in out if not k.startswith("_")) == {"kl"}
    out["kl"].backward()
    assert all((p.grad is not None) == n.startswith("prior.") for n, p in m.named_parameters())
    m.config.stage = "joint"  # the other stages use the mixture's KL estimate too
    assert torch.isfinite(m({"motion": torch.randn(2, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1])})["kl"])
    m.eval()
    noise = m.make_noise(2, 13, torch.Generator().manual_seed(0))
    assert noise["u"].shape == (2, m._num_keys(13))
    x = m.sample(torch.tensor([0, 2]), 13, noise=noise)
    assert x.shape == (2, 13, 24, 3) and torch.equal(x, m.sample(torch.tensor([0, 2]), 13, noise=noise))
    other = {**noise, "u": -noise["u"]}  # other components, other keys
    assert not torch.allclose(x, m.sample(torch.tensor([0, 2]), 13, noise=other))
    with pytest.raises(MotionGenError, match="noise needs u "):
        m.sample(torch.tensor([0, 2]), 13, noise={k: v for k, v in noise.items() if k != "u"})


def test_prior_latent_input_feeds_the_previous_latent_the_same_in_every_path():
    """With prior_latent_input the prior reads z_{j-1}: the prior stage's one call over real keys
    gives the same parameters as stepping key by key, and the previous latent changes them."""
    torch.manual_seed(0)
    cfg = GlocalConfig(key_every=3, hidden=16, latent=4, local_hidden=16, prior_components=3, prior_latent_input=True)
    m = GlocalNet(cfg, 24, 3, get_skeleton("smpl24")).eval()
    y, a = torch.randn(2, 5, m.key_dim), torch.eye(3)[[0, 2]]
    zprev = torch.randn(2, 4, 4)
    whole, _ = m._prior(y[:, :-1], zprev, a)
    hp, hd, steps = None, None, []
    for j in range(4):
        prior, _, hp, hd, _ = m._step(y[:, j], zprev[:, j], a, hp, hd, None, z=torch.zeros(2, 4))
        steps.append(prior)
    for i, p in enumerate(whole):
        assert torch.allclose(p, torch.stack([s[i] for s in steps], 1), atol=1e-5)
    other, _ = m._prior(y[:, :-1], zprev + 1.0, a)
    assert not torch.allclose(whole[1], other[1])
    m.config.stage = "prior"
    out = m({"motion": torch.randn(2, 13, 24, 3) * 0.1, "action": torch.tensor([0, 1])})
    out["kl"].backward()
    assert all((p.grad is not None) == n.startswith("prior.") for n, p in m.named_parameters())
    noise = m.make_noise(2, 40, torch.Generator().manual_seed(0))
    x = m.sample(torch.tensor([0, 2]), 40, noise=noise, context_keys=4)
    assert x.shape == (2, 40, 24, 3) and torch.isfinite(x).all()


def test_causal_posterior_sees_no_later_key():
    """posterior: causal -- z_j's posterior depends on keys 0..j only; the bidirectional one on all."""
    torch.manual_seed(0)
    for kind, leaks in [("causal", False), ("bidirectional", True)]:
        m = GlocalNet(GlocalConfig(hidden=16, latent=4, posterior=kind), 24, 3, get_skeleton("smpl24"))
        y, a = torch.randn(2, 6, m.key_dim), torch.eye(3)[[0, 2]]
        later = y.clone()
        later[:, 4:] += 1.0
        mu, _, _, _ = m._posterior(y, a)
        mu2, _, _, _ = m._posterior(later, a)
        assert torch.allclose(mu[:, 4:], mu2[:, 4:]) is False
        assert torch.allclose(mu[:, :4], mu2[:, :4]) is not leaks
