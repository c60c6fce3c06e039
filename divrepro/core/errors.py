"""Errors a user can fix: the CLI prints their message on one line, with no traceback."""


class UserError(Exception):
    """Bad input or a refused operation; ``str(err)`` is the one line the CLI prints."""


class Interrupted(UserError):
    """Ctrl-C: the work stopped cleanly (after a checkpoint); exit status 130."""
