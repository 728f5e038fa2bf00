"""One test mixin, run over every registered generator on its tiny config (`configs/tiny/NAME.yaml`):
output shape and units, same seed same motion, save/load gives identical output, initial poses
respected, declared options, and bad arguments refused with one line (diffusers' ModelTesterMixin)."""

from pathlib import Path

import numpy as np
import pytest
import torch

from motiongen.api import load_pretrained
from motiongen.errors import MotionGenError
from motiongen.models import MODELS, MotionGenerator
from motiongen.training.run import resolve_config, train

TINY = Path(__file__).resolve().parent.parent / "configs" / "tiny"
SEEN = ["warm_up", "walk", "sit"]  # the classes of the tiny data (conftest.humanact12_dir)
GENERATORS = sorted(name for name, cls in MODELS.items() if issubclass(cls, MotionGenerator))


class GeneratorMixin:
    name: str  # the registered model name

    @pytest.fixture
    def gen(self, tmp_path, humanact12_dir):
        config = TINY / f"{self.name}.yaml"
        assert config.exists(), f"every registered generator needs a tiny config: {config}"
        train(
            resolve_config(str(config), [f"data.path={humanact12_dir}", f"train.out_dir={tmp_path}"], None), quiet=True
        )
        return load_pretrained(tmp_path)

    def test_shape_and_units(self, gen):
        labels = np.array([0, 1, 1, 6])  # classes the tiny data has (warm_up, walk, sit)
        x = gen.sample_labels(labels, 7, seed=0)
        assert x.shape == (4, 7, gen.skeleton.num_joints, 3) and x.dtype == np.float32 and np.isfinite(x).all()
        raw = gen.model.sample(torch.as_tensor(labels), 7, torch.Generator().manual_seed(0))
        assert raw.shape == (4, 7, gen.skeleton.num_joints, 3)
        assert np.allclose(x, raw.numpy() / gen.scale, atol=1e-6)  # the API speaks dataset units

    def test_same_seed_same_motion(self, gen):
        a = gen.sample(["walk", "sit"], num=2, length=6, seed=3)
        assert np.array_equal(a, gen.sample(["walk", "sit"], num=2, length=6, seed=3))
        assert not np.array_equal(a, gen.sample(["walk", "sit"], num=2, length=6, seed=4))
        # batching does not change what a seed gives
        assert np.array_equal(a, gen.sample_labels(gen.action_indices(["walk"] * 2 + ["sit"] * 2), 6, 3, batch_size=4))

    def test_save_load_identical(self, gen, tmp_path):
        from motiongen.checkpoint import save_checkpoint

        save_checkpoint(tmp_path / "copy", gen.model, gen.meta)
        again = load_pretrained(tmp_path / "copy")
        assert np.array_equal(gen.sample(SEEN, length=5, seed=1), again.sample(SEEN, length=5, seed=1))

    def test_initial_pose_respected(self, gen):
        J = gen.skeleton.num_joints
        poses = np.random.default_rng(0).normal(size=(3, J, 3)).astype(np.float32)
        for init in (poses[0], poses):  # one pose, or the first K frames
            x = gen.sample_labels(np.array([0, 6]), 6, 0, initial_pose=init)
            k = 1 if init.ndim == 2 else len(init)
            assert np.allclose(x[:, :k], np.broadcast_to(init.reshape(k, J, 3), (2, k, J, 3)), atol=1e-5)

    def test_options_are_declared_with_defaults(self, gen):
        opts = gen.options
        assert set(opts) == set(gen.model.option_names())
        x = gen.sample_labels(np.array([0]), 4, 0)
        assert np.array_equal(x, gen.sample_labels(np.array([0]), 4, 0, **opts))

    @pytest.mark.parametrize(
        "kwargs, match",
        [
            ({"length": 0}, "length must be"),
            ({"labels": np.array([99])}, "action indices"),
            ({"initial_pose": np.zeros((2, 5, 3))}, "initial pose must be"),
            ({"initial_pose": np.full((1, 24, 3), np.nan)}, "NaN"),
            ({"initial_pose": np.zeros((9, 24, 3))}, "initial pose has 9 frames"),
            ({"seed": -1}, "seed must be"),
            ({"no_such_option": 1}, "no sampling option no_such_option"),
        ],
    )
    def test_bad_arguments_one_line(self, gen, kwargs, match):
        args = {"labels": np.array([0]), "length": 4, "seed": 0, **kwargs}
        with pytest.raises(MotionGenError, match=match) as e:
            gen.sample_labels(args.pop("labels"), args.pop("length"), args.pop("seed"), **args)
        assert len(str(e.value).splitlines()) == 1


for _name in GENERATORS:  # every registered generator gets the whole mixin
    globals()[f"Test_{_name}"] = type(f"Test_{_name}", (GeneratorMixin,), {"name": _name})


def test_every_generator_is_tested():
    assert GENERATORS and all(f"Test_{n}" in globals() for n in GENERATORS)
