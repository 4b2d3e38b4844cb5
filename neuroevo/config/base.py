"""The base of every schema model: strict (unknown keys refused) and frozen."""
from __future__ import annotations

from pydantic import BaseModel, ConfigDict

__all__ = ["StrictModel"]


class StrictModel(BaseModel):
    """A schema model: ``extra="forbid"`` (an unknown key is an error), frozen."""
    model_config = ConfigDict(extra="forbid", frozen=True)
