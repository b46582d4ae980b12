"""A small 6-D workspace, evaluated, labelled and with its clearance, built once; tests that
damage a store work on a copy of it."""

import shutil

import pytest
from built_store import build


@pytest.fixture(scope="session")
def built(tmp_path_factory, paper):
    """The directory of the built store (never written by a test: copy it first)."""
    path = tmp_path_factory.mktemp("built") / "w.zarr"
    build(path, paper)
    return path


@pytest.fixture
def copy(built, tmp_path):
    """A fresh copy of the built store, open: a test may damage it."""
    from sgpgrid.workspace import open_workspace

    target = tmp_path / "w.zarr"
    shutil.copytree(built, target)
    return open_workspace(target)
