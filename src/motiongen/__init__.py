"""motiongen: action-conditioned 3D human motion generation, evaluation and rendering."""

__version__ = "0.1.0"

# the shipped generator `motiongen sample`, `interpolate`, `demo` and `make demo` use when none is named
DEFAULT_GENERATOR = "flow_humanact12_1step"
# the shipped video model `motiongen video`, the API and `make demo` use when none is named (run 18:
# the limb warp, docs/experiments.md)
DEFAULT_VIDEO_MODEL = "video_weizmann_limb"

from motiongen.errors import MotionGenError  # noqa: E402

__all__ = ["DEFAULT_GENERATOR", "DEFAULT_VIDEO_MODEL", "MotionGenError", "__version__"]
