"""The workbench's one user-facing error, for the ``neuroevo`` packages.

:class:`UserError` is defined by the lowest layer, :mod:`plant.errors`, so that
``plant`` and ``genomes`` raise the same class without importing ``neuroevo``;
this module re-exports it (the same object: ``except UserError`` catches both).
"""
from plant.errors import UserError

__all__ = ["UserError"]
