"""The one user-facing error class of the workbench.

Defined here, in the lowest layer, so that ``plant`` and ``genomes`` raise it
without importing anything above them; :mod:`neuroevo.errors` re-exports it.
"""


class UserError(ValueError):
    """A user-facing error: one line naming the parameter or file; the CLI prints it, exit status 2.

    A ``ValueError`` (as scikit-learn's parameter validation raises), so library callers
    catch bad input with ``except ValueError`` and need not import this class."""
