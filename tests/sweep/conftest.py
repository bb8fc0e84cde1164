"""One Dask LocalCluster (2 single-threaded worker processes) shared by the sweep tests."""

import logging

import pytest


@pytest.fixture(scope="session")
def dask_client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.CRITICAL)
    client = Client(cluster, set_as_default=False)
    yield client
    client.close()
    cluster.close()


@pytest.fixture
def client(dask_client):
    """The shared client, with both workers up (a test may have killed one)."""
    dask_client.wait_for_workers(2, timeout=60)
    return dask_client
