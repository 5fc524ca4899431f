"""store: the training centre's session store (SQLAlchemy 2; SQLite by default, PostgreSQL
from a database URL). ``schema`` holds the tables, ``database`` opens a store and applies
the Alembic migrations, ``accounts`` the users, groups and passwords, ``queries`` what the
portal shows (always through an access check), ``ingest`` imports recorded bags.

Everything leaves this package as frozen dataclasses (:mod:`.records`), never as ORM rows.
"""


class StoreError(Exception):
    """Base of the store's errors."""


class AccessDenied(StoreError):
    """The viewer may not see this (the portal answers 404: it does not say it exists)."""


__all__ = ['StoreError', 'AccessDenied']
