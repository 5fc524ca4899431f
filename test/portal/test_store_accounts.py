"""Accounts: Argon2 hashes only, throttled logins, roles and groups (SQLite, PostgreSQL)."""
from datetime import timedelta

import pytest
from sqlalchemy import text

from isle_academy_ros.store.accounts import (LOCK_S, MAX_FAILURES, AccountError, add_member,
                                             authenticate, create_group, create_user,
                                             groups_of, list_users, set_password, utc_now)

PASSWORD = 'correct horse battery'


def test_a_password_is_stored_only_as_an_argon2id_hash(store):
    create_user(store, 'alice', 'trainee', PASSWORD)
    with store.engine.connect() as connection:
        dump = [tuple(map(str, row)) for row in connection.execute(text('SELECT * FROM users'))]
    assert dump and all(PASSWORD not in cell for row in dump for cell in row)
    assert any(cell.startswith('$argon2id$') for row in dump for cell in row)
    assert authenticate(store, 'alice', PASSWORD).status == 'ok'


def test_a_wrong_password_and_an_unknown_user_are_refused_alike(store):
    create_user(store, 'alice', 'trainee', PASSWORD)
    assert authenticate(store, 'alice', 'wrong password!').status == 'refused'
    assert authenticate(store, 'mallory', PASSWORD).status == 'refused'
    assert authenticate(store, "' OR 1=1 --", PASSWORD).status == 'refused'


def test_after_max_failures_the_account_is_locked_even_for_the_right_password(store):
    create_user(store, 'alice', 'trainee', PASSWORD)
    now = utc_now()
    results = [authenticate(store, 'alice', f'wrong {k}', now).status
               for k in range(MAX_FAILURES)]
    assert results == ['refused'] * (MAX_FAILURES - 1) + ['locked']
    locked = authenticate(store, 'alice', PASSWORD, now + timedelta(seconds=1))
    assert locked.status == 'locked' and 0 < locked.retry_after_s <= LOCK_S
    later = now + timedelta(seconds=LOCK_S + 1)
    assert authenticate(store, 'alice', PASSWORD, later).status == 'ok'


def test_a_success_resets_the_failure_count(store):
    create_user(store, 'alice', 'trainee', PASSWORD)
    for _ in range(MAX_FAILURES - 1):
        authenticate(store, 'alice', 'nope nope nope')
    assert authenticate(store, 'alice', PASSWORD).status == 'ok'
    assert authenticate(store, 'alice', 'nope nope nope').status == 'refused'


def test_an_account_without_password_cannot_log_in_until_one_is_set(store):
    create_user(store, 'bob')
    assert authenticate(store, 'bob', '').status == 'refused'
    set_password(store, 'bob', PASSWORD)
    assert authenticate(store, 'bob', PASSWORD).user.username == 'bob'


def test_bad_names_roles_passwords_and_duplicates_are_refused_with_the_reason(store):
    with pytest.raises(AccountError, match='not a valid user name'):
        create_user(store, '../etc')
    with pytest.raises(AccountError, match='unknown role'):
        create_user(store, 'carol', 'root')
    with pytest.raises(AccountError, match='at least 10 characters'):
        create_user(store, 'carol', 'trainee', 'short')
    create_user(store, 'carol')
    with pytest.raises(AccountError, match="'carol' exists already"):
        create_user(store, 'carol')


def test_groups_hold_trainees_and_instructors(store):
    create_user(store, 'alice')
    create_user(store, 'ines', 'instructor', PASSWORD)
    group = create_group(store, 'Cohort A')
    add_member(store, 'Cohort A', 'alice')
    add_member(store, 'Cohort A', 'ines')
    add_member(store, 'Cohort A', 'ines')      # twice is once
    ines = [u for u in list_users(store) if u.username == 'ines'][0]
    assert groups_of(store, ines.id) == [group]
    with pytest.raises(AccountError, match="no group 'B'"):
        add_member(store, 'B', 'alice')


def test_user_search_treats_sql_and_wildcards_as_plain_text(store):
    for name in ('alice', 'alan', 'bob'):
        create_user(store, name)
    assert [u.username for u in list_users(store, 'al')] == ['alan', 'alice']
    for attack in ("' OR '1'='1", '%', '_', "'; DROP TABLE users; --", 'a\\'):
        assert list_users(store, attack) == []
    assert len(list_users(store)) == 3
