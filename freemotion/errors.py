"""The one exception root of the project.

Every error FreeMotion raises on purpose derives from :class:`FreeMotionError`, so a caller can
catch them all with one ``except``; most also keep a built-in base (``ValueError``,
``RuntimeError``, ``OSError`` …) for callers that relied on it. The command line turns a
:class:`FreeMotionError` into a one-line message and an exit code (:attr:`FreeMotionError.exit_code`:
2 for usage and bad input, 1 for a run that failed).
"""

from __future__ import annotations


class FreeMotionError(Exception):
    """Base of every FreeMotion error; its message is meant for the user, on one line."""

    #: Exit code of the command line for this error: 2 usage or bad input, 1 a failed run.
    exit_code: int = 1


class InputError(FreeMotionError, ValueError):
    """Bad input from the user: a flag, a file, a value outside what is allowed (exit code 2)."""

    exit_code = 2


__all__ = ["FreeMotionError", "InputError"]
