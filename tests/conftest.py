from pathlib import Path

import pytest


def pytest_addoption(parser):
    parser.addoption("--robots", action="store_true", help="run the tests marked robots (the whole robot collection)")
    parser.addoption("--robot-seconds", type=float, default=None,
                     help="with --robots: a robot whose analysis takes longer fails (default: no limit)")
    parser.addoption("--robot-memory", type=float, default=None,
                     help="with --robots: GB of address space a robot's analysis may add (a MemoryError fails it "
                          "instead of the machine running out; default: no limit)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--robots"):
        return
    skip = pytest.mark.skip(reason="the whole robot collection: run with --robots (pip install -e '.[robots]')")
    for item in items:
        if "robots" in item.keywords:
            item.add_marker(skip)


ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"


@pytest.fixture
def write_case(tmp_path):
    """Write a mechanism file from text and return its path."""
    def write(text: str, name: str = "case.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return write
