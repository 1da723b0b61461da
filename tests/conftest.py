"""Shared fixtures. Real data comes from ../shared/data; tests that need it skip with the reason."""

from __future__ import annotations

import os
import zlib

import numpy as np
import pytest

from pymodel import paths
from pymodel.apps import scenes


@pytest.fixture(scope="session")
def shared_data():
    root = paths.shared_data_dir()
    if root is None:
        pytest.skip("../shared/data is not present on this machine (set GAME_SHARED_DATA to point at it)")
    return root


@pytest.fixture(scope="session")
def room_small():
    """The default room scene, voxel-filtered to ~12K points (deterministic)."""
    return scenes.room(12_000, seed=0)


@pytest.fixture(scope="session")
def bunny(shared_data):
    from pymodel.apps.io import load_cloud

    path = shared_data / "stanford_bunny" / "reconstruction" / "bun_zipper.ply"
    if not path.exists():
        pytest.skip(f"{path} missing from ../shared/data")
    return load_cloud(path)


@pytest.fixture
def rng(request):
    """Per-test numpy generator: seeded from the test id (stable across runs), or from
    $GAME_SEED to replay or vary a run. The seed is printed (shown when a test fails)."""
    base = os.environ.get("GAME_SEED")
    seed = int(base) if base else zlib.crc32(request.node.nodeid.encode())
    print(f"numpy seed {seed} for {request.node.nodeid} (replay: GAME_SEED={seed})")
    return np.random.default_rng(seed)
