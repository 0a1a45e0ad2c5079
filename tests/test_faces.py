"""The packages' faces (issue 26): the modules that moved out of ``control/`` (to ``plant/``
and ``sensing/``) keep their old spellings, as the very same module objects, so a user's
``from feeder_model.control.lockin import LockIn`` goes on working and an isinstance check
across the two spellings holds."""

import importlib

import pytest

MOVED = {"virtual_feeder": "plant", "virtual_supply": "plant", "station_feeder": "plant",
         "raw_link": "plant", "lockin": "sensing", "stream_lockin": "sensing",
         "stream_health": "sensing"}


@pytest.mark.parametrize("name", sorted(MOVED))
def test_an_old_spelling_is_the_new_module(name):
    """Catches a moved module whose old spelling fails to import, or is a copy (a second
    module object: its classes would not be the new ones, isinstance would fail)."""
    old = importlib.import_module(f"feeder_model.control.{name}")
    new = importlib.import_module(f"feeder_model.{MOVED[name]}.{name}")
    assert old is new


def test_the_old_from_import_spelling_gives_the_new_classes():
    """Catches an alias registered too late for ``from ... import`` (a fresh interpreter
    imports the old dotted name before anything imported the new one)."""
    import subprocess
    import sys
    code = ("from feeder_model.control.stream_lockin import StreamLockIn\n"
            "import feeder_model.sensing.stream_lockin as m\n"
            "assert StreamLockIn is m.StreamLockIn\n"
            "from feeder_model.control.virtual_feeder import VirtualFeeder\n"
            "import feeder_model.plant.virtual_feeder as p\n"
            "assert VirtualFeeder is p.VirtualFeeder\n")
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0


def test_the_architecture_page_and_the_layers_name_every_package():
    """Catches a package added or moved without its line in docs/architecture.md's layout, or
    left out of the import-linter layers (then nothing checks what it imports)."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    packages = sorted(p.name for p in (root / "feeder_model").iterdir()
                      if (p / "__init__.py").exists())
    page = (root / "docs" / "architecture.md").read_text(encoding="utf-8")
    contracts = (root / ".importlinter").read_text(encoding="utf-8")
    assert [p for p in packages if f"  {p}/" not in page] == []
    assert [p for p in packages if f"feeder_model.{p}\n" not in contracts
            and f"feeder_model.{p} " not in contracts] == []


#: A face's name that is also a submodule's name hides the module on the package (``import
#: feeder_model.studies.retune as m`` would give the function): these are left off the faces.
#: measurement.identify and analysis.compare / .sensitivity did so before the faces and stay
#: (their renames are the next step of issue 26).
SHADOWING_KEPT = {"measurement": {"identify"}, "analysis": {"compare", "sensitivity"}}
FACES = ["analysis", "batch", "conveying", "control", "core", "dynamics", "electromagnet",
         "files", "measurement", "plant", "sensing", "service", "station", "studies"]


@pytest.mark.parametrize("package", FACES)
def test_every_face_says_what_it_offers(package):
    """Catches a face that lists a name it does not have (``from feeder_model.X import *``
    fails), a package without a face, and a new name that hides a submodule."""
    import pkgutil
    face = importlib.import_module(f"feeder_model.{package}")
    assert face.__all__, f"feeder_model.{package} has no __all__"
    assert [name for name in face.__all__ if not hasattr(face, name)] == []
    submodules = {info.name for info in pkgutil.iter_modules(face.__path__)}
    assert submodules & set(face.__all__) == SHADOWING_KEPT.get(package, set())


def test_the_documented_spellings_import():
    """Catches a face that drops a documented spelling (issue 26: ``from
    feeder_model.conveying import convey`` and the like) or the old module path."""
    from feeder_model.conveying import convey
    from feeder_model.conveying.solver import convey as old
    from feeder_model.electromagnet import Coil, supply_steady_state  # noqa: F401
    from feeder_model.station import Station  # noqa: F401
    from feeder_model.sensing import StreamLockIn  # noqa: F401
    from feeder_model.control import Controller  # noqa: F401
    assert convey is old
