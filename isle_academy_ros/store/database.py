"""Opening a session store: a database URL (SQLite file by default, PostgreSQL for a
centre with several consoles) made current with the Alembic migrations, then a
``sessionmaker`` for short transactions.

    store = open_store('sqlite:///data/portal.db')
    store = open_store('postgresql+psycopg://portal@db.example/portal')
"""
from __future__ import annotations

import os
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy import create_engine, event, inspect
from sqlalchemy.engine import Engine, make_url
from sqlalchemy.exc import ArgumentError, OperationalError
from sqlalchemy.orm import Session as OrmSession
from sqlalchemy.orm import sessionmaker

from isle_academy_ros.store import StoreError

__all__ = ['DEFAULT_DATA_DIR', 'DB_URL_ENV', 'Store', 'default_url', 'open_store', 'migrate',
           'MIGRATIONS']

DEFAULT_DATA_DIR = Path('data')
#: Environment variable naming the store's URL (overridden by ``--db``).
DB_URL_ENV = 'ISLE_PORTAL_DB'
MIGRATIONS = Path(__file__).with_name('migrations')


def default_url(data_dir: str | Path | None = None) -> str:
    """``$ISLE_PORTAL_DB``, else the SQLite file ``<data_dir>/portal.db`` (``data/``)."""
    if data_dir is None and os.environ.get(DB_URL_ENV):
        return os.environ[DB_URL_ENV]
    path = Path(data_dir if data_dir is not None else DEFAULT_DATA_DIR) / 'portal.db'
    return f'sqlite:///{path}'


def _sqlite_pragmas(dbapi_connection, _record) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute('PRAGMA foreign_keys=ON')
    cursor.execute('PRAGMA journal_mode=WAL')     # readers never block the ingest
    cursor.execute('PRAGMA synchronous=FULL')     # a commit is on disk when it returns
    cursor.execute('PRAGMA busy_timeout=10000')
    cursor.close()


def migrate(engine: Engine) -> str:
    """Bring the database to the newest schema revision; returns that revision."""
    from alembic import command
    from alembic.config import Config
    from alembic.runtime.migration import MigrationContext
    config = Config()
    config.set_main_option('script_location', str(MIGRATIONS))
    with engine.begin() as connection:
        config.attributes['connection'] = connection
        command.upgrade(config, 'head')
    with engine.connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


@dataclass
class Store:
    """An open store: ``engine``, ``url`` (password hidden) and transactions."""
    engine: Engine
    url: str
    sessions: sessionmaker

    @contextmanager
    def transaction(self):
        """An ORM session in one transaction: committed on success, rolled back on any
        exception (nothing half-written)."""
        with self.sessions.begin() as session:
            yield session

    @contextmanager
    def reading(self):
        """An ORM session for reading only (rolled back at the end)."""
        session: OrmSession = self.sessions()
        try:
            yield session
        finally:
            session.rollback()
            session.close()

    def close(self) -> None:
        self.engine.dispose()

    def table_names(self) -> list[str]:
        return sorted(inspect(self.engine).get_table_names())


def open_store(url: str | None = None, *, migrate_schema: bool = True) -> Store:
    """Open (creating the SQLite file and its folder if needed) and migrate the store at
    ``url`` (default :func:`default_url`). StoreError with the reason if it cannot."""
    url = url or default_url()
    try:
        parsed = make_url(url)
    except ArgumentError as err:
        raise StoreError(f'{url!r} is not a database URL: {err}') from err
    if parsed.get_backend_name() == 'sqlite' and parsed.database not in (None, '', ':memory:'):
        Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
    try:
        engine = create_engine(parsed, pool_pre_ping=True)
    except (ArgumentError, ImportError) as err:
        raise StoreError(f'cannot use {parsed.render_as_string()}: {err}') from err
    if parsed.get_backend_name() == 'sqlite':
        event.listen(engine, 'connect', _sqlite_pragmas)
    try:
        if migrate_schema:
            migrate(engine)
    except OperationalError as err:
        engine.dispose()
        raise StoreError(f'cannot open the store {parsed.render_as_string()}: '
                         f'{err.orig}') from err
    return Store(engine, parsed.render_as_string(hide_password=True),
                 sessionmaker(engine, expire_on_commit=False))
