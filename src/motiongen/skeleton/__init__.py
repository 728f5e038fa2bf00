from motiongen.skeleton.kinematics import forward_kinematics, inverse_kinematics
from motiongen.skeleton.skeleton import Skeleton, get_skeleton, register_skeleton

__all__ = ["Skeleton", "get_skeleton", "register_skeleton", "forward_kinematics", "inverse_kinematics"]
