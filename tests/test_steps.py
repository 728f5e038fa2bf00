"""The trainer runs any step class on any batches, and fitted models save like trained ones."""

from dataclasses import dataclass

import numpy as np
import pytest
import torch
from torch import nn

from motiongen.api import load_pretrained
from motiongen.models import MODELS, MotionGenerator, register_model
from motiongen.training.config import TrainConfig
from motiongen.training.recipe import load_recipe
from motiongen.training.run import resolve_config, train, train_phases
from motiongen.training.steps import ImagePool
from motiongen.training.trainer import CheckpointHook, HookBase, Trainer


class ToyGAN(nn.Module):
    """2-D points: a linear generator from noise, an MLP discriminator (non-saturating GAN loss)."""

    train_step = "adversarial"

    def __init__(self):
        super().__init__()
        self.gen = nn.Linear(2, 2)
        self.disc = nn.Sequential(nn.Linear(2, 16), nn.LeakyReLU(0.2), nn.Linear(16, 1))

    def generator_parameters(self):
        return self.gen.parameters()

    def discriminator_parameters(self):
        return self.disc.parameters()

    def generate(self, batch):
        return self.gen(torch.randn(len(batch["points"]), 2))

    def discriminator_losses(self, batch, fake):
        bce = nn.functional.binary_cross_entropy_with_logits
        real, fake = self.disc(batch["points"]), self.disc(fake.detach())
        return {"real": bce(real, torch.ones_like(real)), "fake": bce(fake, torch.zeros_like(fake))}

    def generator_losses(self, batch, fake):
        out = self.disc(fake)
        return {"adv": nn.functional.binary_cross_entropy_with_logits(out, torch.ones_like(out))}


def points(step, batch_size, rank=0, world=1):
    """Batches that are not 3D joints: points around (3, -1)."""
    rng = np.random.default_rng(step)
    return {"points": torch.tensor(rng.normal([3.0, -1.0], 0.3, size=(batch_size, 2)), dtype=torch.float32)}


class _Stop(HookBase):
    def __init__(self, step):
        self.step, self.calls = step, []

    def before_train(self, trainer):
        self.calls.append("before_train")

    def before_step(self, trainer, step):
        self.calls.append(f"before_step {step}")

    def after_step(self, trainer, step, logs):
        if step == self.step:
            raise KeyboardInterrupt


def _gan_trainer(tmp_path, name, hooks=()):
    torch.manual_seed(0)
    cfg = TrainConfig(steps=8, batch_size=16, lr=1e-2, image_pool=4, discriminator_lr_ratio=0.5,
                      out_dir=str(tmp_path / name))  # fmt: skip
    return Trainer(ToyGAN(), cfg, points, {"run": {}}, [CheckpointHook(4), *hooks])


def test_adversarial_step_two_optimizers_and_exact_resume(tmp_path):
    full = _gan_trainer(tmp_path, "full").fit()
    opt = full.stepper.optimizers
    assert opt["discriminator"].param_groups[0]["initial_lr"] == pytest.approx(
        0.5 * opt["generator"].param_groups[0]["initial_lr"]
    )
    assert {"d_real", "d_fake", "d_loss", "g_adv", "g_loss", "loss"} <= set(full.history[-1])
    state = torch.load(tmp_path / "full" / "checkpoint" / "trainer_state.pt", weights_only=True)
    assert set(state["optimizers"]) == {"generator", "discriminator"} and len(state["pool"]["items"]) == 4
    stop = _Stop(6)
    with pytest.raises(KeyboardInterrupt):
        _gan_trainer(tmp_path, "part", [stop]).fit()
    assert stop.calls[:2] == ["before_train", "before_step 0"]
    resumed = _gan_trainer(tmp_path, "part2")
    resumed.model.load_state_dict(_weights(tmp_path / "part"))
    resumed.load_state_dict(torch.load(tmp_path / "part" / "checkpoint" / "trainer_state.pt", weights_only=True))
    assert resumed.step == 6  # the interrupt saved the step it stopped at
    resumed.fit()
    assert [h["loss"] for h in resumed.history] == pytest.approx([h["loss"] for h in full.history], abs=1e-6)
    for k, v in full.model.state_dict().items():
        assert torch.allclose(v, resumed.model.state_dict()[k], atol=1e-6), k


def _weights(folder):
    from safetensors.torch import load_file

    return load_file(str(folder / "checkpoint" / "model.safetensors"))


def test_image_pool_keeps_past_fakes():
    torch.manual_seed(0)
    pool = ImagePool(3)
    first = pool.query(torch.arange(3.0)[:, None])
    assert torch.equal(first, torch.arange(3.0)[:, None])  # filling up: returned as given
    out = pool.query(torch.full((20, 1), 9.0))
    assert (out != 9).any() and (out == 9).any()  # some swapped for stored ones, some not
    assert torch.equal(ImagePool(0).query(torch.ones(2, 1)), torch.ones(2, 1))


@dataclass
class MeanPoseConfig:
    name: str = "test_mean_pose"


class MeanPose(MotionGenerator):
    """A generator fitted in closed form: every class's mean root-offset pose, held still."""

    config_class = MeanPoseConfig
    train_step = None  # fitted by fit(dataset), not trained by steps

    @classmethod
    def from_config(cls, cfg, facts):
        return cls(cfg, facts["num_joints"], facts["num_classes"])

    def __init__(self, cfg, num_joints, num_classes):
        super().__init__()
        self.config, self.num_joints, self.num_classes = cfg, num_joints, num_classes
        self.register_buffer("means_", torch.zeros(num_classes, num_joints, 3))

    def fit(self, ds):
        for c in range(self.num_classes):
            clips = [x - x[:1, :1] for x, a in zip(ds.clips, ds.actions) if a == c]
            if clips:
                self.means_[c] = torch.tensor(np.concatenate(clips).mean(0))
        return self

    def _sample(self, action, length, noise, generator, initial_pose, action_weights):
        x = self.means_[action][:, None].expand(-1, length, -1, -1).clone()
        if initial_pose is not None:
            x[:, : initial_pose.shape[1]] = initial_pose
        return x


@pytest.fixture
def mean_pose_registered():
    register_model("test_mean_pose")(MeanPose)
    yield
    MODELS.pop("test_mean_pose")


def test_fitted_model_saves_and_loads_like_a_trained_one(tmp_path, humanact12_dir, mean_pose_registered):
    (tmp_path / "fit.yaml").write_text("model: {name: test_mean_pose}\n")
    cfg = resolve_config(
        str(tmp_path / "fit.yaml"), [f"data.path={humanact12_dir}", f"train.out_dir={tmp_path / 'r'}"], None
    )
    fitted = train(cfg, quiet=True)
    assert (
        train_phases(
            load_recipe(tmp_path / "fit.yaml", [f"data.path={humanact12_dir}", f"train.out_dir={tmp_path / 'r'}"]),
            "fit",
            quiet=True,
        )
        is None
    )  # done: not refitted
    gen = load_pretrained(tmp_path / "r")
    assert gen.meta["data"]["modality"] == "joints3d" and gen.meta["run"]["model"]["name"] == "test_mean_pose"
    x = gen.sample(["warm_up", "sit"], length=3, seed=0)
    assert x.shape == (2, 3, 24, 3) and np.allclose(x[0, 0], fitted.means_[0].numpy(), atol=1e-6)
