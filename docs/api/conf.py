"""Sphinx configuration of the API reference (``make docs``; built by tests/test_docs.py).

The pages are generated from the docstrings by ``sphinx.ext.autodoc``; the project's
docstrings are reStructuredText (``code``, ``:func:`` roles), so no extension beyond
autodoc and viewcode is needed.  The repository root goes on ``sys.path`` so that the
reference builds from a checkout as well as from an install.
"""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

project = "neuroevo"
author = "the neuroevo authors"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.viewcode"]
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"
# the kernels' numba dispatchers are documented by their Python functions' docstrings
autodoc_preserve_defaults = True
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_title = "neuroevo API reference"
nitpicky = False
