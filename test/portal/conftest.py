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


@pytest.fixture(autouse=True, scope='session')
def light_argon2():
    """Argon2id with small parameters: the suite logs in hundreds of times on 2 cores."""
    from argon2 import PasswordHasher

    from isle_academy_ros.store import accounts
    default = accounts._HASHER
    accounts.use_hasher(PasswordHasher(time_cost=1, memory_cost=8192, parallelism=1))
    yield
    accounts.use_hasher(default)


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


from portal_client import PortalClient  # noqa: E402


@pytest.fixture
def centre_store(store):
    from populate import centre
    ids = centre(store)
    return store, ids


@pytest.fixture
def portal(centre_store):
    """A portal app over the filled store: (client factory, session ids, store)."""
    from starlette.testclient import TestClient

    from isle_academy_ros.portal.app import PortalConfig, create_app
    store, ids = centre_store
    app = create_app(PortalConfig(store, 'test-secret-key'))
    clients = []

    def new_client():
        client = TestClient(app, base_url='http://127.0.0.1')
        clients.append(client)
        return PortalClient(client)
    yield new_client, ids, store
    for client in clients:
        client.close()
