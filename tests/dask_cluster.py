"""A Dask LocalCluster for the tests of --scheduler: two worker processes of one thread each, started
once per test module (about a second) and shared by its tests. Skips when distributed is missing."""

from __future__ import annotations

import logging
import socket

import pytest


@pytest.fixture(scope="module")
def dask_address():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=logging.CRITICAL) as cluster:
        with distributed.Client(cluster, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=60)  # both registered: tests count the cluster's threads
        yield cluster.scheduler_address


def free_port() -> int:
    """A port nobody listens on (bound and released: the kernel does not hand it out again at once)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
