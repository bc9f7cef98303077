"""The exception tree of hwpg and the exit codes it maps to.

Exit codes are an interface for shell scripts:

- 0: success
- 1: unexpected runtime error (a bug, an I/O failure)
- 2: bad input (command script, robot file, HDF5 file, option)
- 3: a plan that is physically unacceptable (unreachable, infeasible, fell)
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_RUNTIME = 1
EXIT_BAD_INPUT = 2
EXIT_REJECTED = 3


class HwpgError(Exception):
    """Base of every error hwpg reports to the user as one line."""

    exit_code = EXIT_RUNTIME


class BadInput(HwpgError):
    """The user's input is wrong: exit code 2."""

    exit_code = EXIT_BAD_INPUT


class ScriptError(BadInput):
    """An error in a command script, located at ``file:line:col``."""

    def __init__(self, message: str, *, file: str = "<script>", line: int = 0, col: int = 0):
        self.file, self.line, self.col, self.detail = file, line, col, message
        # A whole-file problem (missing, unreadable) has no line: "file: error: …".
        where = f"{file}:{line}:{col}" if line > 0 else file
        super().__init__(f"{where}: error: {message}")


class RobotFileError(BadInput):
    """A robot description file is missing, malformed or names unknown joints/frames."""


class TrajectoryFileError(BadInput):
    """An HDF5 file is not a readable hwpg trajectory."""


class OptionError(BadInput):
    """A command-line option has a bad value."""


class PlanRejected(HwpgError):
    """The plan is physically unacceptable (unreachable pose, limits, infeasible QP): exit 3."""

    exit_code = EXIT_REJECTED


class OutOfReach(PlanRejected):
    """A foot target is beyond its leg (a longer step or a higher CoM only makes it worse)."""

    def __init__(self, message: str, side: str):
        super().__init__(message)
        self.side = side


class JointLimitExceeded(PlanRejected):
    """A joint of the realized motion leaves its limits."""

    def __init__(self, message: str, joint: str):
        super().__init__(message)
        self.joint = joint


class ValidationFailed(PlanRejected):
    """The plan was written but fails a validation check: exit 3 (``hwpg plan --lenient``: 0).

    Attributes:
        summary: the plan's usual summary lines, for the command line to print before the error.
        samples: rows of the written plan.
    """

    def __init__(self, message: str, summary: str = "", samples: int = 0):
        super().__init__(message)
        self.summary = summary
        self.samples = samples


class BatchFailed(HwpgError):
    """Some plans of a batch failed; the exit code says the worst kind (1, then 2, then 3)."""

    def __init__(self, message: str, exit_code: int):
        super().__init__(message)
        self.exit_code = exit_code
