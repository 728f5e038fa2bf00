"""motiongen: action-conditioned 3D human motion generation, evaluation and rendering."""

__version__ = "0.1.0"

from motiongen.errors import MotionGenError  # noqa: E402

__all__ = ["MotionGenError", "__version__"]
