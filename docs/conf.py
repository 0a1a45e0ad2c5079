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
# ``python -m feeder_model.cli`` runs the command line when imported: mocked, so that the
# recursive autosummary skips it instead of running it.
autosummary_mock_imports = ["feeder_model.cli.__main__"]
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
# The numpy docstrings carry the types (with their units); annotations would add a second,
# unit-less copy whose targets (numpy, rclpy, typing) no inventory resolves offline.
autodoc_typehints = "none"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False

# Nitpicky (-n): every cross-reference must resolve. These have no target in this build (no
# intersphinx: the build runs offline) or are numpydoc's words in type fields.
nitpicky = True
_EXTERNAL = ("numpy", "scipy", "pathlib", "os", "argparse", "typing", "collections", "yaml",
             "matplotlib", "rclpy", "rcl_interfaces", "std_msgs", "geometry_msgs",
             "diagnostic_msgs", "lifecycle_msgs", "builtin_interfaces", "mcap", "mcap_ros2",
             "concurrent", "threading", "subprocess", "io", "enum", "dataclasses")
nitpick_ignore_regex = [
    (r"py:.*", r"(%s)(\..*)?" % "|".join(_EXTERNAL)),
    (r"py:class", r"(complex |float |int |bool )?ndarray|array_like|array-like|callable|iterable|sequence|sequences|mapping"
                  r"|optional|default.*|shape.*|[0-9]+|[A-Za-z]|\(.*|.*\)|\{.*|.*\}|\".*\"|'.*'"
                  r"|path-like|file-like|str or path|int or None|float or None"),
]

html_theme = "furo"
html_title = "feeder_model"


def _prose_attribute_docstrings():
    """The package's attribute and data docstrings are prose ("Standard gravity g_n: ..."),
    not napoleon's Google-style ``type: description``: keep them as written."""
    from sphinx.ext.napoleon import docstring

    def _parse_attribute_docstring(self):
        return list(self._consume_to_end())

    docstring.NumpyDocstring._parse_attribute_docstring = _parse_attribute_docstring


def _resolve_unique_suffix(app, env, node, contnode):
    """Resolve a short Python name (``FeederConfigError``, ``ACCELERATION_KEYS``) that no
    import context qualifies, or a name as a package re-exports it (``feeder_model.load``),
    when exactly one documented object matches; anything else stays a broken reference (an
    error with -n -W)."""
    if node.get("refdomain") != "py":
        return None
    from sphinx.util.nodes import make_refnode
    target = node["reftarget"].lstrip(".~")
    objects = env.get_domain("py").objects
    matches = sorted({name for name in objects if name == target or name.endswith("." + target)})
    if not matches and "." in target:
        # a name re-exported by a package (feeder_model.load is feeder_model.model.load)
        package, _, last = target.rpartition(".")
        matches = sorted({name for name in objects
                          if name.startswith(package + ".") and name.endswith("." + last)})
    if len(matches) != 1:
        return None
    entry = objects[matches[0]]
    return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode,
                        matches[0])


def setup(app):
    _prose_attribute_docstrings()
    app.connect("missing-reference", _resolve_unique_suffix)
