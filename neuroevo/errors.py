"""Moved to :mod:`core.errors` (kept while the layout regroup lands)."""

from core.errors import UserError  # noqa: F401
