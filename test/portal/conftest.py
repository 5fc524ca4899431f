"""Fixtures of the portal tests: a store on SQLite and on a real PostgreSQL server,
synthetic scored bags, a running portal."""
import itertools
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from postgres import PostgresServer  # noqa: E402

from isle_academy_ros.store.database import open_store  # noqa: E402

_names = itertools.count()


@pytest.fixture(scope='session')
def postgres_server():
    server = PostgresServer().start()
    yield server
    server.stop()


@pytest.fixture(params=['sqlite', 'postgresql'])
def store_url(request, tmp_path):
    """A fresh, empty store's URL, once on SQLite and once on PostgreSQL."""
    if request.param == 'sqlite':
        return f'sqlite:///{tmp_path}/portal.db'
    server = request.getfixturevalue('postgres_server')
    return server.create_database(f'portal_test_{next(_names)}')


@pytest.fixture
def store(store_url):
    opened = open_store(store_url)
    yield opened
    opened.close()


@pytest.fixture
def sqlite_store(tmp_path):
    opened = open_store(f'sqlite:///{tmp_path}/portal.db')
    yield opened
    opened.close()
