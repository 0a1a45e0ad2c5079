"""The suite's own selection (issue 26, item 5): tests say by markers what they need, and a
module that talks DDS without the ``ros`` marker stops the collection, naming it (it would run
in ``--quick`` and beside the other DDS tests under xdist)."""

import types

import pytest

import conftest


class Item:
    """What the collection hook reads of a test item: its module and its closest markers."""

    def __init__(self, module, *marks):
        self.module, self.marks = module, set(marks)

    def get_closest_marker(self, name):
        return getattr(pytest.mark, name).mark if name in self.marks else None


def module_using(helper_module):
    """A test module that imported a class from ``helper_module`` at module level."""
    harness = type("RosHarness", (), {"__module__": helper_module})
    return types.SimpleNamespace(__name__="test_fake", RosHarness=harness)


def test_a_dds_module_without_the_ros_marker_is_named():
    """Catches the guard missing a module that imports the DDS helpers (it would then run in
    --quick, and under xdist beside another test's nodes on the shared graph)."""
    assert conftest._unmarked_ros_module(Item(module_using("ros_support"))) == "test_fake"
    assert conftest._unmarked_ros_module(Item(module_using("lifecycle_support"))) == "test_fake"


def test_a_marked_or_unrelated_module_passes():
    """Catches the guard refusing a correctly marked DDS module, or any module that merely
    has classes of its own."""
    assert conftest._unmarked_ros_module(Item(module_using("ros_support"), "ros")) is None
    assert conftest._unmarked_ros_module(Item(module_using("test_fake"))) is None


def test_the_markers_are_declared_and_strict():
    """Catches a marker used but not declared (a typo such as @pytest.mark.slwo would select
    nothing and pass silently without --strict-markers)."""
    import configparser
    from pathlib import Path
    config = configparser.ConfigParser()
    config.read(Path(__file__).resolve().parents[1] / "setup.cfg")
    section = config["tool:pytest"]
    declared = {line.split(":")[0].strip() for line in section["markers"].splitlines()
                if line.strip()}
    assert declared == {"ros", "slow", "docs_build", "browser"}
    assert "--strict-markers" in section["addopts"].split()


class GroupedItem(Item):
    """An item the xdist grouping sees: its module, markers, parameters and added markers."""

    def __init__(self, module_name, *marks, block=None):
        super().__init__(types.SimpleNamespace(__name__=module_name), *marks)
        self.callspec = types.SimpleNamespace(params={"block": block} if block else {})
        self.added = []

    def add_marker(self, mark):
        self.added.append(mark.mark.args[0])


def test_the_dds_tests_run_as_two_streams_and_a_docs_page_stays_together():
    """Catches a DDS module spread over both workers or its own stream (more than two sets of
    nodes at once: the restart and demo tests missed their deadlines with a DDS module per
    worker and more), a page's examples split (its blocks share one namespace), or the
    Sphinx builds on two workers at once (both write docs/generated/)."""
    config = types.SimpleNamespace(pluginmanager=types.SimpleNamespace(hasplugin=lambda n: True))
    page = types.SimpleNamespace(path="docs/nodes.md")
    items = [GroupedItem("test_node", "ros"), GroupedItem("test_line", "ros"),
             GroupedItem("test_raw_loop", "ros"),
             GroupedItem("test_doc_examples", "ros", block=page),
             GroupedItem("test_doc_examples", block=page),
             GroupedItem("test_docs", "docs_build"), GroupedItem("test_model_paper")]
    conftest.pytest_collection_modifyitems(config, items)
    assert [item.added for item in items] == [
        ["dds-a"], ["dds-a"], ["dds-b"], ["dds-b"], ["doc-page:docs/nodes.md"], ["sphinx"], []]


def test_a_module_fixture_keeps_its_module_on_one_worker():
    """Catches a module- or class-scoped fixture built once per worker (the tolerance study's
    three runs of 150 000 builds were built on both workers, 16 s twice), and a session-scoped
    one taken for it (every module shares the session's: grouping by it would put the whole
    suite on one worker)."""
    config = types.SimpleNamespace(pluginmanager=types.SimpleNamespace(hasplugin=lambda n: True))

    def uses(scope):
        item = GroupedItem("test_studies")
        item._fixtureinfo = types.SimpleNamespace(
            names_closure=["bfv", "study"],
            name2fixturedefs={"bfv": [types.SimpleNamespace(scope="session")],
                              "study": [types.SimpleNamespace(scope=scope)]})
        return item
    items = [uses("module"), uses("class"), uses("session"), uses("function"),
             GroupedItem("test_studies")]
    conftest.pytest_collection_modifyitems(config, items)
    assert [item.added for item in items] == [
        ["module:test_studies"], ["module:test_studies"], [], [], []]


def test_the_workers_share_the_bowl_cache(tmp_path, monkeypatch):
    """Catches the FE bowl's cache kept per xdist worker (each worker built the flexible
    presets' bowls again, tens of seconds each), and a folder shared outside a run (a cache
    left from an earlier run would hide a build the tests must see)."""
    def factory(worker):
        base = tmp_path / "pytest-7" / f"popen-{worker}"
        base.mkdir(parents=True, exist_ok=True)
        made = []
        return types.SimpleNamespace(getbasetemp=lambda: base,
                                     mktemp=lambda name: made.append(name) or base / name)
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw0")
    first = conftest._run_folder(factory("gw0"), "feeder-model-cache")
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")
    second = conftest._run_folder(factory("gw1"), "feeder-model-cache")
    assert first == second == tmp_path / "pytest-7" / "feeder-model-cache"
    assert first.is_dir()
    monkeypatch.delenv("PYTEST_XDIST_WORKER")
    alone = conftest._run_folder(factory("main"), "feeder-model-cache")
    assert alone == tmp_path / "pytest-7" / "popen-main" / "feeder-model-cache"
