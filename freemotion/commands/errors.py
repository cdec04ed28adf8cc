"""The one error type of the pose commands."""

from freemotion.errors import InputError


class CommandError(InputError):
    """A command that cannot be parsed, is not allowed for the body part, or has bad values.

    The message is written to be shown to the MLLM animator as is: it says what was wrong and
    what is allowed. A command that raises leaves the pose unchanged.
    """
