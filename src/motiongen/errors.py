"""One exception type for every user-facing problem: the CLI prints its message as one line."""


class MotionGenError(Exception):
    """Bad input or a failed operation, with a message that names the file and the problem."""
