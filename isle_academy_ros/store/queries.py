"""What the portal shows, each behind an access check on the viewer.

Access rules: a trainee sees only themself; an instructor sees the trainees of the
groups they are a member of; an admin sees everyone. A session, report or bag of someone
the viewer may not see raises :class:`AccessDenied` (the portal answers 404, so it does
not even tell that it exists). Search terms are bound parameters, never SQL text.
"""
from __future__ import annotations

import csv
import io
import json
from collections import defaultdict
from datetime import date, datetime, time, timedelta

from sqlalchemy import func, select
from sqlalchemy.orm import aliased

from isle_academy_ros.store import AccessDenied
from isle_academy_ros.store.accounts import user_record
from isle_academy_ros.store.database import Store
from isle_academy_ros.store.records import (Curve, GroupCell, GroupRecord, GroupTable,
                                            PenaltyRecord, SessionDetail, SessionRecord,
                                            UserRecord)
from isle_academy_ros.store.schema import Group, Membership, Session, User

__all__ = ['SessionFilter', 'visible_trainees', 'trainee_for', 'trainee_sessions',
           'count_sessions', 'session_detail', 'learning_curves', 'visible_groups',
           'group_table', 'sessions_csv', 'scenarios_of']

CSV_COLUMNS = ('session_id', 'trainee', 'scenario', 'started_utc', 'ended_utc', 'state',
               'total', 'software_version', 'name', 'checksum')


class SessionFilter:
    """Filter of a sessions table: ``scenario`` (exact name, '' = all) and a date range
    ``date_from``..``date_to`` inclusive (UTC days, None = open)."""

    def __init__(self, scenario: str = '', date_from: date | None = None,
                 date_to: date | None = None) -> None:
        self.scenario, self.date_from, self.date_to = scenario, date_from, date_to

    def apply(self, query):
        if self.scenario:
            query = query.where(Session.scenario == self.scenario)
        if self.date_from is not None:
            query = query.where(Session.started_at >= datetime.combine(self.date_from, time()))
        if self.date_to is not None:
            query = query.where(Session.started_at <
                                datetime.combine(self.date_to + timedelta(days=1), time()))
        return query


def _record(row: Session, trainee: str) -> SessionRecord:
    return SessionRecord(row.id, trainee, row.name, row.scenario, row.title, row.started_at,
                         row.ended_at, row.state, row.total, row.software_version,
                         row.bag_path, row.checksum, row.repaired, row.live_total,
                         row.live_breakdown_equal)


def _visible_ids_query(viewer: UserRecord):
    """A select of the user ids ``viewer`` may see (None: everyone)."""
    if viewer.role == 'admin':
        return None
    if viewer.role == 'instructor':
        mine = aliased(Membership)
        theirs = aliased(Membership)
        return (select(theirs.user_id).join(mine, mine.group_id == theirs.group_id)
                .where(mine.user_id == viewer.id))
    return select(User.id).where(User.id == viewer.id)


def _may_see(db, viewer: UserRecord, user_id: int) -> bool:
    if viewer.role == 'admin' or viewer.id == user_id:
        return True
    if viewer.role != 'instructor':
        return False
    return user_id in set(db.scalars(_visible_ids_query(viewer)))


def visible_trainees(store: Store, viewer: UserRecord) -> list[UserRecord]:
    """The trainees ``viewer`` may see, by name."""
    query = select(User).where(User.role == 'trainee').order_by(User.username)
    ids = _visible_ids_query(viewer)
    if ids is not None:
        query = query.where(User.id.in_(ids))
    with store.reading() as db:
        return [user_record(u) for u in db.scalars(query)]


def trainee_for(store: Store, viewer: UserRecord, username: str) -> UserRecord:
    """The user ``username`` if ``viewer`` may see them; AccessDenied otherwise (also if
    there is no such user: the two are not told apart)."""
    with store.reading() as db:
        user = db.scalar(select(User).where(User.username == username))
        if user is None or not _may_see(db, viewer, user.id):
            raise AccessDenied(f'no trainee {username!r} for {viewer.username}')
        return user_record(user)


def trainee_sessions(store: Store, viewer: UserRecord, username: str,
                     where: SessionFilter | None = None, limit: int | None = None
                     ) -> list[SessionRecord]:
    """Sessions of trainee ``username``, newest first, filtered by ``where``."""
    trainee = trainee_for(store, viewer, username)
    query = select(Session).where(Session.trainee_id == trainee.id) \
        .order_by(Session.started_at.desc(), Session.id.desc())
    query = (where or SessionFilter()).apply(query)
    if limit is not None:
        query = query.limit(limit)
    with store.reading() as db:
        return [_record(row, trainee.username) for row in db.scalars(query)]


def count_sessions(store: Store, viewer: UserRecord, username: str,
                   where: SessionFilter | None = None) -> int:
    trainee = trainee_for(store, viewer, username)
    query = select(func.count(Session.id)).where(Session.trainee_id == trainee.id)
    with store.reading() as db:
        return int(db.scalar((where or SessionFilter()).apply(query)))


def scenarios_of(store: Store, viewer: UserRecord, username: str) -> list[str]:
    trainee = trainee_for(store, viewer, username)
    with store.reading() as db:
        return list(db.scalars(select(Session.scenario).where(Session.trainee_id == trainee.id)
                               .distinct().order_by(Session.scenario)))


def session_detail(store: Store, viewer: UserRecord, session_id: int) -> SessionDetail:
    """One session with its breakdown and penalty events (AccessDenied if ``viewer`` may
    not see its trainee, or there is no such session)."""
    with store.reading() as db:
        row = db.get(Session, session_id)
        if row is None or not _may_see(db, viewer, row.trainee_id):
            raise AccessDenied(f'no session {session_id} for {viewer.username}')
        penalties = tuple(PenaltyRecord(p.elapsed_s, p.penalty, p.instrument, p.body, p.points)
                          for p in row.penalties)
        return SessionDetail(_record(row, row.trainee.username), json.loads(row.breakdown_json),
                             penalties)


def learning_curves(store: Store, viewer: UserRecord, username: str) -> list[Curve]:
    """Per scenario the trainee has run: their total per run (1st, 2nd, ... by start time)
    and the cohort's mean total per run number (every trainee in the store)."""
    trainee = trainee_for(store, viewer, username)
    run = func.row_number().over(partition_by=(Session.trainee_id, Session.scenario),
                                 order_by=(Session.started_at, Session.id)).label('run')
    ranked = select(Session.trainee_id, Session.scenario, Session.total, run).subquery()
    with store.reading() as db:
        own = db.execute(select(ranked.c.scenario, ranked.c.run, ranked.c.total)
                         .where(ranked.c.trainee_id == trainee.id)
                         .order_by(ranked.c.scenario, ranked.c.run)).all()
        scenarios = sorted({s for s, _, _ in own})
        cohort = db.execute(select(ranked.c.scenario, ranked.c.run, func.avg(ranked.c.total))
                            .where(ranked.c.scenario.in_(scenarios))
                            .group_by(ranked.c.scenario, ranked.c.run)
                            .order_by(ranked.c.scenario, ranked.c.run)).all()
    runs, means = defaultdict(list), defaultdict(list)
    for scenario, k, total in own:
        runs[scenario].append((int(k), float(total)))
    for scenario, k, mean in cohort:
        means[scenario].append((int(k), float(mean)))
    return [Curve(s, tuple(runs[s]), tuple(means[s])) for s in scenarios]


def visible_groups(store: Store, viewer: UserRecord) -> list[GroupRecord]:
    """Groups ``viewer`` follows (an admin: all; a trainee: none)."""
    query = select(Group).order_by(Group.name)
    if viewer.role == 'trainee':
        return []
    if viewer.role == 'instructor':
        query = query.join(Membership, Membership.group_id == Group.id) \
            .where(Membership.user_id == viewer.id)
    with store.reading() as db:
        return [GroupRecord(g.id, g.name) for g in db.scalars(query)]


def group_table(store: Store, viewer: UserRecord, group_id: int) -> GroupTable:
    """The trainee × scenario table (best, latest total, number of runs) of a group the
    viewer follows (AccessDenied otherwise)."""
    if not any(g.id == group_id for g in visible_groups(store, viewer)):
        raise AccessDenied(f'no group {group_id} for {viewer.username}')
    with store.reading() as db:
        group = db.get(Group, group_id)
        group = GroupRecord(group.id, group.name)
        trainees = [user_record(u) for u in db.scalars(
            select(User).join(Membership, Membership.user_id == User.id)
            .where(Membership.group_id == group_id, User.role == 'trainee')
            .order_by(User.username))]
        ids = [t.id for t in trainees]
        latest = func.row_number().over(partition_by=(Session.trainee_id, Session.scenario),
                                        order_by=(Session.started_at.desc(),
                                                  Session.id.desc())).label('newest')
        ranked = select(Session.trainee_id, Session.scenario, Session.total, latest) \
            .where(Session.trainee_id.in_(ids)).subquery()
        stats = db.execute(select(ranked.c.trainee_id, ranked.c.scenario,
                                  func.max(ranked.c.total), func.count())
                           .group_by(ranked.c.trainee_id, ranked.c.scenario)).all() if ids else []
        newest = {(t, s): total for t, s, total in db.execute(
            select(ranked.c.trainee_id, ranked.c.scenario, ranked.c.total)
            .where(ranked.c.newest == 1)).all()} if ids else {}
    names = {t.id: t.username for t in trainees}
    cells = {(names[t], s): GroupCell(float(best), float(newest[(t, s)]), int(n))
             for t, s, best, n in stats}
    scenarios = tuple(sorted({s for _, s in cells}))
    return GroupTable(group, tuple(trainees), scenarios, cells)


def sessions_csv(rows: list[SessionRecord]) -> str:
    """The sessions as CSV (UTC ISO times, totals with 6 decimals). Cells that a
    spreadsheet would run as a formula are prefixed with an apostrophe."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow(CSV_COLUMNS)

    def cell(value) -> str:
        text = str(value)
        return "'" + text if text[:1] in ('=', '+', '-', '@') and not _is_number(text) else text

    for r in rows:
        writer.writerow([cell(v) for v in (r.id, r.trainee, r.scenario,
                                            r.started_at.isoformat(), r.ended_at.isoformat(),
                                            r.state, f'{r.total:.6f}', r.software_version,
                                            r.name, r.checksum)])
    return out.getvalue()


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False
