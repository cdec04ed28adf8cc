"""The one exception root of the project.

Every error FreeMotion raises on purpose derives from :class:`FreeMotionError`, so a caller can
catch them all with one ``except``; most also keep a built-in base (``ValueError``,
``RuntimeError`` …) for callers that relied on it. Each class stays in the module that owns it
and derives from one of the classes here, so no module gains a dependency beyond this one.

The command line turns a :class:`FreeMotionError` into a one-line message and the exit code
:attr:`FreeMotionError.exit_code`. The rule for that code:

* 2 — usage and bad input: a bad file, a bad flag or value, an unknown name, a model spec or
  configuration that cannot be used (:class:`InputError`, or ``exit_code = 2`` on a class that
  must keep another built-in base);
* 1 — a run that started and failed: a diverged simulation, a model that did not answer usefully,
  a stage or tool that failed (:class:`RunError`, or the root's default).
"""

from __future__ import annotations


class FreeMotionError(Exception):
    """Base of every FreeMotion error; its message is meant for the user, on one line."""

    #: Exit code of the command line for this error: 2 usage or bad input, 1 a failed run.
    exit_code: int = 1


class InputError(FreeMotionError, ValueError):
    """Bad input from the user: a flag, a file, a value outside what is allowed (exit code 2)."""

    exit_code = 2


class RunError(FreeMotionError, RuntimeError):
    """A run that started on good input and failed on the way (exit code 1)."""

    exit_code = 1


def user_error(e: BaseException) -> str | None:
    """The message to show for an expected error, or None for a bug (re-raised)."""
    expected: tuple[type[BaseException], ...] = (FreeMotionError, ValueError, RuntimeError,
                                                 OSError)
    return str(e) if isinstance(e, expected) else None


__all__ = ["FreeMotionError", "InputError", "RunError", "user_error"]
