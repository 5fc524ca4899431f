"""The recorder's pure decisions: topic selection, session name and facts, status JSON,
the order it drains its topics in."""
import json
from datetime import datetime

import pytest

from isle_academy_ros.recording.recorder_core import (TopicSelection, default_session_name,
                                                      drain_in_turn, parse_status,
                                                      session_facts, status_json)


def test_by_default_every_topic_except_rosout_and_parameter_events_is_taken():
    selection = TopicSelection.of()
    assert selection.accepts('/PSM1/measured_js')
    assert not selection.accepts('/rosout') and not selection.accepts('/parameter_events')


def test_an_include_list_takes_only_its_topics_and_exclude_still_wins():
    selection = TopicSelection.of(include=['/a', '/b'], exclude=['/b'])
    assert [t for t in ('/a', '/b', '/c') if selection.accepts(t)] == ['/a']


def test_the_recorders_own_status_is_never_taken_even_when_included():
    selection = TopicSelection.of(include=['/recorder/status'], exclude=[],
                                  always_exclude=['/recorder/status'])
    assert not selection.accepts('/recorder/status')


def test_a_relative_topic_name_is_refused():
    with pytest.raises(ValueError, match="include: topic 'chatter' is not an absolute name"):
        TopicSelection.of(include=['chatter'])


def test_the_default_session_name_is_the_local_start_time():
    assert default_session_name(datetime(2025, 3, 4, 5, 6, 7)) == 'session_20250304_050607'


def test_session_facts_are_strings_with_the_start_time_and_parameters():
    facts = session_facts(session_name='s1', start_time_ns=1_700_000_000_123_000_000,
                          scenario='peg_transfer', trainee_id='T-042',
                          parameters={'bag_root': '/tmp/bags', 'include_topics': []})
    assert all(isinstance(v, str) for v in facts.values())
    assert facts['scenario'] == 'peg_transfer' and facts['trainee_id'] == 'T-042'
    assert facts['start_time_ns'] == '1700000000123000000'
    assert datetime.fromisoformat(facts['start_time']).timestamp() == pytest.approx(1.7e9 + 0.123)
    assert json.loads(facts['parameters']) == {'bag_root': '/tmp/bags', 'include_topics': []}
    assert facts['package_version']


def test_the_status_counts_every_subscribed_topic_and_the_total():
    status = parse_status(status_json('/bags/s1', {'/b': 2, '/a': 0, '/c': 5}, flushed=4))
    assert status == {'bag': '/bags/s1', 'messages': 7, 'flushed': 4,
                      'topics': {'/a': 0, '/b': 2, '/c': 5}}


def test_text_that_is_not_a_status_is_refused():
    with pytest.raises(ValueError, match='not a recorder status'):
        parse_status('{"hello": 1}')


class Waiting:
    """A subscription's queue: ``take(n)`` gives at most n of what waits, oldest first."""

    def __init__(self, count: int) -> None:
        self.items = list(range(count))

    def take(self, n: int) -> list:
        taken, self.items = self.items[:n], self.items[n:]
        return taken


def test_a_quiet_topic_is_drained_within_one_round_however_far_behind_the_busy_ones_are():
    """A starved recorder with 1,000 messages waiting on each of two streams still writes
    the one final score after at most one batch of each stream, not after all of them."""
    queues = {'/PSM1/measured_js': Waiting(1000), '/PSM2/measured_js': Waiting(1000),
              '/score/final': Waiting(1)}
    written = list(drain_in_turn([(t, q.take) for t, q in queues.items()], batch=20,
                                 within_s=10.0))
    assert [t for t, _ in written].index('/score/final') == 40
    assert len(written) == 2001                     # and on, in rounds, until all are taken
    assert [i for t, i in written if t == '/PSM1/measured_js'] == list(range(1000))


def test_a_drain_begins_no_new_round_once_its_time_is_spent():
    """The recorder goes back to its executor (the status timer) after the round in which
    its time ran out: here one round, as the clock has moved past ``within_s`` by then."""
    ticks = iter([0.0, 0.5, 0.5])
    queues = {'/a': Waiting(100), '/b': Waiting(3)}
    written = list(drain_in_turn([(t, q.take) for t, q in queues.items()], batch=20,
                                 within_s=0.1, clock=lambda: next(ticks)))
    assert [t for t, _ in written] == ['/a'] * 20 + ['/b'] * 3
    assert len(queues['/a'].items) == 80


def test_a_batch_below_one_is_refused():
    with pytest.raises(ValueError, match='batch'):
        list(drain_in_turn([('/a', Waiting(1).take)], batch=0, within_s=1.0))
