"""The scenario state machine: steps complete on simulated contacts, repetitions need the
tip withdrawn, and the time limit fails a run."""
from pathlib import Path

import pytest

from isle_academy_ros.scenarios.definition import load_scenario
from isle_academy_ros.scenarios.session import FAILED, PASSED, RESETTING, RUNNING, WAITING, \
    ScenarioSession

SCENARIO = Path(__file__).resolve().parents[2] / 'config/scenarios/wrist_articulation_1.yaml'
S = 1_000_000_000


@pytest.fixture
def session():
    return ScenarioSession(load_scenario(SCENARIO))


def touch(role, repetition, instrument='PSM1', kind='contact_begin'):
    return {'type': kind, 'instrument': instrument, 'role': role, 'body': role,
            'repetition': repetition}


def high_tip():
    return (0.0, 0.0, 0.5)


def test_a_run_waits_until_started(session):
    assert session.state == WAITING
    assert session.on_contact(touch('target', 0), 1) == []
    events = session.start(10 * S)
    assert [e['type'] for e in events] == ['started', 'repetition_started']
    assert session.state == RUNNING


def test_touching_glass_does_not_complete_the_step(session):
    session.start(0)
    assert session.on_contact(touch('glass', 0), S) == []
    assert session.on_contact(touch('target', 0, instrument='PSM2'), S) == []
    assert session.on_contact(touch('target', 0, kind='contact_end'), S) == []
    assert session.state == RUNNING


def test_every_repetition_needs_a_touch_and_a_withdrawal_then_the_run_passes(session):
    session.start(0)
    repetitions = session.definition.repetitions
    for k in range(repetitions):
        events = session.on_contact(touch('target', k), (k + 1) * S)
        assert 'repetition_completed' in [e['type'] for e in events]
        if k + 1 < repetitions:
            assert session.state == RESETTING and session.scene()['props'] == []
            assert session.on_tip_position((0.0, 0.0, 0.01), (k + 1) * S) == []
            started = session.on_tip_position(high_tip(), (k + 1) * S)
            assert [e['type'] for e in started] == ['repetition_started']
            assert session.scene()['repetition'] == k + 1
    assert session.state == PASSED
    assert session.elapsed_s(100 * S) == pytest.approx(repetitions)


def test_a_late_contact_with_the_previous_scene_is_ignored(session):
    session.start(0)
    session.on_contact(touch('target', 0), S)
    session.on_tip_position(high_tip(), S)
    assert session.on_contact(touch('target', 0), 2 * S) == []
    assert session.status(2 * S)['repetition'] == 2


def test_the_time_limit_fails_the_run(session):
    session.start(0)
    limit = session.definition.time_limit_s
    assert session.tick(int(limit * S)) == []
    events = session.tick(int((limit + 1) * S))
    assert events[0]['type'] == FAILED and events[0]['reason'] == 'time limit exceeded'
    assert session.state == FAILED and session.tick(int((limit + 9) * S)) == []


def test_abort_ends_a_running_session_once(session):
    session.start(0)
    assert session.abort(S)[0]['type'] == 'aborted'
    assert session.abort(2 * S) == []
