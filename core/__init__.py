"""The base layer every package of the workbench stands on; it imports none of them.

- :mod:`core.errors`: ``UserError``, the one user-facing error (one line, exit 2).
- :mod:`core.jit`: the one numba configuration (``law``, ``law_inline``,
  ``inlined``, ``parallel_and_serial``), the LLVM vectoriser options and the
  numba cache folder keyed by a hash of the kernel sources.
- :mod:`core.version`: ``code_version``, the hash of the result-deciding sources
  that a checkpoint records and a resume and a Dask worker compare.
"""
