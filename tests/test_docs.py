"""The documentation site builds with Sphinx, warnings as errors, and the README is a front door.

``sphinx-build -W --keep-going -n`` (nitpicky): a broken cross-reference, a missing figure or a
docstring that is not valid reST/numpydoc fails the build. The planted-error test shows that
each of those does fail it.
"""

from __future__ import annotations

import importlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"

if os.environ.get("FEEDER_MODEL_REQUIRE_ROS") == "1":
    # scripts/test.sh installs the docs extra: a missing one is a failure here, not a skip
    importlib.import_module("sphinx")
    importlib.import_module("myst_parser")
else:
    pytest.importorskip("sphinx", reason="the docs extra is not installed (pip install -e .[docs])")
    pytest.importorskip("myst_parser", reason="the docs extra is not installed")


def sphinx_build(source: Path, out: Path, env=None, theme=None):
    """``sphinx-build -W --keep-going -n -b html`` as docs/development.md says to run it;
    ``theme`` overrides ``html_theme`` (``-D``)."""
    override = ["-D", f"html_theme={theme}"] if theme else []
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q",
                           "-b", "html", *override, "-d", str(out / ".doctrees"), str(source),
                           str(out / "html")],
                          capture_output=True, text=True, timeout=600, env=env)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The whole site, built with Sphinx's ``basic`` theme: every warning (-W -n) comes from
    reading and resolving, which no theme changes, while Furo's navigation (the whole site in
    every page's sidebar, rebuilt per page: quadratic in the pages) was 101 s of a 170 s
    profiled build, 45 s in all with ``basic``. Furo itself renders the planted site below."""
    out = tmp_path_factory.mktemp("site")
    result = sphinx_build(DOCS, out, theme="basic")
    return result, out / "html"


@pytest.mark.docs_build
@pytest.mark.slow
def test_site_builds_without_a_warning(site):
    """Catches a broken link or reference, a missing figure, a docstring napoleon cannot parse,
    a page left out of every toctree: each is a warning, and -W makes it an error."""
    result, _ = site
    assert result.returncode == 0, result.stderr[-6000:]
    assert "WARNING" not in result.stderr and "ERROR" not in result.stderr, result.stderr[-6000:]


@pytest.mark.docs_build
@pytest.mark.slow
def test_site_has_the_capability_pages_and_the_api_reference(site):
    """Catches a page dropped from the toctree or an API reference that generated nothing
    (the page writer of conf.py not run, a subpackage that does not import, a module page
    documenting a re-exported function instead of the module, a face's page without its
    members or a module page repeating them)."""
    _, html = site
    pages = {path.stem for path in html.glob("*.html")}
    for page in ["index", "installing", "model", "parameters", "cli", "validation", "toolkit",
                 "time_domain", "conveying", "nodes", "control", "line", "speed",
                 "reliability", "development", "api"]:
        assert page in pages, page
    api = {path.stem for path in (html / "generated").glob("*.html")}
    for module in ["feeder_model", "feeder_model.core.parameters", "feeder_model.model",
                   "feeder_model.conveying.solver", "feeder_model.dynamics.time_domain",
                   "feeder_model.analysis.tuning", "feeder_model.control.controller",
                   "feeder_model.service", "feeder_model.ros.node", "feeder_model.cli.main"]:
        assert module in api, module
    # the faces document their names (issue 26): the root's FeederModel, analysis' Comparison;
    # the module pages keep the modules (not a function of the same name), without the copy
    root_page = (html / "generated" / "feeder_model.html").read_text()
    assert 'id="feeder_model.FeederModel.predict"' in root_page
    analysis_page = (html / "generated" / "feeder_model.analysis.html").read_text()
    assert 'id="feeder_model.analysis.Comparison"' in analysis_page
    assert 'id="feeder_model.analysis.compare"' in analysis_page
    compare_page = (html / "generated" / "feeder_model.analysis.comparison.html").read_text()
    assert 'id="module-feeder_model.analysis.comparison"' in compare_page
    assert 'id="feeder_model.analysis.comparison.Comparison"' not in compare_page
    assert 'id="feeder_model.analysis.comparison.parse_scales"' in compare_page
    for figure in (DOCS / "img").glob("*.png"):
        referenced = any(figure.name in page.read_text(encoding="utf-8")
                         for page in DOCS.glob("*.md"))
        if referenced:
            assert (html / "_images" / figure.name).is_file(), figure.name


@pytest.mark.docs_build
@pytest.mark.slow
def test_planted_errors_fail_the_build(tmp_path):
    """Catches a build that would pass a broken reference, a missing image or a bad docstring
    (-W dropped, nitpicky off, napoleon not checking): each planted error is reported with its
    message and the exit status is not 0."""
    source = tmp_path / "docs"
    source.mkdir()
    shutil.copy(DOCS / "conf.py", source / "conf.py")
    (tmp_path / "planted_module.py").write_text(
        '"""A module with a docstring that is not valid reST."""\n\n\n'
        'def broken(x):\n'
        '    """Broken.\n\n'
        '    Parameters\n'
        '    ----------\n'
        '    x : float\n'
        '        *unclosed emphasis\n'
        '    """\n')
    (source / "index.md").write_text(
        "# Planted\n\n"
        "See {ref}`no-such-label`.\n\n"
        "![missing](img/no_such_figure.png)\n\n"
        "```{eval-rst}\n.. automodule:: planted_module\n   :members:\n```\n")
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    result = sphinx_build(source, tmp_path / "out", env=env)
    assert result.returncode != 0
    log = result.stderr
    assert "no-such-label" in log, log
    assert "no_such_figure.png" in log, log
    assert re.search(r"planted_module\.broken.*(Inline emphasis|emphasis)", log, re.S), log
    # the published theme renders a page of this conf.py (the whole site is checked with
    # `basic`, see the site fixture): a conf.py option Furo rejects would fail here
    page = (tmp_path / "out" / "html" / "index.html").read_text(encoding="utf-8")
    assert "furo" in page and "Planted" in page


def heading_anchors(page: Path) -> set:
    """The anchors GitHub and MyST (``myst_heading_anchors``) give a page's headings: lower
    case, punctuation dropped, spaces to hyphens."""
    anchors = set()
    for line in page.read_text(encoding="utf-8").splitlines():
        match = re.match(r"^#{1,6} (.*)$", line)
        if match:
            words = re.sub(r"[^\w\- ]", "", match.group(1).strip().lower())
            anchors.add(words.replace(" ", "-"))
    return anchors


def test_readme_is_a_front_door_of_at_most_15_kib():
    """Catches the README growing back into the manual (the pages are in docs/)."""
    size = len(README.read_bytes())
    assert size <= 15 * 1024, f"README.md is {size} bytes, more than 15 KiB"


def test_readme_links_into_docs_resolve():
    """Catches a README link to a docs page or figure that was renamed or never written (the
    site's build does not read the README)."""
    text = README.read_text(encoding="utf-8")
    targets = re.findall(r"\]\(((?:docs/)[^)#\s]+)(?:#[^)]*)?\)", text)
    assert len(targets) >= 10, targets
    missing = [target for target in targets if not (ROOT / target).is_file()]
    assert not missing, missing
    for target, anchor in re.findall(r"\]\((docs/[^)#\s]+\.md)#([^)\s]+)\)", text):
        assert anchor in heading_anchors(ROOT / target), f"{target}#{anchor}: no such heading"
    for name in ["./scripts/demo.sh", "./scripts/test.sh"]:  # the two commands, near the top
        assert name in text[:4000], name
