"""Shared fixtures: the paper's two feeders, loaded from the shipped presets."""

import pytest

import feeder_model


@pytest.fixture(scope="session")
def bfv():
    """The paper's BFV (vertical magnets), bowl with spare parts."""
    return feeder_model.load("bfv")


@pytest.fixture(scope="session")
def bft():
    """The paper's BFT (tangential magnets), bowl with spare parts."""
    return feeder_model.load("bft")


@pytest.fixture(scope="session")
def feeders(bfv, bft):
    return {"bfv": bfv, "bft": bft}


def pytest_addoption(parser):
    parser.addoption("--soak", action="store_true", default=False,
                     help="run the long soak tests (60 s at 500 Hz) instead of their short form")
    parser.addoption("--colcon-full", action="store_true", default=False,
                     help="run every non-DDS test again under colcon test (default: a subset)")


@pytest.fixture(scope="session")
def soak(request):
    """True when the long soak versions were asked for with --soak."""
    return request.config.getoption("--soak")


# ------------------------------------------------------------------ parallel runs (pytest-xdist)
# scripts/test.sh runs the whole suite on two workers with ``--dist loadgroup``. The tests that
# talk DDS (they use tests/ros_support.py) run one at a time on one worker, as they are written
# to pass with another process keeping a core busy (docs/reliability.md), not beside a second
# set of nodes; the Sphinx build writes docs/generated/ and must not run twice at once; the
# doc examples run a page at a time (the pages that start nodes with the DDS tests).
_GROUPS = {}


def _group_of(module):
    name = module.__name__
    if name not in _GROUPS:
        import inspect
        try:
            source = inspect.getsource(module)
        except (OSError, TypeError):
            source = ""
        if "ros_support" in source or "import rclpy" in source:
            _GROUPS[name] = "dds"
        elif "sphinx" in source:
            _GROUPS[name] = "sphinx"
        else:
            _GROUPS[name] = None
    return _GROUPS[name]


def _doc_page_groups(items):
    """The doc-example blocks run page by page (a page's blocks share one namespace): one group
    per page, and the pages that start nodes in the background go with the DDS tests."""
    blocks = [getattr(getattr(item, "callspec", None), "params", {}).get("block")
              for item in items]
    blocks = [block for block in blocks if block is not None and hasattr(block, "path")]
    with_nodes = {str(block.path) for block in blocks if block.mode == "background"}
    return {str(block.path): "dds" if str(block.path) in with_nodes
            else f"doc-page:{block.path}" for block in blocks}


def pytest_collection_modifyitems(config, items):
    if not config.pluginmanager.hasplugin("xdist"):
        return
    pages = _doc_page_groups(items)
    for item in items:
        block = getattr(getattr(item, "callspec", None), "params", {}).get("block")
        if block is not None and hasattr(block, "path"):
            group = pages[str(block.path)]
        else:
            module = getattr(item, "module", None)
            group = _group_of(module) if module is not None else None
        if group:
            item.add_marker(pytest.mark.xdist_group(group))
