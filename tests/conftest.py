"""Shared pytest fixtures and markers."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


def pytest_collection_modifyitems(config, items):
    """Skip ``yade`` tests with a clear reason where no yade executable exists."""
    if shutil.which(os.environ.get("SRMYADE_YADE", "yade")):
        return
    skip = pytest.mark.skip(reason="yade not installed (apt-get install yade)")
    for item in items:
        if "yade" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def shared_dir() -> Path:
    """The project's shared/ folder (real third-party data); skip if absent."""
    if not SHARED.is_dir():
        pytest.skip("../shared not present beside the checkout")
    return SHARED
