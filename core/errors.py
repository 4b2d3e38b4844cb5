"""The one user-facing error class of the workbench."""


class UserError(Exception):
    """A user-facing error: one line, exit status 2."""
