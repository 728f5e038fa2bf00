from motiongen.skeleton.kinematics import forward_kinematics, inverse_kinematics
from motiongen.skeleton.skeleton import Skeleton, get_skeleton, register_skeleton, to_z_up

__all__ = ["Skeleton", "get_skeleton", "register_skeleton", "forward_kinematics", "inverse_kinematics", "to_z_up"]
