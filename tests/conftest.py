import importlib.util
import os
from pathlib import Path

import pytest

# Headless plotting everywhere in the tests.
os.environ.setdefault("MPLBACKEND", "Agg")


def _load_drawings():
    """tests/vision/drawings.py, loaded by path (the test folders are not packages)."""
    path = Path(__file__).parent / "vision" / "drawings.py"
    spec = importlib.util.spec_from_file_location("mechrec_test_drawings", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_drawings = _load_drawings()


@pytest.fixture(scope="session")
def drawn_set():
    """A few drawn four-bars (training) and a small trained model, shared by tests."""
    return _drawings.drawn_training_set()


@pytest.fixture
def make_four_bar():
    return _drawings.four_bar


@pytest.fixture
def drawer():
    return _drawings.draw


@pytest.fixture
def neighbour_pairs():
    """Pairs of a mechanism's joints on two bodies that share a joint, not on one body."""
    return _drawings.neighbour_pairs
