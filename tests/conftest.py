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
