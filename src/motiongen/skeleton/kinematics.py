"""Forward and inverse kinematics on a fixed rest pose, batched and differentiable (PyTorch).

Conventions: positions (..., J, 3); local rotations (..., J, 3, 3) rotate a joint's children
relative to its parent's frame; offsets (J, 3) are the rest vectors parent -> joint. The global
rotation of joint j is G_j = G_parent(j) @ L_j and x_j = x_parent(j) + G_parent(j) @ offset_j.
"""

from __future__ import annotations

from typing import Sequence

import torch

from motiongen.skeleton.skeleton import Skeleton


def _order(parents: Sequence[int]) -> list[int]:
    root = list(parents).index(-1)
    out, todo = [], [root]
    while todo:
        j = todo.pop(0)
        out.append(j)
        todo += [c for c, p in enumerate(parents) if p == j]
    return out


def forward_kinematics(
    root_translation: torch.Tensor,  # (..., 3)
    local_rotations: torch.Tensor,  # (..., J, 3, 3)
    offsets: torch.Tensor,  # (J, 3) or (..., J, 3)
    parents: Sequence[int],
) -> torch.Tensor:
    """Joint positions (..., J, 3) from a root translation, local rotations and bone offsets."""
    J = len(parents)
    offsets = offsets.to(local_rotations.dtype).expand(*local_rotations.shape[:-3], J, 3)
    pos: list[torch.Tensor | None] = [None] * J
    rot: list[torch.Tensor | None] = [None] * J
    for j in _order(parents):
        p = parents[j]
        if p < 0:
            pos[j], rot[j] = root_translation, local_rotations[..., j, :, :]
        else:
            pos[j] = pos[p] + (rot[p] @ offsets[..., j, :, None])[..., 0]
            rot[j] = rot[p] @ local_rotations[..., j, :, :]
    return torch.stack(pos, dim=-2)


def _swing(a: torch.Tensor, b: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """Smallest rotation (..., 3, 3) taking unit vectors a to b (Rodrigues)."""
    v = torch.linalg.cross(a, b)
    c = (a * b).sum(-1)
    K = _skew(v)
    I = torch.eye(3, dtype=a.dtype, device=a.device).expand(K.shape)
    R = I + K + K @ K / (1.0 + c).clamp_min(eps)[..., None, None]
    # Opposite vectors: rotate 180 degrees about any axis perpendicular to a.
    helper = torch.where(
        a[..., :1].abs() < 0.9, torch.tensor([1.0, 0, 0], dtype=a.dtype), torch.tensor([0, 1.0, 0], dtype=a.dtype)
    )
    axis = torch.nn.functional.normalize(torch.linalg.cross(a, helper), dim=-1)
    R_flip = 2 * axis[..., :, None] * axis[..., None, :] - I
    return torch.where((c < -1 + 1e-6)[..., None, None], R_flip, R)


def _skew(v: torch.Tensor) -> torch.Tensor:
    z = torch.zeros_like(v[..., 0])
    return torch.stack(
        [
            torch.stack([z, -v[..., 2], v[..., 1]], -1),
            torch.stack([v[..., 2], z, -v[..., 0]], -1),
            torch.stack([-v[..., 1], v[..., 0], z], -1),
        ],
        -2,
    )


def _kabsch(src: torch.Tensor, dst: torch.Tensor) -> torch.Tensor:
    """Rotation R (..., 3, 3) minimising sum_k |R src_k - dst_k|^2 for src, dst (..., K, 3).

    With K = 2 (or coplanar vectors) the cross products are added as a third correspondence,
    so the cross-covariance has full rank and the SVD's gradient stays finite.
    """
    if src.shape[-2] >= 2:
        src = torch.cat([src, torch.linalg.cross(src[..., 0, :], src[..., 1, :])[..., None, :]], -2)
        dst = torch.cat([dst, torch.linalg.cross(dst[..., 0, :], dst[..., 1, :])[..., None, :]], -2)
    H = src.transpose(-1, -2) @ dst  # (..., 3, 3)
    U, _, Vh = torch.linalg.svd(H)
    V = Vh.transpose(-1, -2)
    d = torch.sign(torch.linalg.det(V @ U.transpose(-1, -2)))
    D = torch.diag_embed(torch.stack([torch.ones_like(d), torch.ones_like(d), d], -1))
    return V @ D @ U.transpose(-1, -2)


def inverse_kinematics(
    positions: torch.Tensor,  # (..., J, 3)
    offsets: torch.Tensor,  # (J, 3)
    parents: Sequence[int],
) -> tuple[torch.Tensor, torch.Tensor]:
    """Root translation (..., 3) and local rotations (..., J, 3, 3) that reproduce `positions`.

    Each joint's global rotation aligns its rest child offsets with the observed child vectors:
    one child gives the smallest (swing) rotation on top of the parent's, so twist is inherited;
    several children give a least-squares (Kabsch) fit. Leaves get the identity. For positions
    produced by FK on the same offsets, FK(IK(x)) == x up to round-off.
    """
    J = len(parents)
    offsets = offsets.to(positions.dtype)
    children = [[c for c, p in enumerate(parents) if p == j] for j in range(J)]
    batch = positions.shape[:-2]
    I = torch.eye(3, dtype=positions.dtype, device=positions.device).expand(*batch, 3, 3)
    glob: list[torch.Tensor | None] = [None] * J
    for j in _order(parents):
        p = parents[j]
        parent_rot = I if p < 0 else glob[p]
        kids = children[j]
        if not kids:
            glob[j] = parent_rot
        elif len(kids) == 1:
            c = kids[0]
            rest = torch.nn.functional.normalize(offsets[c].expand(*batch, 3), dim=-1)
            rest = (parent_rot @ rest[..., None])[..., 0]
            cur = torch.nn.functional.normalize(positions[..., c, :] - positions[..., j, :], dim=-1)
            glob[j] = _swing(rest, cur) @ parent_rot
        else:
            src = offsets[kids].expand(*batch, len(kids), 3)
            dst = positions[..., kids, :] - positions[..., j : j + 1, :]
            glob[j] = _kabsch(src, dst)
    G = torch.stack(glob, dim=-3)  # (..., J, 3, 3)
    par = [max(p, 0) for p in parents]
    G_parent = torch.where(
        torch.tensor([p < 0 for p in parents], device=G.device)[:, None, None], I[..., None, :, :], G[..., par, :, :]
    )
    local = G_parent.transpose(-1, -2) @ G
    return positions[..., list(parents).index(-1), :], local


def skeleton_fk(skeleton: Skeleton, root_translation: torch.Tensor, local_rotations: torch.Tensor) -> torch.Tensor:
    return forward_kinematics(root_translation, local_rotations, torch.as_tensor(skeleton.offsets), skeleton.parents)


def skeleton_ik(skeleton: Skeleton, positions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    return inverse_kinematics(positions, torch.as_tensor(skeleton.offsets), skeleton.parents)


def positions_to_lie(positions: torch.Tensor, offsets: torch.Tensor, parents: Sequence[int]) -> torch.Tensor:
    """Joint positions (..., J, 3) -> Lie-algebra pose vectors (..., 3 + 3J): the root position, then
    each joint's local rotation as an axis-angle vector (IK on `offsets`)."""
    root, local = inverse_kinematics(positions, offsets, parents)
    import roma  # imported here: it pulls in torch._dynamo (~1 s), which only the Lie variant needs

    return torch.cat([root, roma.rotmat_to_rotvec(local).flatten(-2)], -1)


def lie_to_positions(pose: torch.Tensor, offsets: torch.Tensor, parents: Sequence[int]) -> torch.Tensor:
    """Lie-algebra pose vectors (..., 3 + 3J) -> joint positions (..., J, 3) by FK on `offsets`."""
    import roma

    local = roma.rotvec_to_rotmat(pose[..., 3:].unflatten(-1, (len(parents), 3)))
    return forward_kinematics(pose[..., :3], local, offsets, parents)


def fit_rest_offsets(positions: torch.Tensor, skeleton: Skeleton) -> torch.Tensor:
    """Rest offsets (J, 3) for one subject's motion (T, J, 3): the skeleton's rest directions with
    the motion's mean bone lengths, except that the children of a branching joint (pelvis, chest)
    keep the subject's own rigid arrangement, found by aligning each frame to the rest pose and
    averaging. With these, IK on a rigid-skeleton recording (SMPL joints) is exact.
    """
    x = positions.to(torch.float64)
    offsets = torch.as_tensor(skeleton.with_bone_lengths(skeleton.bone_lengths_of(x.numpy())).offsets)
    for j, kids in enumerate(skeleton.children):
        if len(kids) < 2:
            continue
        dst = x[:, kids, :] - x[:, j : j + 1, :]  # (T, K, 3)
        R = _kabsch(offsets[kids].expand_as(dst), dst)  # (T, 3, 3)
        offsets[kids] = (R.transpose(-1, -2) @ dst.transpose(-1, -2)).transpose(-1, -2).mean(0)
    return offsets
