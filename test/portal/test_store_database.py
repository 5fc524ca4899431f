"""Opening the store: migrations on open, on SQLite and PostgreSQL."""
import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from isle_academy_ros.store import StoreError
from isle_academy_ros.store.database import default_url, open_store
from isle_academy_ros.store.schema import Base


def test_opening_a_new_store_creates_every_table_at_the_newest_revision(store):
    assert store.table_names() == ['alembic_version', 'groups', 'memberships',
                                   'penalty_events', 'sessions', 'users']
    with store.engine.connect() as connection:
        context = MigrationContext.configure(connection)
        assert context.get_current_revision() == '0001'
        assert compare_metadata(context, Base.metadata) == []   # migrations == models


def test_opening_a_store_twice_keeps_its_rows(store_url):
    from isle_academy_ros.store.accounts import create_user, get_user
    first = open_store(store_url)
    create_user(first, 'alice')
    first.close()
    again = open_store(store_url)
    assert get_user(again, 'alice').role == 'trainee'
    again.close()


def test_the_default_store_is_a_sqlite_file_in_the_data_folder(monkeypatch, tmp_path):
    monkeypatch.delenv('ISLE_PORTAL_DB', raising=False)
    assert default_url() == 'sqlite:///data/portal.db'
    assert default_url(tmp_path) == f'sqlite:///{tmp_path}/portal.db'
    monkeypatch.setenv('ISLE_PORTAL_DB', 'postgresql+psycopg://x@h/db')
    assert default_url() == 'postgresql+psycopg://x@h/db'


def test_a_bad_url_or_an_unreachable_server_is_a_store_error_naming_it():
    with pytest.raises(StoreError, match='not a database URL'):
        open_store('no url at all')
    with pytest.raises(StoreError, match='cannot open the store postgresql') as caught:
        open_store('postgresql+psycopg://nobody:secret@127.0.0.1:1/none?connect_timeout=2')
    assert 'secret' not in str(caught.value)         # the password is never shown
