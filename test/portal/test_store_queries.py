"""What the portal shows, behind the access rules (SQLite and PostgreSQL)."""
from datetime import date

import pytest
from populate import centre
from sqlalchemy import func, select

from isle_academy_ros.store import AccessDenied
from isle_academy_ros.store.accounts import get_user
from isle_academy_ros.store.queries import (SessionFilter, group_table, learning_curves,
                                            session_detail, sessions_csv, trainee_sessions,
                                            visible_groups, visible_trainees)
from isle_academy_ros.store.records import GroupCell
from isle_academy_ros.store.schema import Session


@pytest.fixture
def filled(store):
    ids = centre(store)
    return store, ids, {n: get_user(store, n) for n in ('alice', 'bob', 'carol', 'ines', 'ada')}


def test_a_trainee_sees_only_their_own_sessions(filled):
    store, ids, who = filled
    mine = trainee_sessions(store, who['alice'], 'alice')
    assert sorted(s.id for s in mine) == sorted(ids['alice'])
    assert [s.started_at for s in mine] == sorted((s.started_at for s in mine), reverse=True)
    for name in ('bob', 'carol', 'nobody'):
        with pytest.raises(AccessDenied):
            trainee_sessions(store, who['alice'], name)
    with pytest.raises(AccessDenied):
        session_detail(store, who['alice'], ids['bob'][0])
    assert session_detail(store, who['alice'], ids['alice'][0]).penalties[0].points == 5.0


def test_an_instructor_sees_the_trainees_of_their_groups_only(filled):
    store, ids, who = filled
    assert [u.username for u in visible_trainees(store, who['ines'])] == ['alice', 'bob']
    assert len(trainee_sessions(store, who['ines'], 'bob')) == 2
    with pytest.raises(AccessDenied):
        trainee_sessions(store, who['ines'], 'carol')
    with pytest.raises(AccessDenied):
        session_detail(store, who['ines'], ids['carol'][0])
    assert [u.username for u in visible_trainees(store, who['ada'])] == ['alice', 'bob', 'carol']
    assert visible_groups(store, who['alice']) == []


def test_sessions_filter_by_scenario_and_by_date(filled):
    store, _, who = filled
    by_scenario = trainee_sessions(store, who['alice'], 'alice', SessionFilter('peg_transfer'))
    assert [s.total for s in by_scenario] == [55.0]
    by_date = trainee_sessions(store, who['alice'], 'alice',
                               SessionFilter('', date(2026, 3, 3), date(2026, 3, 3)))
    assert sorted(s.total for s in by_date) == [55.0, 72.5]
    assert trainee_sessions(store, who['alice'], 'alice',
                            SessionFilter("x' OR '1'='1")) == []


def test_the_learning_curve_is_the_score_per_run_with_the_cohort_mean_per_run(filled):
    store, _, who = filled
    curves = {c.scenario: c for c in learning_curves(store, who['alice'], 'alice')}
    wrist = curves['wrist_articulation_1']
    assert wrist.runs == ((1, 60.0), (2, 72.5), (3, 80.0))
    # run 1: alice 60, bob 50, carol 90; run 2: alice 72.5, bob 40; run 3: alice 80
    assert wrist.cohort == ((1, 200 / 3), (2, 56.25), (3, 80.0))
    assert curves['peg_transfer'].runs == ((1, 55.0),)


def test_the_group_table_holds_best_and_latest_per_trainee_and_scenario(filled):
    store, _, who = filled
    group = visible_groups(store, who['ines'])[0]
    table = group_table(store, who['ines'], group.id)
    assert [t.username for t in table.trainees] == ['alice', 'bob']
    assert table.scenarios == ('peg_transfer', 'wrist_articulation_1')
    assert table.cell('alice', 'wrist_articulation_1') == GroupCell(80.0, 80.0, 3)
    assert table.cell('bob', 'wrist_articulation_1') == GroupCell(50.0, 40.0, 2)
    assert table.cell('bob', 'peg_transfer') is None
    other = [g for g in visible_groups(store, who['ada']) if g.name == 'Group B'][0]
    with pytest.raises(AccessDenied):
        group_table(store, who['ines'], other.id)


def test_the_csv_export_has_one_row_per_session_and_defuses_formulas(filled):
    store, _, who = filled
    rows = trainee_sessions(store, who['alice'], 'alice')
    lines = sessions_csv(rows).splitlines()
    assert lines[0].startswith('session_id,trainee,scenario,started_utc')
    assert len(lines) == 1 + len(rows)
    from dataclasses import replace
    evil = replace(rows[0], name='=HYPERLINK("http://x")')
    assert "'=HYPERLINK" in sessions_csv([evil])


def test_queries_leave_the_store_unchanged(filled):
    store, _, who = filled
    with store.reading() as db:
        before = db.scalar(select(func.count(Session.id)))
    for attack in ("'; DELETE FROM sessions; --", "1 OR 1=1", "%"):
        trainee_sessions(store, who['ada'], 'alice', SessionFilter(attack))
    with store.reading() as db:
        assert db.scalar(select(func.count(Session.id))) == before
