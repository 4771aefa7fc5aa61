"""Session set-up shared by every test module."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def _ray_table_cache(tmp_path_factory):
    # The ray-table disk cache (difnav_cli/sim/table_cache.py) goes to a folder of this session, not to
    # the user's ~/.cache; set in the environment, so the CLI subprocesses the tests start share it.
    old = os.environ.get("DIFNAV_CACHE_DIR")
    os.environ["DIFNAV_CACHE_DIR"] = str(tmp_path_factory.mktemp("difnav-cache"))
    yield
    if old is None:
        os.environ.pop("DIFNAV_CACHE_DIR", None)
    else:
        os.environ["DIFNAV_CACHE_DIR"] = old
