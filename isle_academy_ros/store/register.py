"""The ingest step ``bringup --trainee ID`` runs when its session has ended and the
recorder has closed the bag: the bag is imported for that trainee into the store
(the same :func:`~isle_academy_ros.store.ingest.ingest_bag` as the ``ingest`` command)."""
from __future__ import annotations

from pathlib import Path

from isle_academy_ros.store import StoreError
from isle_academy_ros.store.database import default_url, open_store
from isle_academy_ros.store.ingest import describe, ingest_bag

__all__ = ['register_bag']


def register_bag(bag: str | Path, trainee: str, url: str | None = None) -> tuple[bool, str]:
    """Import ``bag`` for ``trainee`` into the store at ``url`` (default
    :func:`default_url`); (stored, a line saying what happened)."""
    try:
        store = open_store(url or default_url())
    except StoreError as err:
        return False, f'session not registered: {err}'
    try:
        outcome = ingest_bag(store, bag, trainee=trainee)
        where = store.url
    finally:
        store.close()
    stored = outcome.status in ('imported', 'duplicate')
    return stored, f'{"registered" if stored else "not registered"} in {where}: ' \
                   f'{describe(outcome)}'
