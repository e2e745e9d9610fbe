"""Fixtures of the hoidini-server suite: the real binary with the real embedded model, on loopback.

`server` starts one hoidini-server (`server(*flags, data_dir=None)`), an autouse fixture stops every
instance a test started, and every JSON answer the suite sees is kept for the OpenAPI check
(test_openapi.py, run last).
"""
import os
import pathlib

import pytest

import helpers


def pytest_collection_modifyitems(config, items):
    """Run the OpenAPI check last: it validates the answers every other test collected."""
    items.sort(key=lambda item: item.module.__name__ == "test_openapi")


@pytest.fixture(autouse=True)
def _stop_servers():
    """Stops every ServerProcess (and helper process) a test started, whatever the outcome."""
    yield
    helpers.stop_all()


@pytest.fixture
def server(tmp_path):
    """A function that starts a ready hoidini-server: server(*flags, data_dir=None, env=None, prefix=())."""
    counter = iter(range(1000))

    def start(*flags, data_dir=None, env=None, wait_ready=True, prefix=()):
        data = pathlib.Path(data_dir) if data_dir else tmp_path / f"data{next(counter)}"
        proc = helpers.ServerProcess(data, flags, env=env, log_dir=tmp_path, prefix=prefix)
        proc.start(wait_ready=wait_ready)
        return proc

    return start


@pytest.fixture
def cli():
    """The path of the `hoidini` command line ($HOIDINI_CLI)."""
    path = pathlib.Path(helpers.CLI)
    if not path.is_file():
        pytest.fail(f"hoidini CLI not found at {path} (set HOIDINI_CLI)")
    return path


@pytest.fixture(scope="session")
def repo_root():
    return helpers.REPO


def pytest_report_header(config):
    return [f"hoidini-server: {helpers.SERVER}", f"hoidini: {helpers.CLI}", f"cores: {len(os.sched_getaffinity(0))}"]
