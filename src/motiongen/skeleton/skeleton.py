"""Skeleton layouts: joint names, the kinematic tree, drawing chains, mirror pairs, rest pose.

A skeleton's rest pose is given as unit bone directions (in the skeleton's own data frame) and
default bone lengths; `offsets` (J, 3) = direction * length is what kinematics uses. The built-in
bone lengths are medians measured on the real datasets.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from motiongen.errors import MotionGenError


@dataclass(frozen=True)
class Skeleton:
    name: str
    joint_names: tuple[str, ...]
    parents: tuple[int, ...]  # parents[root] == -1
    rest_directions: tuple[tuple[float, float, float], ...]  # (J, 3), root row ignored
    bone_lengths: tuple[float, ...]  # (J,), length of the bone parent -> joint, root 0
    chains: tuple[tuple[int, ...], ...] = ()  # polylines for drawing; derived if empty
    mirror_pairs: tuple[tuple[int, int], ...] = ()  # (left, right) joint pairs
    root: int = 0
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)  # unit vector pointing up in data coords
    units: str = "m"
    metres_per_unit: float = 1.0
    fps: float = 20.0  # the native frame rate of data recorded on this layout
    foot_joints: tuple[int, ...] = field(default=())  # used by foot-skating measures
    dims: int = 3  # 2: image-plane poses, stored as (x, y, 0) in pixels (y down), drawn without depth

    def __post_init__(self) -> None:
        J = len(self.joint_names)
        if len(self.parents) != J or len(self.rest_directions) != J or len(self.bone_lengths) != J:
            raise MotionGenError(
                f"skeleton {self.name!r}: joint_names, parents, rest_directions and bone_lengths "
                f"must all have {J} entries"
            )
        roots = [j for j, p in enumerate(self.parents) if p < 0]
        if roots != [self.root]:
            raise MotionGenError(f"skeleton {self.name!r}: exactly one root (joint {self.root}) must have parent -1")
        for j, p in enumerate(self.parents):
            if p >= J or not _is_ancestor_free(self.parents, j):
                raise MotionGenError(f"skeleton {self.name!r}: parent of joint {j} is invalid ({p})")
        if self.dims not in (2, 3):
            raise MotionGenError(f"skeleton {self.name!r}: dims must be 2 or 3, not {self.dims}")
        if not self.chains:
            object.__setattr__(self, "chains", _chains_from_parents(self.parents))

    # ---- derived facts -------------------------------------------------------------------------
    @property
    def num_joints(self) -> int:
        return len(self.joint_names)

    @property
    def offsets(self) -> np.ndarray:
        """(J, 3) rest offset of each joint from its parent, in data units."""
        d = np.asarray(self.rest_directions, dtype=np.float64)
        n = np.linalg.norm(d, axis=1, keepdims=True)
        d = np.divide(d, n, out=np.zeros_like(d), where=n > 0)
        return d * np.asarray(self.bone_lengths)[:, None]

    @property
    def order(self) -> list[int]:
        """Joints sorted so that each parent comes before its children."""
        out, todo = [], [self.root]
        while todo:
            j = todo.pop(0)
            out.append(j)
            todo += [c for c, p in enumerate(self.parents) if p == j]
        return out

    @property
    def children(self) -> list[list[int]]:
        return [[c for c, p in enumerate(self.parents) if p == j] for j in range(self.num_joints)]

    @property
    def bones(self) -> list[tuple[int, int]]:
        """(parent, child) pairs."""
        return [(p, j) for j, p in enumerate(self.parents) if p >= 0]

    @property
    def mirror_permutation(self) -> list[int]:
        perm = list(range(self.num_joints))
        for a, b in self.mirror_pairs:
            perm[a], perm[b] = b, a
        return perm

    def adjacency(self) -> np.ndarray:
        """(J, J) symmetric 0/1 adjacency of the kinematic tree, without self-loops."""
        A = np.zeros((self.num_joints, self.num_joints), dtype=np.float32)
        for p, c in self.bones:
            A[p, c] = A[c, p] = 1.0
        return A

    def with_bone_lengths(self, lengths: np.ndarray) -> Skeleton:
        return replace(self, bone_lengths=tuple(float(v) for v in lengths))

    def bone_lengths_of(self, positions: np.ndarray) -> np.ndarray:
        """Mean bone lengths (J,) of a motion (..., J, 3); root entry 0."""
        x = np.asarray(positions, dtype=np.float64).reshape(-1, self.num_joints, 3)
        par = np.array([max(p, 0) for p in self.parents])
        lengths = np.linalg.norm(x - x[:, par], axis=-1).mean(0)
        lengths[self.root] = 0.0
        return lengths

    def bone_scale(self, positions: np.ndarray) -> float:
        """The median bone length of a motion (..., J, 3): what a check of its units compares."""
        x = np.asarray(positions, dtype=np.float64).reshape(-1, self.num_joints, 3)
        child = [j for j, p in enumerate(self.parents) if p >= 0]
        return float(np.median(np.linalg.norm(x[:, child] - x[:, [self.parents[j] for j in child]], axis=-1)))

    def nominal_bone_scale(self) -> float:
        """The median of the skeleton's own bone lengths: `bone_scale` of a motion in its units."""
        return float(np.median([self.bone_lengths[j] for j, p in enumerate(self.parents) if p >= 0]))

    # ---- serialisation -------------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        return json.loads(json.dumps(d))  # tuples -> lists

    @classmethod
    def from_dict(cls, d: dict) -> Skeleton:
        try:
            J = len(d["joint_names"])
            kw = dict(
                name=str(d.get("name", "custom")),
                joint_names=tuple(d["joint_names"]),
                parents=tuple(int(p) for p in d["parents"]),
                rest_directions=tuple(tuple(float(v) for v in r) for r in d.get("rest_directions", [[0, 1, 0]] * J)),
                bone_lengths=tuple(float(v) for v in d.get("bone_lengths", [1.0] * J)),
                chains=tuple(tuple(int(j) for j in c) for c in d.get("chains", ())),
                mirror_pairs=tuple((int(a), int(b)) for a, b in d.get("mirror_pairs", ())),
                up=tuple(float(v) for v in d.get("up", (0.0, 1.0, 0.0))),
                units=str(d.get("units", "m")),
                metres_per_unit=float(d.get("metres_per_unit", 1.0)),
                fps=float(d.get("fps", 20.0)),
                foot_joints=tuple(int(j) for j in d.get("foot_joints", ())),
                dims=int(d.get("dims", 3)),
            )
            kw["root"] = int(d.get("root", kw["parents"].index(-1)))
        except (KeyError, TypeError, ValueError) as e:
            raise MotionGenError(f"skeleton description is malformed: {type(e).__name__}: {e}") from None
        return cls(**kw)

    def save_json(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def from_json(cls, path: str | Path) -> Skeleton:
        try:
            d = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise MotionGenError(f"{path}: not a readable skeleton JSON file ({e})") from None
        try:
            return cls.from_dict(d)
        except MotionGenError as e:
            raise MotionGenError(f"{path}: {e}") from None

    @classmethod
    def from_hierarchy(cls, name: str, joint_names: list[str], parents: list[int], offsets: np.ndarray) -> Skeleton:
        """A skeleton from a joint hierarchy with rest offsets (J, 3), as a BVH file gives it;
        left/right pairs are guessed from the joint names."""
        offsets = np.asarray(offsets, dtype=np.float64)
        return cls(
            name=name,
            joint_names=tuple(joint_names),
            parents=tuple(parents),
            rest_directions=tuple(tuple(float(v) for v in o) for o in offsets),
            bone_lengths=tuple(float(v) for v in np.linalg.norm(offsets, axis=1)),
            mirror_pairs=_guess_mirror_pairs(list(joint_names)),
            units="bvh",
        )

    def matches_hierarchy(self, joint_names: list[str], parents: list[int]) -> list[int] | None:
        """The column order that puts a hierarchy's joints into this skeleton's order, if its joint
        names (spaces as underscores, any case) and parent links are this skeleton's; else None."""
        key = [n.replace(" ", "_").lower() for n in joint_names]
        mine = [n.replace(" ", "_").lower() for n in self.joint_names]
        if sorted(key) != sorted(mine) or len(set(key)) != len(key):
            return None
        order = [key.index(n) for n in mine]  # order[j]: the hierarchy's index of our joint j
        for j, p in enumerate(self.parents):
            theirs = parents[order[j]]
            if (p < 0) != (theirs < 0) or (p >= 0 and theirs != order[p]):
                return None
        return order


def _is_ancestor_free(parents: tuple[int, ...], j: int) -> bool:
    """True if following parents from j reaches the root without a cycle."""
    seen = set()
    while j >= 0:
        if j in seen:
            return False
        seen.add(j)
        j = parents[j]
    return True


def _chains_from_parents(parents: tuple[int, ...]) -> tuple[tuple[int, ...], ...]:
    """Split the tree into polylines, each starting at the root or at a branching joint."""
    children = [[c for c, p in enumerate(parents) if p == j] for j in range(len(parents))]
    chains = []
    for start in (j for j in range(len(parents)) if parents[j] < 0 or len(children[j]) > 1):
        for c in children[start]:
            chain = [start, c]
            while len(children[chain[-1]]) == 1:
                chain.append(children[chain[-1]][0])
            chains.append(tuple(chain))
    return tuple(chains)


def _guess_mirror_pairs(names: list[str]) -> tuple[tuple[int, int], ...]:
    pairs = []
    low = [n.lower() for n in names]
    for i, n in enumerate(low):
        for a, b in (("left", "right"), ("l_", "r_"), ("_l", "_r")):
            if a in n:
                other = n.replace(a, b)
                if other in low:
                    pairs.append((i, low.index(other)))
                break
    return tuple(pairs)


# ---- built-in layouts ----------------------------------------------------------------------------

_SMPL_NAMES = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
    "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "left_hand", "right_hand",
)  # fmt: skip
_SMPL_PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21)
# A T-pose in a y-up frame facing +z, left = +x (SMPL's own convention). HumanAct12 itself is in
# camera coordinates with y pointing down; IK absorbs that in the root rotation.
_L, _R, _UP, _DOWN = (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)
_SMPL_DIRS = (
    (0, 0, 0), (0.6, -0.8, 0), (-0.6, -0.8, 0), _UP, _DOWN, _DOWN, _UP, _DOWN, _DOWN, _UP,
    (0, -0.45, 0.9), (0, -0.45, 0.9), _UP, (0.6, 0.8, 0), (-0.6, 0.8, 0), _UP, _L, _R, _L, _R, _L, _R, _L, _R,
)  # fmt: skip
_SMPL_LENGTHS = (
    0.0, 0.105, 0.1101, 0.1213, 0.3645, 0.3619, 0.1312, 0.3944, 0.3878, 0.0543, 0.136, 0.1413, 0.2163,
    0.1358, 0.1434, 0.1037, 0.1275, 0.1213, 0.2455, 0.2539, 0.2493, 0.2565, 0.0852, 0.0882,
)  # fmt: skip

SMPL24 = Skeleton(
    name="smpl24",
    joint_names=_SMPL_NAMES,
    parents=_SMPL_PARENTS,
    rest_directions=_SMPL_DIRS,
    bone_lengths=_SMPL_LENGTHS,
    chains=((0, 1, 4, 7, 10), (0, 2, 5, 8, 11), (0, 3, 6, 9, 12, 15), (9, 13, 16, 18, 20, 22), (9, 14, 17, 19, 21, 23)),
    mirror_pairs=((1, 2), (4, 5), (7, 8), (10, 11), (13, 14), (16, 17), (18, 19), (20, 21), (22, 23)),
    up=(0.0, -1.0, 0.0),
    units="m",
    metres_per_unit=1.0,
    fps=20.0,
    foot_joints=(7, 8, 10, 11),
)

_CMU_NAMES = (
    "pelvis", "chest", "neck", "head",
    "left_shoulder", "left_elbow", "left_wrist", "left_hand",
    "right_shoulder", "right_elbow", "right_wrist", "right_hand",
    "left_hip", "left_knee", "left_ankle", "left_toe",
    "right_hip", "right_knee", "right_ankle", "right_toe",
)  # fmt: skip
_CMU_PARENTS = (-1, 0, 1, 2, 1, 4, 5, 6, 1, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18)
_CMU_DIRS = (
    (0, 0, 0), _UP, _UP, _UP, (0.8, -0.6, 0), _L, _L, _L, (-0.8, -0.6, 0), _R, _R, _R,
    (0.7, -0.7, 0), _DOWN, _DOWN, (0, 0, 1), (-0.7, -0.7, 0), _DOWN, _DOWN, (0, 0, 1),
)  # fmt: skip
_CMU_LENGTHS = (
    0.0, 6.1347, 3.3251, 1.7119, 3.4535, 5.0417, 3.4525, 2.2736, 3.4286, 5.232, 3.4804, 2.2716,
    2.4758, 7.0347, 7.6014, 2.9957, 2.4449, 7.1242, 7.5427, 3.0891,
)  # fmt: skip

CMU20 = Skeleton(
    name="cmu20",
    joint_names=_CMU_NAMES,
    parents=_CMU_PARENTS,
    rest_directions=_CMU_DIRS,
    bone_lengths=_CMU_LENGTHS,
    chains=((0, 1, 2, 3), (0, 12, 13, 14, 15), (0, 16, 17, 18, 19), (1, 4, 5, 6, 7), (1, 8, 9, 10, 11)),
    mirror_pairs=((4, 8), (5, 9), (6, 10), (7, 11), (12, 16), (13, 17), (14, 18), (15, 19)),
    up=(0.0, 1.0, 0.0),
    units="cmu",  # CMU ASF length unit: 1/0.45 inch
    metres_per_unit=0.0254 / 0.45,
    fps=12.0,
    foot_joints=(14, 15, 18, 19),
)

# A 2D layout of 15 joints read off MediaPipe's 33 pose landmarks (`MEDIAPIPE_INDEX`; pelvis and
# neck are the midpoints of the hips and of the shoulders). Image coordinates: x to the right, y
# down, in pixels of the frame the pose was read from, stored as (x, y, 0). Left and right are
# the person's own (a person facing the camera has their left side on the image's right).
_MP_NAMES = (
    "pelvis", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    "neck", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
)  # fmt: skip
MEDIAPIPE_INDEX = ((23, 24), 23, 24, 25, 26, 27, 28, (11, 12), 0, 11, 12, 13, 14, 15, 16)  # a pair: its midpoint
_MP_PARENTS = (-1, 0, 0, 1, 2, 3, 4, 0, 7, 7, 7, 9, 10, 11, 12)
_IMG_DOWN, _IMG_UP = (0, 1, 0), (0, -1, 0)
_MP_DIRS = (
    (0, 0, 0), (1, 0, 0), (-1, 0, 0), _IMG_DOWN, _IMG_DOWN, _IMG_DOWN, _IMG_DOWN, _IMG_UP, _IMG_UP,
    (1, 0, 0), (-1, 0, 0), _IMG_DOWN, _IMG_DOWN, _IMG_DOWN, _IMG_DOWN,
)  # fmt: skip
# medians on Weizmann's 64x64 frames (MediaPipe poses, bench/pose_detection.py), in pixels
_MP_LENGTHS = (0.0, 2.5, 2.5, 8.5, 8.5, 8.5, 8.5, 12.0, 4.5, 4.0, 4.0, 5.5, 5.5, 5.0, 5.0)
MEDIAPIPE15 = Skeleton(
    name="mediapipe15",
    joint_names=_MP_NAMES,
    parents=_MP_PARENTS,
    rest_directions=_MP_DIRS,
    bone_lengths=_MP_LENGTHS,
    chains=((0, 1, 3, 5), (0, 2, 4, 6), (0, 7, 8), (7, 9, 11, 13), (7, 10, 12, 14)),
    mirror_pairs=((1, 2), (3, 4), (5, 6), (9, 10), (11, 12), (13, 14)),
    up=(0.0, -1.0, 0.0),
    units="px",
    metres_per_unit=0.04,  # a person of 1.7 m is about 42 px tall in a Weizmann frame
    fps=25.0,
    foot_joints=(5, 6),
    dims=2,
)


def to_z_up(x: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Rotate data coordinates (..., 3) into a right-handed frame whose z is the skeleton's up."""
    u = np.asarray(skeleton.up, dtype=np.float64)
    u = u / np.linalg.norm(u)
    ref = np.eye(3)[int(np.argmin(np.abs(u)))]
    h = ref - ref.dot(u) * u
    h /= np.linalg.norm(h)
    f = np.cross(u, h)
    r = np.stack([h, f, u], axis=1)  # new coordinates = x @ r
    x = np.asarray(x)
    if np.isin(r, (-1.0, 0.0, 1.0)).all():  # an axis-aligned up (every built-in skeleton): a signed
        out = np.empty(x.shape, dtype=np.float64)  # permutation, the product's values without its passes
        for k, src in enumerate(np.abs(r).argmax(0)):
            np.multiply(x[..., src], r[src, k], out=out[..., k])
        return out
    # one (points, 3) @ (3, 3) product: on (N, T, J, 3) directly numpy loops over N*T tiny ones
    return (x.astype(np.float64).reshape(-1, 3) @ r).reshape(x.shape)


def unit_mixup(ratio: float) -> str | None:
    """For the ratio of a motion's bone scale to the expected one: None when it is 0.2..5 (the same
    units), else the unit the motion is likely in where metres were expected."""
    if 0.2 < ratio < 5:
        return None
    units = {1000: "millimetres", 100: "centimetres", 0.001: "kilometres"}
    return units[min(units, key=lambda u: abs(np.log10(max(ratio, 1e-300) / u)))]


_REGISTRY: dict[str, Skeleton] = {"smpl24": SMPL24, "cmu20": CMU20, "mediapipe15": MEDIAPIPE15}


def register_skeleton(skeleton: Skeleton) -> None:
    _REGISTRY[skeleton.name] = skeleton


def registered_skeletons() -> list[Skeleton]:
    return list(_REGISTRY.values())


def builtin_skeleton(name: str) -> Skeleton:
    """A registered layout by name only: what a name read from a file (a motion file's
    `skeleton`, a folder's skeleton.json) may mean, so that a file never makes us open a path."""
    s = str(name)
    if s in _REGISTRY:
        return _REGISTRY[s]
    raise MotionGenError(f"unknown skeleton {s[:80]!r}: a file may name one of {sorted(_REGISTRY)} "
                         "(or carry its own layout in skeleton_json)")  # fmt: skip


def get_skeleton(name_or_path: str | Path) -> Skeleton:
    """A built-in layout by name, or a user's layout from a .json file (a .bvh file's hierarchy:
    `motiongen.data.bvh.read_bvh_skeleton`)."""
    s = str(name_or_path)
    if s in _REGISTRY:
        return _REGISTRY[s]
    p = Path(s)
    if p.suffix.lower() == ".json" and p.exists():
        return Skeleton.from_json(p)
    raise MotionGenError(f"unknown skeleton {s!r}: use one of {sorted(_REGISTRY)} or a .json file")


def mirror_pose(pose, perm: list[int], width: float):
    """2D poses (..., J, 2+) in pixels of frames `width` wide, numpy or torch, as seen in the frames
    mirrored left-right: x -> width - x (pixel i spans [i, i + 1)), joint j taken from joint perm[j]."""
    out = pose[..., perm, :]  # indexing by a list copies, in numpy and in torch
    out[..., 0] = width - out[..., 0]
    return out
