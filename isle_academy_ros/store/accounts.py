"""Accounts: users with a role, Argon2 password hashes, throttled logins, groups.

A password is only ever handed to :func:`set_password` / :func:`authenticate` and only its
Argon2id hash (``argon2-cffi`` defaults) is stored. After ``MAX_FAILURES`` wrong
passwords in a row an account is locked for ``LOCK_S`` seconds: even the right password is
refused until then.
"""
from __future__ import annotations

import re
from datetime import datetime, timedelta, timezone

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError, VerifyMismatchError
from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError

from isle_academy_ros.store import StoreError
from isle_academy_ros.store.database import Store
from isle_academy_ros.store.records import GroupRecord, LoginResult, UserRecord
from isle_academy_ros.store.schema import ROLES, Group, Membership, User

__all__ = ['MAX_FAILURES', 'LOCK_S', 'MIN_PASSWORD_LENGTH', 'AccountError', 'utc_now',
           'valid_username', 'create_user', 'ensure_trainee', 'set_password', 'authenticate',
           'get_user', 'get_user_by_id', 'list_users', 'use_hasher', 'create_group',
           'add_member', 'groups_of', 'all_groups', 'user_record']

MAX_FAILURES = 5
LOCK_S = 300
MIN_PASSWORD_LENGTH = 10
_USERNAME = re.compile(r'[A-Za-z0-9][A-Za-z0-9_.-]{0,63}')
_HASHER = PasswordHasher()
#: Verified against when the user does not exist, so both refusals take as long.
_DUMMY_HASH = _HASHER.hash('not a password of anyone')


def use_hasher(hasher: PasswordHasher) -> None:
    """Hash new passwords with ``hasher`` (e.g. lighter Argon2id parameters in tests);
    existing hashes keep verifying and are re-hashed at the next login."""
    global _HASHER, _DUMMY_HASH
    _HASHER = hasher
    _DUMMY_HASH = hasher.hash('not a password of anyone')


class AccountError(StoreError):
    """A bad username, role, password or group (the message says which)."""


def utc_now() -> datetime:
    """Now as the store keeps times: naive UTC."""
    return datetime.now(timezone.utc).replace(tzinfo=None)


def valid_username(name: str) -> bool:
    """1-64 of letters, digits, ``_ . -``, starting with a letter or digit."""
    return bool(_USERNAME.fullmatch(name or ''))


def user_record(user: User) -> UserRecord:
    return UserRecord(user.id, user.username, user.display_name or user.username, user.role,
                      bool(user.password_hash))


def _check_password(password: str) -> None:
    if len(password) < MIN_PASSWORD_LENGTH:
        raise AccountError(f'a password needs at least {MIN_PASSWORD_LENGTH} characters')


def create_user(store: Store, username: str, role: str = 'trainee', password: str | None = None,
                display_name: str = '') -> UserRecord:
    """A new account (AccountError if the name is taken or invalid, the role unknown or the
    password too short). Without a password it cannot log in until one is set."""
    if not valid_username(username):
        raise AccountError(f'{username!r} is not a valid user name (1-64 letters, digits, '
                           '_ . -)')
    if role not in ROLES:
        raise AccountError(f'unknown role {role!r}; one of {", ".join(ROLES)}')
    if password is not None:
        _check_password(password)
    try:
        with store.transaction() as db:
            user = User(username=username, role=role, display_name=display_name or username,
                        password_hash=_HASHER.hash(password) if password else '',
                        failed_logins=0, created_at=utc_now())
            db.add(user)
            db.flush()
            return user_record(user)
    except IntegrityError as err:
        raise AccountError(f'user {username!r} exists already') from err


def ensure_trainee(db, username: str) -> User:
    """The user ``username`` inside the open transaction ``db``, created as a trainee
    without password if new (a console registered a session before the account)."""
    if not valid_username(username):
        raise AccountError(f'{username!r} is not a valid trainee id')
    user = db.scalar(select(User).where(User.username == username))
    if user is None:
        user = User(username=username, role='trainee', display_name=username,
                    password_hash='', failed_logins=0, created_at=utc_now())
        db.add(user)
        db.flush()
    return user


def set_password(store: Store, username: str, password: str) -> None:
    """Set (or reset) a password; unlocks the account."""
    _check_password(password)
    with store.transaction() as db:
        user = db.scalar(select(User).where(User.username == username))
        if user is None:
            raise AccountError(f'no user {username!r}')
        user.password_hash = _HASHER.hash(password)
        user.failed_logins, user.locked_until = 0, None


def authenticate(store: Store, username: str, password: str,
                 now: datetime | None = None) -> LoginResult:
    """Check a login (see module docstring for the throttling)."""
    now = now or utc_now()
    with store.transaction() as db:
        user = db.scalar(select(User).where(User.username == username)) \
            if valid_username(username) else None
        if user is None or not user.password_hash:
            try:
                _HASHER.verify(_DUMMY_HASH, password)
            except VerificationError:
                pass
            return LoginResult('refused')
        if user.locked_until is not None and user.locked_until > now:
            return LoginResult('locked', retry_after_s=max(
                1, int((user.locked_until - now).total_seconds() + 0.999)))
        try:
            _HASHER.verify(user.password_hash, password)
        except (VerifyMismatchError, VerificationError, InvalidHashError):
            user.failed_logins += 1
            if user.failed_logins >= MAX_FAILURES:
                user.failed_logins = 0
                user.locked_until = now + timedelta(seconds=LOCK_S)
                return LoginResult('locked', retry_after_s=LOCK_S)
            return LoginResult('refused')
        user.failed_logins, user.locked_until = 0, None
        if _HASHER.check_needs_rehash(user.password_hash):
            user.password_hash = _HASHER.hash(password)
        return LoginResult('ok', user_record(user))


def get_user(store: Store, username: str) -> UserRecord | None:
    with store.reading() as db:
        user = db.scalar(select(User).where(User.username == username))
        return user_record(user) if user else None


def get_user_by_id(store: Store, user_id: int) -> UserRecord | None:
    with store.reading() as db:
        user = db.get(User, user_id)
        return user_record(user) if user else None


def list_users(store: Store, search: str = '', limit: int = 500) -> list[UserRecord]:
    """Accounts whose name contains ``search`` (plain text, case-insensitive)."""
    query = select(User).order_by(User.username).limit(limit)
    if search:
        escaped = search.lower().replace('\\', '\\\\').replace('%', r'\%').replace('_', r'\_')
        query = query.where(func.lower(User.username).like(f'%{escaped}%', escape='\\'))
    with store.reading() as db:
        return [user_record(u) for u in db.scalars(query)]


def create_group(store: Store, name: str) -> GroupRecord:
    name = name.strip()
    if not name or len(name) > 128:
        raise AccountError('a group needs a name of 1-128 characters')
    try:
        with store.transaction() as db:
            group = Group(name=name)
            db.add(group)
            db.flush()
            return GroupRecord(group.id, group.name)
    except IntegrityError as err:
        raise AccountError(f'group {name!r} exists already') from err


def add_member(store: Store, group_name: str, username: str) -> None:
    """Put ``username`` into group ``group_name`` (nothing happens if already in)."""
    with store.transaction() as db:
        group = db.scalar(select(Group).where(Group.name == group_name))
        user = db.scalar(select(User).where(User.username == username))
        if group is None:
            raise AccountError(f'no group {group_name!r}')
        if user is None:
            raise AccountError(f'no user {username!r}')
        exists = db.scalar(select(Membership).where(Membership.group_id == group.id,
                                                    Membership.user_id == user.id))
        if exists is None:
            db.add(Membership(group_id=group.id, user_id=user.id))


def groups_of(store: Store, user_id: int) -> list[GroupRecord]:
    with store.reading() as db:
        rows = db.scalars(select(Group).join(Membership, Membership.group_id == Group.id)
                          .where(Membership.user_id == user_id).order_by(Group.name))
        return [GroupRecord(g.id, g.name) for g in rows]


def all_groups(store: Store) -> list[GroupRecord]:
    with store.reading() as db:
        return [GroupRecord(g.id, g.name) for g in db.scalars(select(Group).order_by(Group.name))]
