"""Checks on the files a command names, made before any work (a bad name must not cost a finished run)."""

from __future__ import annotations

import os
import stat
import tempfile


def folder_write_problem(folder: str | os.PathLike) -> str | None:
    """Why a new file cannot be created in ``folder`` (strerror), or None if one can.

    Tried for real (a temporary file made and removed): permission bits say nothing to root, and a
    read-only mount or /proc refuse whatever the bits say.
    """
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".difnav-probe-"):
            pass
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def special_file_problem(path: str | os.PathLike) -> str | None:
    """Why ``path`` (which exists) is not a regular file to read, or None. A FIFO with no writer would
    block the reader forever, a device can stream without end: neither is a rule base, world or log."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None  # the caller's open reports it, with its own words
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a regular file")
    return f"is {kind}, expected a regular file"
