"""User-facing errors: the library raises these; only the CLI prints them (one line) and exits."""

from __future__ import annotations


class DifnavError(Exception):
    """A problem the user can fix (bad file, missing port, impossible world). ``str()`` is one line.

    ``exit_code`` is the CLI exit status: 1 invalid input, 2 usage or I/O error, 5 link lost, ...
    """

    exit_code: int = 2

    def __init__(self, message: str, exit_code: int | None = None):
        super().__init__(message)
        if exit_code is not None:
            self.exit_code = exit_code
