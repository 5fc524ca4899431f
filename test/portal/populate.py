"""Stores filled without bags: sessions inserted through the ingest's own insert
(:func:`store_summary`) from made-up summaries, for the query, web and bench tests."""
import hashlib
import json
from datetime import datetime, timedelta
from pathlib import Path

from isle_academy_ros.store.accounts import add_member, create_group, create_user
from isle_academy_ros.store.ingest import BagSummary, store_summary
from isle_academy_ros.store.records import PenaltyRecord

PASSWORD = 'correct horse battery'
DAY0 = datetime(2026, 3, 2, 9, 0, 0)


def breakdown(scenario: str, total: float) -> dict:
    return {'scenario': scenario, 'title': scenario.replace('_', ' ').title(),
            'state': 'passed', 'repetitions_completed': 1, 'repetitions': 1,
            'metrics': [{'name': 'completion_time', 'value': 30.0, 'unit': 's', 'points': total,
                         'max_points': 100}],
            'penalties': [{'name': 'glass_contact', 'count': 1, 'points_each': 5.0,
                           'points': 5.0}],
            'efficiency_points': total + 5.0, 'penalty_points': 5.0, 'total': total}


def summary(trainee: str, scenario: str, total: float, started: datetime,
            bag_path: str | Path = '/nonexistent/bag', key: str = '') -> BagSummary:
    checksum = hashlib.sha256(f'{trainee}|{scenario}|{started}|{total}|{key}'.encode())
    return BagSummary(Path(bag_path), f'{trainee}_{scenario}_{started:%Y%m%d_%H%M%S}', trainee,
                      scenario, scenario.replace('_', ' ').title(), started,
                      started + timedelta(seconds=30), 'passed', total,
                      breakdown(scenario, total), total, True, '0.1.0', checksum.hexdigest(), False,
                      (PenaltyRecord(3.5, 'glass_contact', 'PSM1', 'glass_cube', 5.0),))


def add_session(store, trainee, scenario, total, started, **kwargs) -> int:
    outcome = store_summary(store, summary(trainee, scenario, total, started, **kwargs))
    assert outcome.status == 'imported', outcome
    return outcome.session_id


def centre(store):
    """alice and bob (trainees, group A), carol (trainee, group B), ines (instructor of A),
    ada (admin); every one with PASSWORD. alice: 3 runs of two scenarios; bob: 2 runs of
    one; carol: 1. Returns {name: session ids}."""
    for name, role in (('alice', 'trainee'), ('bob', 'trainee'), ('carol', 'trainee'),
                       ('ines', 'instructor'), ('ada', 'admin')):
        create_user(store, name, role, PASSWORD)
    create_group(store, 'Group A')
    create_group(store, 'Group B')
    for name in ('alice', 'bob', 'ines'):
        add_member(store, 'Group A', name)
    add_member(store, 'Group B', 'carol')
    ids = {'alice': [], 'bob': [], 'carol': []}
    for k, total in enumerate((60.0, 72.5, 80.0)):
        ids['alice'].append(add_session(store, 'alice', 'wrist_articulation_1', total,
                                        DAY0 + timedelta(days=k)))
    ids['alice'].append(add_session(store, 'alice', 'peg_transfer', 55.0,
                                    DAY0 + timedelta(days=1, hours=2)))
    for k, total in enumerate((50.0, 40.0)):
        ids['bob'].append(add_session(store, 'bob', 'wrist_articulation_1', total,
                                      DAY0 + timedelta(days=k, hours=1)))
    ids['carol'].append(add_session(store, 'carol', 'wrist_articulation_1', 90.0, DAY0))
    return ids


def many_sessions(store, trainees=100, scenarios=4, runs=25) -> int:
    """trainees × scenarios × runs sessions in one transaction per trainee (the bench)."""
    from isle_academy_ros.store.accounts import ensure_trainee, utc_now
    from isle_academy_ros.store.schema import PenaltyEvent, Session
    count = 0
    for t in range(trainees):
        name = f'trainee{t:04d}'
        with store.transaction() as db:
            user = ensure_trainee(db, name)
            for s in range(scenarios):
                scenario = f'scenario_{s}'
                for r in range(runs):
                    started = DAY0 + timedelta(days=r, minutes=s * 10)
                    total = min(100.0, 40.0 + r * 2.0 + (t % 7))
                    item = summary(name, scenario, total, started)
                    db.add(Session(
                        trainee_id=user.id, name=item.name, scenario=scenario,
                        title=item.title, started_at=started, ended_at=item.ended_at,
                        state='passed', total=total, live_total=total,
                        live_breakdown_equal=True,
                        breakdown_json=json.dumps(item.breakdown), software_version='0.1.0',
                        bag_path=str(item.path), checksum=item.checksum, repaired=False,
                        ingested_at=utc_now(),
                        penalties=[PenaltyEvent(elapsed_s=3.5, penalty='glass_contact',
                                                instrument='PSM1', body='glass_cube',
                                                points=5.0)]))
                    count += 1
    return count
