import json

import numpy as np
import pytest
import torch

from conftest import random_motion
from motiongen.errors import MotionGenError
from motiongen.skeleton import Skeleton, get_skeleton, to_z_up
from motiongen.skeleton.kinematics import (
    fit_rest_offsets,
    forward_kinematics,
    inverse_kinematics,
    skeleton_fk,
    skeleton_ik,
)


@pytest.mark.parametrize("name,J", [("smpl24", 24), ("cmu20", 20)])
def test_builtin_layouts_are_consistent(name, J):
    sk = get_skeleton(name)
    assert sk.num_joints == J
    assert sorted(sk.order) == list(range(J))
    drawn = {tuple(sorted(e)) for c in sk.chains for e in zip(c[:-1], c[1:])}
    assert drawn == {tuple(sorted(b)) for b in sk.bones}  # the chains draw every bone once
    perm = sk.mirror_permutation
    assert [perm[p] for p in perm] == list(range(J))
    for a, b in sk.mirror_pairs:
        assert sk.joint_names[a].startswith("left") and sk.joint_names[b].startswith("right")


def test_json_roundtrip(tmp_path):
    sk = get_skeleton("cmu20")
    sk.save_json(tmp_path / "s.json")
    assert get_skeleton(tmp_path / "s.json") == sk


def test_bad_skeleton_json(tmp_path):
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"joint_names": ["a", "b"], "parents": [-1, 5]}))
    with pytest.raises(MotionGenError, match="s.json"):
        Skeleton.from_json(f)
    f.write_text("{not json")
    with pytest.raises(MotionGenError, match="not a readable skeleton"):
        Skeleton.from_json(f)
    with pytest.raises(MotionGenError, match="unknown skeleton"):
        get_skeleton("nope")


def test_derived_chains_cover_tree():
    sk = Skeleton.from_dict({"name": "t", "joint_names": list("abcde"), "parents": [-1, 0, 1, 1, 0]})
    drawn = {e for c in sk.chains for e in zip(c[:-1], c[1:])}
    assert drawn == set(sk.bones)


@pytest.mark.parametrize("name", ["smpl24", "cmu20"])
def test_fk_ik_roundtrip_random_rotations(name):
    from scipy.spatial.transform import Rotation

    sk = get_skeleton(name)
    rot = torch.tensor(Rotation.random(8 * sk.num_joints, random_state=1).as_matrix()).reshape(8, sk.num_joints, 3, 3)
    x = skeleton_fk(sk, torch.randn(8, 3, dtype=torch.float64), rot)
    t, local = skeleton_ik(sk, x)
    assert (skeleton_fk(sk, t, local) - x).abs().max() < 1e-4
    # rotations are proper
    eye = torch.eye(3, dtype=local.dtype)
    assert torch.allclose(local @ local.transpose(-1, -2), eye.expand_as(local), atol=1e-8)


def test_fk_ik_float32_batched_and_differentiable():
    sk = get_skeleton("smpl24")
    x = torch.tensor(random_motion("smpl24", 10, 0)).reshape(2, 5, 24, 3).requires_grad_(True)
    t, local = skeleton_ik(sk, x)
    y = skeleton_fk(sk, t, local)
    assert y.shape == x.shape and (y - x).abs().max() < 1e-4
    y.square().sum().backward()
    assert torch.isfinite(x.grad).all() and x.grad.abs().sum() > 0


def test_fit_rest_offsets_exact_on_rigid_subject():
    """A subject with other proportions than the rest pose: IK on fitted offsets is exact."""
    sk = get_skeleton("smpl24")
    rng = np.random.default_rng(0)
    subject = sk.with_bone_lengths(np.array(sk.bone_lengths) * rng.uniform(0.8, 1.2, 24))
    offsets = torch.tensor(subject.offsets) + torch.tensor(rng.normal(scale=0.02, size=(24, 3)))
    from scipy.spatial.transform import Rotation

    rot = torch.tensor(Rotation.random(6 * 24, random_state=2).as_matrix()).reshape(6, 24, 3, 3)
    x = forward_kinematics(torch.zeros(6, 3, dtype=torch.float64), rot, offsets, sk.parents)
    fitted = fit_rest_offsets(x, sk)
    t, local = inverse_kinematics(x, fitted, sk.parents)
    assert (forward_kinematics(t, local, fitted, sk.parents) - x).abs().max() < 1e-6


@pytest.mark.parametrize("name", ["smpl24", "cmu20"])
def test_to_z_up_is_a_rotation_with_up_as_z(name):
    """Axis-aligned ups take the signed-permutation path: the same values as the general product;
    a tilted up goes through the product and still maps the up vector to z."""
    import dataclasses

    sk = get_skeleton(name)
    x = random_motion(name, 2, 0)[None].astype(np.float32)  # (1, T, J, 3)
    r = to_z_up(np.eye(3), sk)  # the rotation's rows: where each data axis goes
    assert np.array_equal(to_z_up(x, sk), (x.astype(np.float64).reshape(-1, 3) @ r).reshape(x.shape))
    assert np.allclose(to_z_up(np.asarray(sk.up, float), sk), [0, 0, 1])
    assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1)  # a proper rotation
    tilted = dataclasses.replace(sk, up=(0.0, 0.6, 0.8))
    assert np.allclose(to_z_up(np.array([0.0, 0.6, 0.8]), tilted), [0, 0, 1])
    y = to_z_up(x, tilted)
    assert np.allclose(np.linalg.norm(y, axis=-1), np.linalg.norm(x, axis=-1), atol=1e-6)
