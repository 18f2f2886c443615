"""Bullet prints from C (its build time at import, URDF warnings on load) to the process's
standard output; :func:`quiet` keeps that off the service's and the CLI's output."""

from __future__ import annotations

import ctypes
import os
import sys
from contextlib import contextmanager

__all__ = ["quiet"]

_LIBC = ctypes.CDLL(None)


@contextmanager
def quiet():
    """Send file descriptors 1 and 2 to /dev/null meanwhile; C's buffered output is flushed
    before they are restored, so it cannot surface later."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        _LIBC.fflush(None)
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)
