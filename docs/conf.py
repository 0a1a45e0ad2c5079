"""Sphinx configuration of the feeder_model documentation site (MyST Markdown pages).

Build: ``.venv/bin/sphinx-build -W --keep-going -n -b html docs build/html`` (the test
suite builds it the same way with ``-D html_theme=basic``, tests/test_docs.py says why). The API reference is generated from the
docstrings by autodoc + napoleon (numpy style): one page per module, written to
docs/generated/ when the build starts (``_write_api_pages``; docs/api.md is its root).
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
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "build"]

# MyST: headings get anchors (for [text](page.md#anchor) links); ``{ref}`` targets too.
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist"]

# API reference: one page per module (see _write_api_pages). A package's page documents the
# names of its face (``__all__``); a module's page every public member no face documents, also
# those a module's ``__all__`` leaves out (they are referenced). The pages give their options.
autodoc_default_options = {"show-inheritance": False}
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
             "concurrent", "threading", "subprocess", "io", "enum", "dataclasses", "skfem")
nitpick_ignore_regex = [
    (r"py:.*", r"(%s)(\..*)?" % "|".join(_EXTERNAL)),
    (r"py:class", r"(complex |float |int |bool )?ndarray|array_like|array-like|callable"
                  r"|iterable|sequence|sequences|mapping"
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
    """Resolve a Python name that Sphinx did not: first as the docstring's own scope would
    (its class, then the module the documented object comes from, then the page's module: a
    face documents ``feeder_model.studies.check_samples`` from ``feeder_model.studies
    .montecarlo``, whose ``MAX_SAMPLES`` its docstring means), with a module spelling of a
    face's member turned into the face's (``feeder_model.conveying.solver.convey`` is
    ``feeder_model.conveying.convey``); then a short name (``FeederConfigError``) or a name
    as a package re-exports it (``feeder_model.load``) when exactly one documented object
    matches. Anything else stays a broken reference (an error with -n -W)."""
    if node.get("refdomain") != "py":
        return None
    from sphinx.util.nodes import make_refnode
    target = node["reftarget"].lstrip(".~")
    objects = env.get_domain("py").objects
    module, cls = node.get("py:module"), node.get("py:class")
    scopes = [f"{module}.{cls}" if module and cls else None, cls]
    owner = str(node.source or "").partition("docstring of ")[2].split(".")
    scopes += [".".join(owner[:cut]) for cut in range(len(owner), 1, -1)]
    spelt = [target] + [f"{scope}.{target}" for scope in scopes + [module] if scope]
    for name in spelt:
        for candidate in (name, _face_spelling(name)):
            if candidate in objects:
                entry = objects[candidate]
                return make_refnode(app.builder, node["refdoc"], entry.docname,
                                    entry.node_id, contnode, candidate)
    matches = {name: entry for name, entry in objects.items()
               if name == target or name.endswith("." + target)}
    if not matches and "." in target:
        # a name re-exported by a package (feeder_model.load is feeder_model.model.load)
        package, _, last = target.rpartition(".")
        matches = {name: entry for name, entry in objects.items()
                   if name.startswith(package + ".") and name.endswith("." + last)}
    # one object: its face's name and the canonical module name Sphinx adds ("aliased")
    unique = {(entry.docname, entry.node_id): name for name, entry in sorted(matches.items())
              if not entry.aliased}
    if len(unique) != 1:
        return None
    (docname, node_id), name = next(iter(unique.items()))
    return make_refnode(app.builder, node["refdoc"], docname, node_id, contnode, name)


def _face_spelling(dotted: str) -> str:
    """``dotted`` with a module spelling of a face's member turned into the face's
    (``feeder_model.conveying.solver.convey.x`` -> ``feeder_model.conveying.convey.x``)."""
    aliases = _faces()["aliases"]
    parts = dotted.split(".")
    for cut in range(len(parts), 1, -1):
        head = ".".join(parts[:cut])
        if head in aliases:
            return ".".join([aliases[head]] + parts[cut:])
    return dotted


def _skip_namedtuple_fields(app, what, name, obj, skip, options):
    """A NamedTuple's fields are documented in its Attributes section; skip the generated
    "Alias for field number N" properties, which would describe them twice."""
    if (getattr(obj, "__doc__", None) or "").startswith("Alias for field number"):
        return True
    return None


def _api_modules():
    """``{module: [direct submodules]}`` of the package, ``feeder_model`` first."""
    import pkgutil

    import feeder_model
    names = ["feeder_model"] + [info.name for info in pkgutil.walk_packages(
        feeder_model.__path__, "feeder_model.") if not info.name.endswith(".__main__")]
    return {name: [child for child in names if child.rpartition(".")[0] == name]
            for name in names}


_FACES = {}


def _faces() -> dict:
    """What the package faces offer, read once: ``home`` ``{package: [(name, source module)]}``
    of the names each face documents (those it is the innermost face for), ``also``
    ``{package: [(name, documenting face)]}`` of the names it re-exports from a deeper face,
    ``exclude`` ``{module: {name}}`` of the names its module page leaves to a face, and
    ``aliases`` ``{module.name: face.name}``. The front ends (``ros``, ``cli``) are documented
    by their modules (the ``cli`` face's ``main`` is also a module's name)."""
    if _FACES:
        return _FACES
    import ast
    import importlib
    from pathlib import Path

    packages = {}
    for name, children in _api_modules().items():
        if children and not name.startswith(("feeder_model.ros", "feeder_model.cli")):
            module = importlib.import_module(name)
            if hasattr(module, "__all__"):
                packages[name] = module
    sources = {}
    for name, package in packages.items():
        tree = ast.parse(Path(package.__file__).read_text(encoding="utf-8"))
        imported = {alias.asname or alias.name: node.module for node in tree.body
                    if isinstance(node, ast.ImportFrom) for alias in node.names}
        imported.update(getattr(package, "_SOURCES", {}))  # a face that loads on first use
        sources[name] = {member: imported.get(member, name) for member in package.__all__
                         if not member.startswith("__")}

    def documenting_face(package, member, source):
        obj = getattr(packages[package], member)
        parts = source.split(".")
        for cut in range(len(parts), 0, -1):  # the innermost face that offers it
            face = packages.get(".".join(parts[:cut]))
            if face is not None and member in face.__all__ and getattr(face, member) is obj:
                return face.__name__
        return package

    home, also, exclude, aliases = {}, {}, {}, {}
    for package, members in sources.items():
        for member, source in members.items():
            face = documenting_face(package, member, source)
            if face != package:
                also.setdefault(package, []).append((member, face))
                continue
            home.setdefault(package, []).append((member, source))
            obj = getattr(packages[package], member)
            for module in {source, getattr(obj, "__module__", None) or source}:
                if module != package:
                    exclude.setdefault(module, set()).add(member)
                    aliases[f"{module}.{member}"] = f"{package}.{member}"
    _FACES.update(home=home, also=also, exclude=exclude, aliases=aliases)
    return _FACES


def _source_comment(module: str, member: str) -> list:
    """The ``#:`` comment lines of ``member`` in ``module``'s source (empty if none)."""
    from sphinx.pycode import ModuleAnalyzer
    return list(ModuleAnalyzer.for_module(module).find_attr_docs().get(("", member), ()))


def _face_data_comment(app, what, name, obj, options, lines):
    """A face's constant keeps the ``#:`` comment of the module that defines it, or none
    (autodoc reads such comments from the documented module's source only, the package's
    ``__init__`` here, and would fall back to the docstring of the value's type)."""
    if what != "data":
        return
    package, _, member = name.rpartition(".")
    source = dict(_faces()["home"].get(package, ())).get(member)
    if source is None or source == package:
        return
    # without a comment, autodoc would show the value's type's docstring (dict's)
    lines[:] = _source_comment(source, member)


def _package_page(name: str, children: list) -> str:
    """A package's page: its docstring, the members of its face (``__all__``), a line for the
    names it re-exports from a deeper face, and the toctree of its modules."""
    import importlib
    import inspect
    faces = _faces()
    package = importlib.import_module(name)
    text = f".. automodule:: {name}\n"
    members = [member for member, _ in faces["home"].get(name, ())]
    data = [member for member in members if not (inspect.isclass(getattr(package, member))
                                                  or callable(getattr(package, member)))]
    members = [member for member in members if member not in data]
    text += f"   :members: {', '.join(members)}\n" if members else "   :no-members:\n"
    # autodoc documents a module's data only with a doc comment in that module: the
    # constants of a face are named one by one (their comments: _face_data_comment)
    text += "".join(f"\n.. autodata:: {name}.{member}\n" for member in data)
    also = faces["also"].get(name)
    if also:
        links = ", ".join(f":py:obj:`{member} <{face}.{member}>`" for member, face in also)
        text += f"\nAlso on this face, documented on a deeper one: {links}.\n"
    text += "\n.. toctree::\n   :maxdepth: 1\n\n" + "".join(f"   {c}\n" for c in children)
    return text


def _module_page(name: str) -> str:
    """A module's page: its docstring and the members no package face documents."""
    text = f".. automodule:: {name}\n   :members:\n   :ignore-module-all:\n"
    excluded = sorted(_faces()["exclude"].get(name, ()))
    if excluded:
        text += f"   :exclude-members: {', '.join(excluded)}\n"
    return text


def _write_api_pages(app):
    """Write docs/generated/<module>.rst for every module of the package: a package's page
    documents its face (the names of its ``__all__``, as ``feeder_model.conveying.convey``)
    and lists its modules; a module's page its docstring and the members no face offers.
    Generated here rather than by autosummary, whose ``package.name`` lookup would find a
    function where a package re-exports one under a module's name."""
    from pathlib import Path
    if not (Path(app.srcdir) / "api.md").is_file():
        return  # a source tree without the API page (tests/test_docs.py's planted errors)
    out = Path(app.srcdir) / "generated"
    out.mkdir(exist_ok=True)
    pages = {}
    for name, children in _api_modules().items():
        title = name.replace("_", "\\_")
        text = f"{title}\n{'=' * len(title)}\n\n"
        text += _package_page(name, children) if children else _module_page(name)
        pages[f"{name}.rst"] = text
    for path in out.glob("*.rst"):
        if path.name not in pages:
            path.unlink()
    for filename, text in pages.items():
        path = out / filename
        if not path.is_file() or path.read_text() != text:  # unchanged: no rebuild
            path.write_text(text)


def setup(app):
    app.connect("builder-inited", _write_api_pages)
    _prose_attribute_docstrings()
    app.connect("autodoc-skip-member", _skip_namedtuple_fields)
    app.connect("autodoc-process-docstring", _face_data_comment)
    app.connect("missing-reference", _resolve_unique_suffix)
