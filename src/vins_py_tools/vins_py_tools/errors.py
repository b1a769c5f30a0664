"""One exception type for every user-facing input error of the tools.

The CLI catches `ToolError`, prints its message (which names the file, line, topic or field) and exits non-zero.
"""


class ToolError(Exception):
    """Bad input or a failed precondition that the user can fix."""
