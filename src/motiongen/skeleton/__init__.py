from motiongen.skeleton.kinematics import forward_kinematics, inverse_kinematics
from motiongen.skeleton.skeleton import (
    Skeleton,
    builtin_skeleton,
    get_skeleton,
    mirror_pose,
    register_skeleton,
    registered_skeletons,
    to_z_up,
)

__all__ = [
    "Skeleton",
    "builtin_skeleton",
    "get_skeleton",
    "mirror_pose",
    "register_skeleton",
    "registered_skeletons",
    "forward_kinematics",
    "inverse_kinematics",
    "to_z_up",
]
