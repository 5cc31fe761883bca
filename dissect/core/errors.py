"""Error types that map to exit statuses of the `dissect` command.

InputError  -> exit 2: the input is unreadable or the request is impossible;
               the message is one line naming the problem.
RunFailure  -> exit 1: the input was fine but the run did not succeed
               (e.g. the time limit ran out); the message says what to change.
"""


class DissectError(Exception):
    """Base class; `exit_code` is the process exit status the CLI uses."""

    exit_code = 1

    def __init__(self, message: str):
        # One line: the CLI prints exactly this, so fold any newlines.
        super().__init__(" ".join(str(message).split()))


class InputError(DissectError):
    """Bad input or an impossible request (exit status 2)."""

    exit_code = 2


class RunFailure(DissectError):
    """A valid request that did not succeed (exit status 1)."""

    exit_code = 1
