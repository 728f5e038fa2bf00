from motiongen.data.dataset import MotionDataset, check_motion, load_npy_clip
from motiongen.data.motionfile import MotionFile, load_motions, save_motions
from motiongen.data.readers import CMU_ACTIONS, HUMANACT12_ACTIONS, detect_format, load_dataset

__all__ = [
    "MotionDataset", "MotionFile", "load_dataset", "detect_format", "load_motions", "save_motions",
    "check_motion", "load_npy_clip", "HUMANACT12_ACTIONS", "CMU_ACTIONS",
]  # fmt: skip
