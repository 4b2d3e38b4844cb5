"""The plant parameters' field declarations and checks (split from ``plant/params.py``).

- :class:`PlantParamsError`: a refused plant parameter (a ``ValueError``), one line
  naming the key;
- :func:`param_field` (``default, unit, reason, kind, check``): a dataclass field
  carrying its unit, reason and validation rule in its metadata (:data:`POSITIVE`:
  > 0, :data:`NON_NEGATIVE`: >= 0);
- :func:`coerce_field` (``field, value``): checks a value against its field's rule and
  returns it in the field's canonical type (:func:`refuse` raises the one-line error).

The same code as before issue 23, moved.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import field
from typing import Any

import numpy as np

__all__ = ["PlantParamsError", "param_field", "POSITIVE", "NON_NEGATIVE", "coerce_field", "refuse"]


class PlantParamsError(ValueError):
    """A refused plant parameter: one line naming the key and what was expected."""


def param_field(default, unit: str, reason: str, kind: str = "float", check=None):
    """A field with its unit, reason and validation rule in the metadata."""
    return field(default=default,
                 metadata={"unit": unit, "reason": reason, "kind": kind, "check": check})


#: the check of a field that must be > 0, and of one that must be >= 0
POSITIVE = ("gt", 0.0)
NON_NEGATIVE = ("ge", 0.0)


def refuse(key: str, what: str, got: Any) -> None:
    """Raise :class:`PlantParamsError`: ``plant parameter KEY: WHAT, got GOT``."""
    raise PlantParamsError(f"plant parameter {key!r}: {what}, got {got!r}")


def coerce_field(f: dataclasses.Field, v: Any) -> Any:
    """Check a field's type and range; return the value in its canonical type."""
    key, kind, check = f.name, f.metadata["kind"], f.metadata["check"]
    if kind == "bool":
        if not isinstance(v, (bool, np.bool_)):
            refuse(key, "must be true or false", v)
        return bool(v)
    if kind == "choice":
        if not isinstance(v, str) or v not in check[1]:
            refuse(key, f"must be one of {list(check[1])}", v)
        return v
    if kind == "float_or_none" and v is None:
        return None
    if kind == "int":
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
            refuse(key, "must be an integer", v)
        v = int(v)
    else:  # float
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            refuse(key, "must be a number", v)
        v = float(v)
        if not math.isfinite(v):
            refuse(key, "must be finite", v)
    if check is None:
        return v
    op = check[0]
    if op == "gt" and not v > check[1]:
        refuse(key, f"must be > {check[1]:g}", v)
    elif op == "ge" and not v >= check[1]:
        refuse(key, f"must be >= {check[1]:g}", v)
    elif op == "interval_oo" and not check[1] < v < check[2]:
        refuse(key, f"must be in ({check[1]:g}, {check[2]:g})", v)
    elif op == "interval_oc" and not check[1] < v <= check[2]:
        refuse(key, f"must be in ({check[1]:g}, {check[2]:g}]", v)
    elif op == "interval_cc" and not check[1] <= v <= check[2]:
        refuse(key, f"must be in [{check[1]:g}, {check[2]:g}]", v)
    elif op == "choice" and v not in check[1]:
        refuse(key, f"must be one of {list(check[1])}", v)
    return v
