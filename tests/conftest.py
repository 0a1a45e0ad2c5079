"""Shared fixtures: the paper's two feeders, loaded from the shipped presets."""

import os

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


@pytest.fixture(autouse=True, scope="session")
def _bowl_cache_dir(tmp_path_factory):
    """The FE bowl's disk cache (feeder_model.bowl.cache) in a session temporary folder, never
    the user's ~/.cache; subprocesses inherit it through the environment."""
    patch = pytest.MonkeyPatch()
    patch.setenv("FEEDER_MODEL_CACHE_DIR", str(_run_folder(tmp_path_factory, "feeder-model-cache")))
    yield
    patch.undo()


def _run_folder(tmp_path_factory, name):
    """A folder of this run shared by its xdist workers (each worker has its own base
    temporary folder, under the run's one), else a session temporary folder. The bowl cache
    writes each file atomically (feeder_model.bowl.cache), so the workers may share it: a
    bowl built by one is read by the other instead of built twice."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        folder = tmp_path_factory.getbasetemp().parent / name
        folder.mkdir(exist_ok=True)
        return folder
    return tmp_path_factory.mktemp(name)


def pytest_addoption(parser):
    parser.addoption("--soak", action="store_true", default=False,
                     help="run the long soak tests (60 s at 500 Hz) instead of their short form")
    parser.addoption("--colcon-full", action="store_true", default=False,
                     help="run every non-DDS test again under colcon test (default: a subset)")


@pytest.fixture(scope="session")
def soak(request):
    """True when the long soak versions were asked for with --soak."""
    return request.config.getoption("--soak")


# ------------------------------------------------------------------ markers and parallel runs
# Tests say what they need by markers (setup.cfg, --strict-markers): ``ros`` for those that talk
# DDS (tests/ros_support.py), ``slow`` for those over ~5 s on an idle core, ``docs_build`` for
# the Sphinx builds, ``browser`` for Playwright's. ``./scripts/test.sh --quick`` runs
# ``-m "not slow and not ros and not browser"``.
# scripts/test.sh runs the whole suite on two workers with ``--dist loadgroup``: the ``ros``
# tests run as two streams (DDS_STREAM_B below), each one test at a time on one worker, so a
# DDS test shares the machine with at most one other set of nodes and the other worker's
# tests (they are written to pass with another process keeping a core busy,
# docs/reliability.md). Tried before: a DDS module per worker at once made the restart and
# demo tests miss their deadlines (since moved to feeder time and events); two streams made
# the feeder loop's amplitude and load-estimate tests fail with one core kept busy, as they
# failed in one stream too: the controller, held off the CPU, heard the sim late, which the
# sim's lockstep with the controller (measurement_max_lag_s) now prevents. The Sphinx builds
# write docs/generated/ and must not run twice at once; the doc examples run a page at a time
# (a page's blocks share one namespace), and the pages that start nodes in the background
# are ``ros``; the browser tests share one chromium.
ROS_HELPERS = ("ros_support", "lifecycle_support")
#: The DDS tests run as two streams, each one test at a time on one worker (``dds-a`` and
#: ``dds-b``): a DDS test mostly waits on real time, so two streams and the other tests keep
#: the two cores busy while each DDS test shares the machine with one other process, the
#: condition they are written for. The modules of stream b, balanced by their measured times
#: (about 245 s each of the ~490 s of DDS tests, idle); every other DDS module is stream a. A
#: page of doc examples stays on one stream (its blocks share a namespace).
DDS_STREAM_B = {"test_doc_examples", "test_raw_loop", "test_demo_client",
                "test_accelerometer_diagnostics", "test_station_nodes", "test_colcon",
                "test_voltage_loop", "test_view_node", "test_node_executors", "test_bowl_node",
                "test_assembly_ros", "test_electromagnet_node"}


def _block_of(item):
    block = getattr(getattr(item, "callspec", None), "params", {}).get("block")
    return block if block is not None and hasattr(block, "path") else None


def _unmarked_ros_module(item):
    """The module of ``item`` when it uses the DDS helpers at module level without the ``ros``
    marker (a DDS test that --quick would run, and xdist beside other DDS tests), else None."""
    module = getattr(item, "module", None)
    if module is None or item.get_closest_marker("ros") is not None:
        return None
    names = vars(module).values()
    uses = any(getattr(value, "__module__", None) in ROS_HELPERS
               or getattr(value, "__name__", None) in ROS_HELPERS for value in names)
    return module.__name__ if uses else None


def _uses_module_fixture(item):
    """True when ``item`` uses a module- or class-scoped fixture: xdist would build it on each
    worker that runs one of the module's tests (the tolerance study's three runs of 150 000
    builds, 16 s, were built on both), so the module's tests go to one worker."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return False
    return any(definition.scope in ("module", "class")
               for name in info.names_closure
               for definition in info.name2fixturedefs.get(name, ()))


def pytest_collection_modifyitems(config, items):
    unmarked = sorted({name for name in map(_unmarked_ros_module, items) if name})
    if unmarked:
        raise pytest.UsageError(f"{', '.join(unmarked)}: uses tests/ros_support.py but is not "
                                "marked ros (pytestmark = pytest.mark.ros)")
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        block = _block_of(item)
        if item.get_closest_marker("ros") is not None:
            group = "dds-b" if item.module.__name__ in DDS_STREAM_B else "dds-a"
        elif block is not None:
            group = f"doc-page:{block.path}"
        elif item.get_closest_marker("docs_build") is not None:
            group = "sphinx"
        elif item.get_closest_marker("browser") is not None:
            group = "browser"    # one chromium per module, its pages reused: keep them together
        elif _uses_module_fixture(item):
            group = f"module:{item.module.__name__}"   # its module fixture built once
        else:
            continue
        item.add_marker(pytest.mark.xdist_group(group))
