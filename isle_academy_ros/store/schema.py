"""The tables of the session store (SQLAlchemy 2 declarative). Times are naive UTC
``DateTime`` columns (the same on SQLite and PostgreSQL); scores are points out of 100.

The Alembic migrations under ``migrations/versions`` create exactly these tables; a test
checks that the migrated schema and this module agree.
"""
from __future__ import annotations

from datetime import datetime

from sqlalchemy import (Boolean, DateTime, Float, ForeignKey, Integer, String, Text,
                        UniqueConstraint)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

__all__ = ['Base', 'User', 'Group', 'Membership', 'Session', 'PenaltyEvent', 'ROLES']

#: Account roles: a trainee sees their own sessions, an instructor the trainees of their
#: groups, an admin manages accounts (and sees everything).
ROLES = ('trainee', 'instructor', 'admin')


class Base(DeclarativeBase):
    pass


class User(Base):
    __tablename__ = 'users'
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    username: Mapped[str] = mapped_column(String(64), unique=True, nullable=False)
    display_name: Mapped[str] = mapped_column(String(128), nullable=False, default='')
    role: Mapped[str] = mapped_column(String(16), nullable=False, default='trainee')
    #: Argon2 hash (``$argon2id$...``); empty: the account cannot log in yet.
    password_hash: Mapped[str] = mapped_column(String(256), nullable=False, default='')
    failed_logins: Mapped[int] = mapped_column(Integer, nullable=False, default=0)
    locked_until: Mapped[datetime | None] = mapped_column(DateTime, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime, nullable=False)
    sessions: Mapped[list[Session]] = relationship(back_populates='trainee')


class Group(Base):
    __tablename__ = 'groups'
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(128), unique=True, nullable=False)


class Membership(Base):
    """A user in a group: trainees are followed by the group's instructors."""
    __tablename__ = 'memberships'
    __table_args__ = (UniqueConstraint('group_id', 'user_id', name='uq_membership'),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    group_id: Mapped[int] = mapped_column(ForeignKey('groups.id', ondelete='CASCADE'),
                                          nullable=False, index=True)
    user_id: Mapped[int] = mapped_column(ForeignKey('users.id', ondelete='CASCADE'),
                                         nullable=False, index=True)


class Session(Base):
    """One recorded training session, scored from its bag."""
    __tablename__ = 'sessions'
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    trainee_id: Mapped[int] = mapped_column(ForeignKey('users.id'), nullable=False, index=True)
    name: Mapped[str] = mapped_column(String(256), nullable=False)
    scenario: Mapped[str] = mapped_column(String(128), nullable=False, index=True)
    title: Mapped[str] = mapped_column(String(256), nullable=False, default='')
    started_at: Mapped[datetime] = mapped_column(DateTime, nullable=False, index=True)
    ended_at: Mapped[datetime] = mapped_column(DateTime, nullable=False)
    state: Mapped[str] = mapped_column(String(32), nullable=False)
    total: Mapped[float] = mapped_column(Float, nullable=False)
    #: The full final breakdown as JSON text (what ``score`` prints).
    breakdown_json: Mapped[str] = mapped_column(Text, nullable=False)
    #: The live final's total (equal to ``total``: the ingest refuses a bag otherwise).
    live_total: Mapped[float] = mapped_column(Float, nullable=False)
    #: Whether the whole live breakdown equals the recomputed one (metric values can differ
    #: slightly when the live node missed samples the recorder got, or the reverse).
    live_breakdown_equal: Mapped[bool] = mapped_column(Boolean, nullable=False, default=True)
    software_version: Mapped[str] = mapped_column(String(64), nullable=False, default='')
    bag_path: Mapped[str] = mapped_column(Text, nullable=False)
    #: sha256 over the bag's .mcap files (names and bytes): a bag is imported once.
    checksum: Mapped[str] = mapped_column(String(64), unique=True, nullable=False)
    repaired: Mapped[bool] = mapped_column(Boolean, nullable=False, default=False)
    ingested_at: Mapped[datetime] = mapped_column(DateTime, nullable=False)
    trainee: Mapped[User] = relationship(back_populates='sessions')
    penalties: Mapped[list[PenaltyEvent]] = relationship(
        back_populates='session', cascade='all, delete-orphan', order_by='PenaltyEvent.id')


class PenaltyEvent(Base):
    """One penalty of a session as the live analytics published it."""
    __tablename__ = 'penalty_events'
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    session_id: Mapped[int] = mapped_column(ForeignKey('sessions.id', ondelete='CASCADE'),
                                            nullable=False, index=True)
    elapsed_s: Mapped[float] = mapped_column(Float, nullable=False)
    penalty: Mapped[str] = mapped_column(String(64), nullable=False)
    instrument: Mapped[str] = mapped_column(String(64), nullable=False, default='')
    body: Mapped[str] = mapped_column(String(128), nullable=False, default='')
    points: Mapped[float] = mapped_column(Float, nullable=False)
    session: Mapped[Session] = relationship(back_populates='penalties')
