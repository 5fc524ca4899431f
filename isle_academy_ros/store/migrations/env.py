"""Alembic environment of the session store: run by :func:`..database.migrate` with the
open connection in ``config.attributes['connection']`` (no alembic.ini, no URL here)."""
from alembic import context

from isle_academy_ros.store.schema import Base

connection = context.config.attributes['connection']
context.configure(connection=connection, target_metadata=Base.metadata,
                  render_as_batch=connection.dialect.name == 'sqlite')
with context.begin_transaction():
    context.run_migrations()
