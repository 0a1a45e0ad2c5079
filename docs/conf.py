"""Sphinx configuration of the feeder_model documentation site (MyST Markdown pages).

Build: ``.venv/bin/sphinx-build -W --keep-going -n -b html docs build/html`` (the test
suite builds it the same way, tests/test_docs.py). The API reference is generated from the
docstrings by autodoc + napoleon (numpy style) + autosummary (docs/api.md).
"""

import os
import sys

sys.path.insert(0, os.path.abspath(".."))

project = "feeder_model"
author = "feeder_model developers"
copyright = "2026, feeder_model developers"
release = "0.1.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "build", "api/generated/**/.*"]
templates_path = ["_templates"]

# MyST: headings get anchors (for [text](page.md#anchor) links); ``{ref}`` targets too.
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist"]

# API reference: one page per module, generated at build time (not committed).
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False

html_theme = "furo"
html_title = "feeder_model"
