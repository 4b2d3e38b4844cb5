import plant.jit  # noqa: F401  (first: numba cache keyed by code version, see plant/jit.py)
